// Marching tetrahedra on a sparse cubic lattice: the surface f = 0 of an
// implicit function (negative inside) as a closed triangle mesh.
//
//   MarchingOptions options;             // 3.5 mm cells
//   TriangleMesh mesh = MarchTetrahedra(field, bounds, options);
//
// The lattice is fixed in the world: node (i, j, k) lies at (i, j, k) *
// spacing_mm, whatever the bounds, so two calls with the same function give the
// same triangles wherever their regions overlap (the body generator measures
// thin slabs while it iterates and meshes the whole body once at the end).
//
// Every cube is split into 6 tetrahedra around its main diagonal (0,0,0)-(1,1,1)
// (Kuhn / Freudenthal), the same way in every cube, so the faces that two
// cubes share are split alike and the surface is watertight. Vertices lie on
// lattice edges and are shared by every triangle using that edge. Faces are
// counter-clockwise seen from outside (f > 0).
//
// Cells are found without visiting the whole box. With seeds (points on or next
// to the surface, at least one on every connected piece wanted), the cells
// around them start the search; without, cubes 2^coarse_levels cells wide are
// kept while the value at their centre is within lipschitz x half-diagonal of
// zero, then split, down to single cells. Either way the set then grows across
// every cell face the surface crosses until it is closed: a connected surface
// crosses from cell to cell only through faces, so one crossed cell finds the
// whole piece, and only crossed cells are ever evaluated. Both ways give the
// same cells, hence the same triangles, for every piece they reach. Results do
// not depend on the number of threads that evaluate `field`.
#pragma once

#include <functional>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "polescan/mesh/triangle_mesh.h"

namespace polescan {

struct MarchingOptions {
  // Edge of a lattice cell, mm.
  double spacing_mm = 3.5;
  // The search starts on cubes of 2^coarse_levels cells (3: 8 cells, 28 mm).
  int coarse_levels = 3;
  // An upper bound of |grad f| near the surface, used to skip cubes whose centre
  // value shows the surface cannot pass through them. Too small a value can miss
  // thin parts whose surface never reaches a kept cell; the growth step repairs
  // any partly found part.
  double lipschitz = 1.5;
  // Vertices are kept at least this fraction of an edge away from its ends, so
  // that no triangle degenerates when f is zero at a lattice node.
  double min_edge_fraction = 1e-3;
  void Check() const;  // InputError naming the field
};

// f at each point (fills `values`, same length). May run in parallel.
using BatchField = std::function<void(const std::vector<Eigen::Vector3d>& points, std::vector<double>* values)>;
// A region of interest: only cells for which this holds are meshed (given the
// cell's lower and upper corners). The surface is then open where it leaves the
// region.
using CellFilter = std::function<bool(const Eigen::Vector3d& lower, const Eigen::Vector3d& upper)>;

struct MarchingSummary {
  int cells = 0;             // cells the surface crosses
  int evaluations = 0;       // field values computed
  int grown_cells = 0;       // crossed cells found by growing, not by the search
};

// `bounds` must contain the whole surface (with the region of interest, the part
// of it that is wanted); it bounds the search without seeds.
TriangleMesh MarchTetrahedra(const BatchField& field, const Eigen::AlignedBox3d& bounds,
                             const MarchingOptions& options, const CellFilter& filter = nullptr,
                             const std::vector<Eigen::Vector3d>& seeds = {}, MarchingSummary* summary = nullptr);

}  // namespace polescan
