#include "polescan/calib/internal/pose_parameters.h"

#include <Eigen/Geometry>

namespace polescan {

PoseBlock ToPoseBlock(const Rigid3d& world_from_camera) {
  PoseBlock b{};
  ceres::RotationMatrixToAngleAxis(ceres::ColumnMajorAdapter3x3(world_from_camera.rotation.data()), b.data());
  b[3] = world_from_camera.translation.x();
  b[4] = world_from_camera.translation.y();
  b[5] = world_from_camera.translation.z();
  return b;
}

Rigid3d FromPoseBlock(const PoseBlock& b) {
  Eigen::Matrix3d r;
  ceres::AngleAxisToRotationMatrix(b.data(), ceres::ColumnMajorAdapter3x3(r.data()));
  return Rigid3d(r, Eigen::Vector3d(b[3], b[4], b[5]));
}

}  // namespace polescan
