// Placing a user's mesh as a standing subject: unit conversion, axis
// conventions, and standing it on the floor at the rig centre.
#pragma once

#include <string>

#include "polescan/mesh/triangle_mesh.h"

namespace polescan {

struct MeshPlacementOptions {
  std::string units = "mm";  // mm, cm, dm or m: the unit of the file's coordinates
  std::string up = "+z";     // the file's axis pointing up: +x -x +y -y +z -z
  std::string front = "+x";  // the file's axis the subject faces (the rigs' subjects face +X)
  bool Check(std::string* why) const;
};

// Scales to mm, turns `up` to +Z and `front` to +X, then moves the mesh so its
// lowest point is on the floor (z = 0) and the centre of its bounding box is
// above the rig centre (x = y = 0).
TriangleMesh PlaceStanding(TriangleMesh mesh, const MeshPlacementOptions& options);

}  // namespace polescan
