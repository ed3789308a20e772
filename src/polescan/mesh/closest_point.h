// Closest points on a triangle mesh: a uniform grid of triangles (each in
// every cell its bounding box touches), searched in growing shells of cells.
// Exact (the closest point of every candidate triangle, Ericson's regions),
// for distances up to the query's limit; of equally close triangles the
// lowest face index wins. The one closest-point structure of the project
// (cloud truth, surface accuracy). Thread-safe after construction.
//
//   const ClosestPointGrid grid(truth_mesh, 10.0);
//   MeshPoint m;
//   if (grid.Closest(p, 20.0, &m)) distance = m.distance;
//   const double capped = grid.Distance(p, 20.0);   // mm, 20 when farther
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "polescan/mesh/cell_map.h"
#include "polescan/mesh/triangle_mesh.h"

namespace polescan {

struct MeshPoint {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  int face = -1;
  double distance = 0;
};

// The point of triangle (a, b, c) closest to p.
Eigen::Vector3d ClosestPointOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                       const Eigen::Vector3d& c);

class ClosestPointGrid {
 public:
  // The mesh must outlive the grid.
  ClosestPointGrid(const TriangleMesh& mesh, double cell_mm);
  // False when no triangle lies within max_distance of p.
  bool Closest(const Eigen::Vector3d& p, double max_distance, MeshPoint* out) const;
  // Distance from p to the mesh surface, or max_distance when it is farther.
  double Distance(const Eigen::Vector3d& p, double max_distance) const;

 private:
  const TriangleMesh& mesh_;
  double cell_;
  CellBuckets buckets_;  // face indices by cell (a face in every cell its bounding box touches)
};

}  // namespace polescan
