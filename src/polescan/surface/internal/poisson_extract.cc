#include "polescan/surface/internal/poisson_extract.h"

#include <algorithm>
#include <cmath>

#include "polescan/mesh/edge_collapse.h"
#include "polescan/mesh/marching_tetrahedra.h"
#include "polescan/mesh/point_grid.h"
#include "polescan/surface/internal/deterministic_blocks.h"
#include "polescan/util/error.h"

namespace polescan {
namespace {

// The floor as the extraction sees it. The cut plane lies midway between two
// lattice planes: every node below it is outside (f - iso is raised to at
// least +kCutValue), and on the lattice plane just above it f - iso is raised
// to at least -kCutValue; nodes higher up keep f - iso. An edge between a
// node below with f - iso under +kCutValue and a node above with f - iso
// under -kCutValue then crosses the cut plane exactly half way.
struct FloorCut {
  long long plane_above = 0;  // world lattice index (z / cell) of the lattice plane just above the cut plane
};
// Under the soles, just above the floor, f is barely inside: on the median
// man at depth 9, 69 % of the inside nodes just above the cut plane have
// f - iso above -0.15 (-1/2 deep inside a sampled surface). With 0.05 most edges that cross the cut plane meet it half way and
// the cap is the lattice's mid-plane section (right isosceles triangles);
// larger values move the cap's vertices towards the upper nodes, into slivers
// (the median man at depth 9, 5th percentile of the cap triangles' smallest
// angle: 45 degrees with 0.05, 13 with 0.25, 3 with 1).
constexpr double kCutValue = 0.05;

// Whether f < iso at some node of the finest level below world height z_mm:
// the surface (or a piece of it) reaches below that height.
bool ReachesBelow(const PoissonLattice& lattice, const std::vector<LatticeLevel>& levels, double z_mm) {
  const LatticeLevel& finest = levels.back();
  const int ny = finest.cells.y();
  for (std::size_t r = 0; r + 1 < finest.row_start.size(); ++r) {
    const long long k = (long long)(r / std::size_t(ny + 1));
    if (!(double(lattice.origin.z() + k) * lattice.h < z_mm)) break;  // rows run up the lattice
    for (std::int32_t n = finest.row_start[r]; n < finest.row_start[r + 1]; ++n) {
      if (finest.value[std::size_t(n)] < finest.iso) return true;
    }
  }
  return false;
}

// f - iso at world points on the finest lattice (marching tetrahedra's
// callback), with the floor's cut (FloorCut) when given.
void FieldAtLatticePoints(const PoissonLattice& lattice, const std::vector<LatticeLevel>& levels,
                          const std::vector<Eigen::Vector3d>& points, std::vector<double>* values,
                          const FloorCut* cut) {
  values->resize(points.size());
  const LatticeLevel& finest = levels.back();
  const double iso = finest.iso;
  ParallelBlocks(points.size(), [&](std::size_t begin, std::size_t end) {
    for (std::size_t n = begin; n < end; ++n) {
      const Eigen::Vector3d u = points[n] / lattice.h - lattice.origin.cast<double>();
      const int k = int(std::lround(u.z()));
      const std::int32_t node = finest.Find(int(std::lround(u.x())), int(std::lround(u.y())), k);
      const double f = node >= 0 ? double(finest.value[std::size_t(node)]) : EvaluateField(levels, int(levels.size()) - 2, u);
      double value = f - iso;
      const long long plane = lattice.origin.z() + k;
      if (cut && plane <= cut->plane_above) value = std::max(value, plane < cut->plane_above ? kCutValue : -kCutValue);
      (*values)[n] = value;
    }
  });
}

// Moves each vertex (world mm) onto f = iso by Newton steps along the
// gradient of the trilinear f: marching tetrahedra interpolates f linearly
// along the cube and face diagonals, where trilinear f is not linear, and
// the edge collapse puts vertices at edge midpoints; both leave vertices off
// the surface by up to a tenth of a cell. With a floor, the vertices on it
// (the cap and its rim) stay, and so does a vertex that the steps would take
// below it. Moving the rim onto f = iso within the floor plane instead folds
// the cap where the surface meets the floor at a glancing angle (at depth 9
// the rim would move a median 0.36 cells, a tenth of it the steps' limit of
// 0.75, and 41 cap faces turned up).
void ProjectOntoSurface(const PoissonLattice& lattice, const std::vector<LatticeLevel>& levels,
                        std::vector<Eigen::Vector3d>* vertices, std::optional<double> floor_z_mm) {
  const double iso = levels.back().iso;
  const int finest = int(levels.size()) - 1;
  ParallelBlocks(vertices->size(), [&](std::size_t begin, std::size_t end) {
    for (std::size_t v = begin; v < end; ++v) {
      if (floor_z_mm && (*vertices)[v].z() == *floor_z_mm) continue;
      Eigen::Vector3d u = (*vertices)[v] / lattice.h - lattice.origin.cast<double>();
      for (int step = 0; step < 3; ++step) {
        Eigen::Vector3d gradient;
        const double f = EvaluateField(levels, finest, u, &gradient) - iso;
        const double g2 = gradient.squaredNorm();
        if (!(g2 > 1e-12)) break;
        Eigen::Vector3d move = -f / g2 * gradient;
        const double length = move.norm();
        if (length > 0.25) move *= 0.25 / length;  // cells; a Newton step never jumps to another sheet
        u += move;
        if (length < 1e-4) break;
      }
      const Eigen::Vector3d projected = (u + lattice.origin.cast<double>()) * lattice.h;
      if (!floor_z_mm || projected.z() >= *floor_z_mm) (*vertices)[v] = projected;
    }
  });
}

// One world point per occupied cell four finest cells wide: every piece of
// surface that passes by the data is found from these.
std::vector<Eigen::Vector3d> SurfaceSeeds(const PoissonLattice& lattice) {
  std::vector<Eigen::Vector3d> seeds;
  for (std::size_t s = 0; s < lattice.samples.morton.size(); ++s) {
    if (s > 0 && lattice.samples.morton[s] >> 6 == lattice.samples.morton[s - 1] >> 6) continue;
    seeds.push_back((lattice.samples.position[s] + lattice.origin.cast<double>()) * lattice.h);
  }
  return seeds;
}

// Lowers the cap onto the floor: the faces of marching tetrahedra whose three
// vertices lie on lattice edges that cross the cut plane (below the next
// lattice plane up, upper_plane_mm; every vertex lies at or above the cut).
// Such a face comes from a tetrahedron whose upper corners are all inside
// and lower ones all outside, where the field falls strictly along every
// vertical line (in a Kuhn tetrahedron d/dz of the linear interpolant is the
// difference of one upper and one lower corner value): it faces down and
// stays so when lowered, with no fold.
void LowerCapOntoFloor(TriangleMesh* mesh, double upper_plane_mm, double floor_z_mm, double tolerance_mm) {
  auto crosses = [&](int v) { return mesh->vertices[std::size_t(v)].z() < upper_plane_mm - tolerance_mm; };
  std::vector<char> lower(mesh->vertices.size(), 0);
  for (const auto& face : mesh->faces) {
    if (!(crosses(face[0]) && crosses(face[1]) && crosses(face[2]))) continue;
    for (int v : face) lower[std::size_t(v)] = 1;
  }
  for (std::size_t v = 0; v < lower.size(); ++v) {
    if (lower[v]) mesh->vertices[v].z() = floor_z_mm;
  }
}

}  // namespace

TriangleMesh ExtractSurface(const PoissonLattice& lattice, const std::vector<LatticeLevel>& levels,
                            const PointCloud& cloud, const SurfaceOptions& options, SurfaceReport* out,
                            MeshTopology* topology) {
  // The cut plane: the first plane midway between two lattice planes at or above the floor.
  FloorCut cut;
  cut.plane_above = (long long)std::ceil(options.floor_z_mm / lattice.h - 0.5) + 1;
  const double cut_z_mm = (double(cut.plane_above) - 0.5) * lattice.h;
  out->floor_z_mm = options.floor_z_mm;
  out->floor_cut = options.cut_at_floor && ReachesBelow(lattice, levels, cut_z_mm);
  MarchingOptions marching;
  marching.spacing_mm = lattice.h;
  Eigen::AlignedBox3d bounds;
  for (const Eigen::Vector3f& p : cloud.positions) bounds.extend(p.cast<double>());
  TriangleMesh mesh = MarchTetrahedra(
      [&](const std::vector<Eigen::Vector3d>& points, std::vector<double>* values) {
        FieldAtLatticePoints(lattice, levels, points, values, out->floor_cut ? &cut : nullptr);
      },
      bounds, marching, nullptr, SurfaceSeeds(lattice));
  if (out->floor_cut) {
    LowerCapOntoFloor(&mesh, double(cut.plane_above) * lattice.h, options.floor_z_mm, 1e-4 * lattice.h);
  }
  if (options.collapse_fraction > 0) CollapseShortEdges(&mesh, options.collapse_fraction * lattice.h);
  if (options.project_vertices) {
    ProjectOntoSurface(lattice, levels, &mesh.vertices, out->floor_cut ? std::optional<double>(options.floor_z_mm) : std::nullopt);
  }
  *topology = AnalyzeTopology(mesh);
  if (mesh.faces.empty() || !topology->IsClosedManifold()) {
    throw InternalError("surface: the reconstructed mesh is not a closed 2-manifold: " + topology->Describe());
  }
  return mesh;
}

std::vector<char> NearSamples(const TriangleMesh& mesh, const PointCloud& cloud, double distance_mm) {
  const PointGrid grid(cloud.positions, distance_mm);
  std::vector<char> near(mesh.vertices.size());
  ParallelBlocks(near.size(), [&](std::size_t begin, std::size_t end) {
    for (std::size_t v = begin; v < end; ++v) near[v] = grid.NearestDistance(mesh.vertices[v], distance_mm) <= distance_mm;
  });
  return near;
}

bool OnFloor(const TriangleMesh& mesh, const std::array<int, 3>& face, double floor_z_mm) {
  for (int v : face) {
    if (mesh.vertices[std::size_t(v)].z() != floor_z_mm) return false;
  }
  return true;
}

void ReportAreas(const TriangleMesh& mesh, const std::vector<char>& near, std::optional<double> floor_z_mm,
                 SurfaceReport* out) {
  double far_area = 0, far_floor_area = 0;
  for (int f = 0; f < mesh.num_faces(); ++f) {
    const auto& face = mesh.faces[std::size_t(f)];
    const bool on_floor = floor_z_mm && OnFloor(mesh, face, *floor_z_mm);
    const double area = mesh.FaceArea(f);
    if (on_floor) out->floor_contact_mm2 += area;
    if (near[std::size_t(face[0])] && near[std::size_t(face[1])] && near[std::size_t(face[2])]) continue;
    far_area += area;
    if (on_floor) far_floor_area += area;
  }
  out->area_mm2 = mesh.SurfaceArea();
  out->volume_mm3 = mesh.SignedVolume();
  out->far_area_fraction = out->area_mm2 > 0 ? far_area / out->area_mm2 : 0.0;
  out->bridged_area_fraction = out->area_mm2 > 0 ? (far_area - far_floor_area) / out->area_mm2 : 0.0;
  out->lowest_z_mm = mesh.Min().z();
}

}  // namespace polescan
