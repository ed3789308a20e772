// Isotropic remeshing of a closed triangle mesh (CGAL's
// Polygon_mesh_processing::isotropic_remeshing: split, collapse, flip and
// tangential relaxation towards one edge length), keeping patch borders.
//
//   std::vector<int> patches = ...;   // a patch id per face
//   RemeshResult r = RemeshIsotropic(mesh, patches, {.target_edge_mm = 12});
//   // r.mesh: even triangles; r.face_patches: the patch of each new face.
//
// Edges between faces of different patches are constraints: they may be
// split or collapsed, but their vertices stay on the original border
// polylines (never moved across them, never flipped away), so a curve cut
// into the input as a patch border is still an edge loop of the output, on
// the same polyline. Deterministic: the same input gives the same output.
// CGAL stays inside isotropic_remesh.cc (compile cost, licence boundary).
#pragma once

#include <vector>

#include "polescan/mesh/triangle_mesh.h"

namespace polescan {

struct RemeshOptions {
  double target_edge_mm = 12;  // edge length aimed at
  int iterations = 5;          // CGAL's split-collapse-flip-relax rounds
  void Check() const;          // InputError naming the field
};

struct RemeshResult {
  TriangleMesh mesh;              // positions and faces only (no labels)
  std::vector<int> face_patches;  // a patch id per face of `mesh`
};

// InputError when `face_patches` does not hold one id per face or the mesh is
// not a closed 2-manifold.
RemeshResult RemeshIsotropic(const TriangleMesh& mesh, const std::vector<int>& face_patches,
                             const RemeshOptions& options = {});

}  // namespace polescan
