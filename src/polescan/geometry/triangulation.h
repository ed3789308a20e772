// Triangulation of structured-light correspondences in the camera frame.
//
// One coded axis (a laser slit scanner or a projector coding rows or columns):
// the camera ray of a pixel against the projector's light plane through the
// coded coordinate. Two coded axes: the camera ray against the projector ray
// (midpoint of the shortest segment between them).
#pragma once

#include <optional>

#include <Eigen/Core>

#include "polescan/geometry/camera_model.h"
#include "polescan/geometry/rigid3.h"

namespace polescan {

// A light plane in the camera frame: points x with normal.dot(x) = offset.
struct LightPlane {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitY();
  double offset = 0;
};

// The plane of projector coordinate `coordinate` (a column when `axis_is_u`,
// else a row; pixel-centre convention) in the camera frame. With projector
// lens distortion the plane is the one through the undistorted line at the
// projector's principal point column (row); slit scanners have none.
LightPlane ProjectorLightPlane(const CameraModel& projector, const Rigid3d& camera_from_projector, bool axis_is_u,
                               double coordinate);

// Camera ray through `pixel` meets the plane: the point in the camera frame, or
// nothing when the ray is parallel to the plane or meets it behind the camera.
std::optional<Eigen::Vector3d> IntersectRayPlane(const Eigen::Vector3d& ray_in_camera, const LightPlane& plane);

// Two coded axes: camera ray against the projector ray of projector pixel
// (u, v). Returns the midpoint of the closest points, and the gap between the
// rays in *gap_mm when given.
std::optional<Eigen::Vector3d> TriangulateRays(const Eigen::Vector3d& ray_in_camera, const CameraModel& projector,
                                               const Rigid3d& camera_from_projector, const Eigen::Vector2d& projector_pixel,
                                               double* gap_mm = nullptr);

}  // namespace polescan
