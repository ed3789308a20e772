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
//   // report.far_area_fraction: the share of the surface that bridges holes in the data.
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
// (body/marching_tetrahedra.h), grown from the samples, so every piece that is
// delivered passes by the data and is closed; pieces the data never touches
// (Poisson's far-away bubbles) are not delivered. Short edges are collapsed
// and every vertex is moved onto the trilinear f = iso by Newton steps.
//
// Trimming. A body scanner leaves holes (soles, armpits, the crotch), and
// Poisson bridges them with smooth surface. The delivered mesh keeps those
// bridges, because volume, girths and the template fit need a closed body;
// ReconstructSurface reports how much of it lies farther than far_distance_mm
// from every sample, and TrimFarSurface gives the open mesh of the measured
// area alone, for users who want only what the scanner saw.
//
// Deterministic: the same cloud and options give the same mesh at any number
// of threads (fixed summation order everywhere).
#pragma once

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
  // extraction (body/edge_collapse.h): marching tetrahedra's slivers go with
  // about half the vertices, at a cost of hundredths of a millimetre. 0 keeps them.
  double collapse_fraction = 0.45;
  // Newton steps move every vertex onto the trilinear f = iso (marching
  // tetrahedra's linear interpolation along cell diagonals and the collapse
  // leave them up to a tenth of a cell off it). false: as extracted.
  bool project_vertices = true;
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
// sample of `cloud`: the measured area alone, open at the holes.
TriangleMesh TrimFarSurface(const TriangleMesh& closed, const PointCloud& cloud, double distance_mm);

}  // namespace polescan
