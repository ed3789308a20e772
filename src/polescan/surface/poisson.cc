#include "polescan/surface/poisson.h"

#include <array>
#include <cmath>

#include "polescan/surface/internal/poisson_extract.h"
#include "polescan/surface/internal/poisson_lattice.h"
#include "polescan/surface/internal/poisson_solve.h"
#include "polescan/util/error.h"
#include "polescan/util/timer.h"

// The stage in three pieces (surface/internal/): the lattice and its samples
// (poisson_lattice), the solve of every level (poisson_solve) and the
// extraction of the closed surface (poisson_extract).

namespace polescan {

bool SurfaceOptions::Check(std::string* why) const {
  auto fail = [&](const char* text) {
    if (why) *why = text;
    return false;
  };
  if (depth < 4 || depth > 13) return fail("depth must be in [4, 13]");
  if (!(scale >= 1.05 && scale <= 4)) return fail("scale must be in [1.05, 4]");
  if (!(point_weight >= 0 && point_weight <= 100)) return fail("point_weight must be in [0, 100]");
  if (band_cells < 2 || band_cells > 8) return fail("band_cells must be in [2, 8]");
  if (max_iterations < 1 || max_iterations > 10000) return fail("max_iterations must be in [1, 10000]");
  if (!(tolerance > 0 && tolerance < 1)) return fail("tolerance must be in (0, 1)");
  if (!(far_distance_mm >= 0)) return fail("far_distance_mm must be >= 0");
  if (!(collapse_fraction >= 0 && collapse_fraction < 0.5)) return fail("collapse_fraction must be in [0, 0.5)");
  if (!std::isfinite(floor_z_mm)) return fail("floor_z_mm must be finite");
  return true;
}

void CheckOrientedCloud(const PointCloud& cloud, const std::string& source) {
  const std::string why = cloud.Validate();
  if (!why.empty()) throw InputError::At(source, "vertex", why);
  if (cloud.empty()) throw InputError::At(source, "vertex", "the cloud is empty: no surface to reconstruct");
  if (cloud.normals.empty()) {
    throw InputError::At(source, "vertex", "no normals (nx ny nz): Poisson reconstruction needs oriented points");
  }
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    if (!cloud.normals[i].allFinite() || !(cloud.normals[i].squaredNorm() > 1e-12f)) {
      throw InputError::At(source, "vertex " + std::to_string(i), "normal is zero or not finite");
    }
  }
  Eigen::AlignedBox3f box;
  for (const Eigen::Vector3f& p : cloud.positions) box.extend(p);
  if (!(box.sizes().maxCoeff() > 1e-3f)) {
    throw InputError::At(source, "vertex", "every point lies at the same place: the cloud has no extent");
  }
}

TriangleMesh ReconstructSurface(const PointCloud& cloud, const SurfaceOptions& options, SurfaceReport* report) {
  const Stopwatch total;
  std::string why;
  if (!options.Check(&why)) throw InputError("surface options: " + why);
  CheckOrientedCloud(cloud, "point cloud");
  SurfaceReport local;
  SurfaceReport& out = report ? *report : local;
  out = SurfaceReport();
  out.points = (long long)cloud.size();

  const PoissonLattice lattice = BuildLattice(cloud, options);
  out.cell_mm = lattice.h;
  out.setup_seconds = total.Seconds();
  const Stopwatch solve;
  const std::vector<LatticeLevel> levels = SolveLevels(lattice, options, &out.levels);
  out.iso_value = levels.back().iso;
  out.solve_seconds = solve.Seconds();

  const Stopwatch extract;
  MeshTopology topology;
  TriangleMesh mesh = ExtractSurface(lattice, levels, cloud, options, &out, &topology);
  out.extract_seconds = extract.Seconds();

  out.far_distance_mm = options.far_distance_mm > 0 ? options.far_distance_mm : 3 * lattice.h;
  out.vertices = mesh.num_vertices();
  out.faces = mesh.num_faces();
  out.components = topology.components;
  ReportAreas(mesh, NearSamples(mesh, cloud, out.far_distance_mm),
              out.floor_cut ? std::optional<double>(options.floor_z_mm) : std::nullopt, &out);
  out.total_seconds = total.Seconds();
  return mesh;
}

TriangleMesh TrimFarSurface(const TriangleMesh& closed, const PointCloud& cloud, double distance_mm,
                            std::optional<double> floor_z_mm) {
  Require(distance_mm > 0, "surface: the trimming distance must be > 0");
  const std::vector<char> near = NearSamples(closed, cloud, distance_mm);
  std::vector<char> keep(closed.faces.size());
  for (std::size_t f = 0; f < closed.faces.size(); ++f) {
    const auto& face = closed.faces[f];
    const bool measured = near[std::size_t(face[0])] && near[std::size_t(face[1])] && near[std::size_t(face[2])];
    keep[f] = measured || (floor_z_mm && OnFloor(closed, face, *floor_z_mm));
  }
  return KeepFaces(closed, keep);
}

}  // namespace polescan
