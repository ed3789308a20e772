// Ceres cost: a target point of known world position measured in 3D by a
// rangefinder (its camera-frame point from the range image, surface_point.h).
// Residual: the measurement carried to the world by the pose block
// (pose_parameters.h) minus the known position, divided by the measurement's
// standard deviation (mm): the term of the paper's equation 1.
//
//   problem.AddResidualBlock(TargetPointCost::Create(measured_in_camera, point_world, 0.5), loss, pose.data());
#pragma once

#include <ceres/autodiff_cost_function.h>
#include <Eigen/Core>

#include "polescan/calib/internal/pose_parameters.h"

namespace polescan {

class TargetPointCost {
 public:
  TargetPointCost(const Eigen::Vector3d& measured_in_camera, const Eigen::Vector3d& point_world, double sigma_mm)
      : measured_(measured_in_camera), point_(point_world), inverse_sigma_(1.0 / sigma_mm) {}

  template <typename T>
  bool operator()(const T* pose, T* residual) const {
    const T camera[3] = {T(measured_.x()), T(measured_.y()), T(measured_.z())};
    T world[3];
    CameraToWorld(pose, camera, world);
    for (int k = 0; k < 3; ++k) residual[k] = (world[k] - point_[k]) * inverse_sigma_;
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Vector3d& measured_in_camera, const Eigen::Vector3d& point_world,
                                     double sigma_mm) {
    return new ceres::AutoDiffCostFunction<TargetPointCost, 3, 6>(
        new TargetPointCost(measured_in_camera, point_world, sigma_mm));
  }

 private:
  Eigen::Vector3d measured_;
  Eigen::Vector3d point_;
  double inverse_sigma_;
};

}  // namespace polescan
