// A watertight surface from an oriented point cloud: screened Poisson
// reconstruction (Kazhdan and Hoppe, "Screened Poisson Surface
// Reconstruction", ToG 2013), polescan's own implementation. PCL's, CGAL's,
// COLMAP's and Open3D's were measured against it on the same clouds; the
// figures and the reasons for the choice are in docs/surface.md.
//
//   SurfaceOptions options;            // depth 10: 1.9 mm cells for a standing adult
//   SurfaceReport report;
//   const TriangleMesh mesh = ReconstructSurface(ReadCloudPly("work/S1/cloud.ply"), options, &report);
//   // AnalyzeTopology(mesh).IsClosedManifold() holds (else InternalError);
//   // report.bridged_area_fraction: the share of the surface that bridges holes in the data;
//   // report.floor_contact_mm2: the flat cap closing the soles on the floor z = 0.
//
// Method. An indicator-like function f (about -1/2 inside, +1/2 outside) is
// the minimiser of
//     integral |grad f - V|^2  +  alpha * sum_s a_s f(p_s)^2
// where V is the samples' normals spread onto the lattice edges (each weighted
// by the area a_s it stands for, 1 / local sample density; along each axis by
// a box two cells wide, so that f across a flat sheet is the box's linear
// running integral and its zero lies on the samples), and the second
// term (the screening) pulls f to zero at the samples, alpha = point_weight /
// cell. f is trilinear over a lattice of cells aligned with the world axes,
// the cloud's box enlarged by `scale` (Neumann boundary). The solution runs
// coarse to fine: the coarsest levels cover the whole box; each finer level
// covers only a band of cells around the samples and around the previous
// level's surface, takes the previous level's f outside the band and at its
// rim (Dirichlet), starts from it inside and runs conjugate gradients
// (Jacobi-preconditioned). The surface f = iso (iso: the area-weighted mean of
// f at the samples) is extracted by marching tetrahedra on the finest lattice
// (mesh/marching_tetrahedra.h), grown from the samples, so every piece that is
// delivered passes by the data and is closed; pieces the data never touches
// (Poisson's far-away bubbles) are not delivered. Short edges are collapsed
// and every vertex is moved onto the trilinear f = iso by Newton steps.
//
// The floor. The subject stands on the world's floor z = floor_z_mm, and no
// rangefinder sees the soles: Poisson bridges them with a dome that reached
// 28-31 mm below the floor on the clouds of docs/surface.md. Where the surface
// reaches below the floor (f < iso at a lattice node below the cut plane), the
// extraction takes the boundary of {f < iso} and {z > cut}: cut is the first
// plane midway between two lattice planes at or above the floor (half a cell
// up for a floor on a lattice plane, as z = 0 always is), so that the cap's
// vertices fall on the lattice edges that cross it, mostly half way, away
// from the nodes. Marching tetrahedra of this one field keeps the result a
// closed 2-manifold. The cap (the faces whose three vertices lie on edges that
// cross the cut plane) is then lowered onto the floor, where it faces down
// with no fold. Its vertices, the rim among them, take no Newton steps, nor
// does a vertex the steps would take below the floor. The soles end in a flat
// cap on the floor and no vertex lies below it. A surface that does not reach
// below the cut plane comes out exactly as without the floor.
//
// Trimming. A body scanner leaves holes (soles, armpits, the crotch), and
// Poisson bridges them with smooth surface. The delivered mesh keeps those
// bridges, because volume, girths and the template fit need a closed body;
// ReconstructSurface reports how much of it lies farther than far_distance_mm
// from every sample, and TrimFarSurface gives the open mesh of the measured
// area alone, for users who want only what the scanner saw. The floor cap is
// no bridge: it lies on the floor, the world frame's z = 0.
// far_area_fraction counts it (no sample lies near it), bridged_area_fraction
// does not, and TrimFarSurface keeps it when given the floor.
//
// Deterministic: the same cloud and options give the same mesh at any number
// of threads (fixed summation order everywhere).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "polescan/mesh/point_cloud.h"
#include "polescan/mesh/triangle_mesh.h"

