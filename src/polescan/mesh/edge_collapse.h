// Removing the short edges and slivers that marching tetrahedra leaves where
// the surface passes close to lattice nodes.
//
//   CollapseShortEdges(&mesh, 0.45 * grid_mm);   // about half the vertices go
//
// An edge shorter than max_length is collapsed to its midpoint when that keeps
// the mesh a closed 2-manifold (the link condition: the two end vertices share
// exactly the two neighbours of the edge's faces) and turns no surrounding face
// by more than 60 degrees. Edges are visited in a fixed order, so the result is
// deterministic. The midpoint of a short edge between two surface points lies
// within L^2 / (8 R) of a surface of curvature radius R (0.01 mm for a 1.6 mm
// edge on a 30 mm finger); a vertex collapsed into several times drifts a few
// times that. Vertex labels follow the kept vertex.
#pragma once

#include <functional>

#include "polescan/mesh/triangle_mesh.h"

namespace polescan {

struct EdgeCollapseSummary {
  int collapsed = 0;        // edges collapsed
  int passes = 0;           // passes over the mesh
  int vertices_before = 0, vertices_after = 0;
};

// Repeats passes until one collapses less than 1 % of the vertices, or
// `max_passes`. Vertices for which `frozen` holds are neither moved nor removed.
EdgeCollapseSummary CollapseShortEdges(TriangleMesh* mesh, double max_length, int max_passes = 4,
                                       const std::function<bool(const Eigen::Vector3d&)>& frozen = nullptr);

}  // namespace polescan
