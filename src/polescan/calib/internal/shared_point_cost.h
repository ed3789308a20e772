// Ceres cost: one target point measured in 3D by two rangefinders a and b
// (camera-frame points from their range images). Residual: the difference of
// the two measurements carried to the world by their pose blocks
// (pose_parameters.h), divided by the standard deviation of that difference
// (mm). Its norm is the paper's equation 2, the inter-view disagreement that
// Table 1 reports; this term makes the solver reduce it directly.
//
//   problem.AddResidualBlock(SharedPointCost::Create(in_a, in_b, 0.7), loss, pose_a.data(), pose_b.data());
#pragma once

#include <ceres/autodiff_cost_function.h>
#include <Eigen/Core>

#include "polescan/calib/internal/pose_parameters.h"

namespace polescan {

class SharedPointCost {
 public:
  SharedPointCost(const Eigen::Vector3d& in_camera_a, const Eigen::Vector3d& in_camera_b, double sigma_mm)
      : a_(in_camera_a), b_(in_camera_b), inverse_sigma_(1.0 / sigma_mm) {}

  template <typename T>
  bool operator()(const T* pose_a, const T* pose_b, T* residual) const {
    const T a[3] = {T(a_.x()), T(a_.y()), T(a_.z())}, b[3] = {T(b_.x()), T(b_.y()), T(b_.z())};
    T world_a[3], world_b[3];
    CameraToWorld(pose_a, a, world_a);
    CameraToWorld(pose_b, b, world_b);
    for (int k = 0; k < 3; ++k) residual[k] = (world_a[k] - world_b[k]) * inverse_sigma_;
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Vector3d& in_camera_a, const Eigen::Vector3d& in_camera_b,
                                     double sigma_mm) {
    return new ceres::AutoDiffCostFunction<SharedPointCost, 3, 6, 6>(
        new SharedPointCost(in_camera_a, in_camera_b, sigma_mm));
  }

 private:
  Eigen::Vector3d a_, b_;
  double inverse_sigma_;
};

}  // namespace polescan
