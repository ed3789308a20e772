// The parameter block of a rangefinder's pose in the Ceres problems of
// calib: world_from_camera as an angle-axis rotation (radians) followed by
// the translation (mm), six doubles. Templated helpers apply it to points,
// so that every cost functor uses one convention.
#pragma once

#include <array>

#include <ceres/rotation.h>

#include "polescan/geometry/rigid3.h"

namespace polescan {

using PoseBlock = std::array<double, 6>;

PoseBlock ToPoseBlock(const Rigid3d& world_from_camera);
Rigid3d FromPoseBlock(const PoseBlock& block);

// world = R camera + t
template <typename T>
void CameraToWorld(const T* pose, const T* camera, T* world) {
  ceres::AngleAxisRotatePoint(pose, camera, world);
  world[0] += pose[3];
  world[1] += pose[4];
  world[2] += pose[5];
}

// camera = R^T (world - t)
template <typename T>
void WorldToCamera(const T* pose, const T* world, T* camera) {
  const T minus_angle[3] = {-pose[0], -pose[1], -pose[2]};
  const T shifted[3] = {world[0] - pose[3], world[1] - pose[4], world[2] - pose[5]};
  ceres::AngleAxisRotatePoint(minus_angle, shifted, camera);
}

}  // namespace polescan