namespace polescan {

struct SurfaceOptions {
  // Lattice depth, as Kazhdan's octree depth: the finest cell is the longest
  // side of the enlarged box over 2^depth (depth 10: 1.9 mm for a 1.8 m
  // person). Time and memory grow about 4x per depth. 4..13.
  int depth = 10;
  // The box over which f is solved: the cloud's box grown on every side by
  // (scale - 1) / 2 of its longest side. >= 1.05.
  double scale = 1.1;
  // Screening weight alpha per cell (Kazhdan's point weight): 0 is plain
  // Poisson, larger values hold the surface closer to the samples. 0..100.
  double point_weight = 1.0;
  // Half width of the band of each finer level around the samples and the
  // coarser level's surface, cells. 2..8.
  int band_cells = 2;
  // Conjugate-gradient iterations per level at most, and the relative
  // residual at which a level stops early.
  int max_iterations = 60;
  double tolerance = 1e-4;
  // Surface farther than this from every sample counts as bridging a hole
  // (report.far_area_fraction, TrimFarSurface), mm. 0: three finest cells.
  double far_distance_mm = 0;
  // Edges shorter than this fraction of a finest cell are collapsed after
  // extraction (mesh/edge_collapse.h): marching tetrahedra's slivers go with
  // about half the vertices, at a cost of hundredths of a millimetre. 0 keeps them.
  double collapse_fraction = 0.45;
  // Newton steps move every vertex onto the trilinear f = iso (marching
  // tetrahedra's linear interpolation along cell diagonals and the collapse
  // leave them up to a tenth of a cell off it). false: as extracted.
  bool project_vertices = true;
  // The floor the subject stands on: the world plane z = floor_z_mm, mm
  // (polescan-fuse's clouds are in the world frame, floor at z = 0, +Z up).
  // Where the surface would reach below it, it is cut there and closed by a
  // flat cap. cut_at_floor false: no floor, for clouds in any other frame.
  bool cut_at_floor = true;
  double floor_z_mm = 0;
  bool Check(std::string* why) const;
};

struct SurfaceLevel {
  int depth = 0;
  double cell_mm = 0;
  long long nodes = 0;        // lattice nodes of the level (solved and fixed)
  long long free_nodes = 0;   // those solved for
  int iterations = 0;         // conjugate-gradient iterations run
  double relative_residual = 0;
  double seconds = 0;
};

struct SurfaceReport {
  long long points = 0;
  double cell_mm = 0;                  // finest cell
  double far_distance_mm = 0;          // as used
  double iso_value = 0;                // of f at the extracted surface
  std::vector<SurfaceLevel> levels;    // coarse to fine
  int vertices = 0, faces = 0, components = 0;
  double area_mm2 = 0, volume_mm3 = 0;
  double far_area_fraction = 0;        // share of the area farther than far_distance_mm from every sample
  double bridged_area_fraction = 0;    // the same without the floor cap: the share that bridges holes
  bool floor_cut = false;              // the surface reached below the floor and was cut there
  double floor_z_mm = 0;               // the floor, as given (whether cut or not)
  double floor_contact_mm2 = 0;        // area of the flat cap on the floor (0 without a cut)
  double lowest_z_mm = 0;              // the lowest vertex
  double setup_seconds = 0, solve_seconds = 0, extract_seconds = 0, total_seconds = 0;
};

// InputError (naming `source` and the vertex element) unless the cloud has
// points, normals for every point, finite unit-length-able normals and a
// non-degenerate extent. polescan-poisson-mesh does not estimate normals: an
// unoriented cloud is refused (polescan-fuse orients every point towards the
// camera that saw it, which no estimate from the points alone can match).
void CheckOrientedCloud(const PointCloud& cloud, const std::string& source);

// The closed surface of `cloud` (see above). InputError for a cloud that
// CheckOrientedCloud refuses or options that Check refuses; InternalError if
// the result were not a closed 2-manifold.
TriangleMesh ReconstructSurface(const PointCloud& cloud, const SurfaceOptions& options, SurfaceReport* report = nullptr);

// The faces of `closed` whose three vertices all lie within distance_mm of a
// sample of `cloud`: the measured area alone, open at the holes. With a floor
// (report.floor_cut: report.floor_z_mm), the faces lying on it (the cap) are
// kept too.
TriangleMesh TrimFarSurface(const TriangleMesh& closed, const PointCloud& cloud, double distance_mm,
                            std::optional<double> floor_z_mm = std::nullopt);

}  // namespace polescan
