// Closed triangle meshes of simple solids, outward-facing: test subjects and
// reference surfaces with exactly known geometry.
#pragma once

#include <Eigen/Core>

#include "polescan/geometry/rigid3.h"
#include "polescan/mesh/triangle_mesh.h"

namespace polescan {

// An ellipsoid with semi-axes a, b, c (along x, y, z) centred at `centre`,
// as `rings` latitude bands of `sectors` quads (poles closed by fans).
TriangleMesh MakeEllipsoid(double a, double b, double c, const Eigen::Vector3d& centre, int rings = 160,
                           int sectors = 320);

// A box of half extents (hx, hy) and thickness `depth` in the frame `world_from_box`:
// its front face is the square |x| <= hx, |y| <= hy at z = 0 of that frame,
// facing -z; the box extends to z = depth.
TriangleMesh MakeSlab(const Rigid3d& world_from_box, double hx, double hy, double depth);

}  // namespace polescan
