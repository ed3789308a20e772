// Ceres cost: a target point of known world position, seen at a sub-pixel
// image position by a rangefinder's camera. Residual: the projection of the
// point through the camera at the pose block (pose_parameters.h) and its
// fixed intrinsics (Brown-Conrady, camera_model.h) minus the observation,
// divided by the observation's standard deviation (pixels).
//
//   problem.AddResidualBlock(TargetReprojectionCost::Create(camera, point_world, pixel, 0.1),
//                            loss, pose.data());
#pragma once

#include <ceres/autodiff_cost_function.h>
#include <Eigen/Core>

#include "polescan/calib/internal/pose_parameters.h"
#include "polescan/geometry/camera_model.h"

namespace polescan {

class TargetReprojectionCost {
 public:
  TargetReprojectionCost(const CameraModel& camera, const Eigen::Vector3d& point_world, const Eigen::Vector2d& observed,
                         double sigma_px)
      : camera_(camera), point_(point_world), observed_(observed), inverse_sigma_(1.0 / sigma_px) {}

  template <typename T>
  bool operator()(const T* pose, T* residual) const {
    const T world[3] = {T(point_.x()), T(point_.y()), T(point_.z())};
    T camera[3];
    WorldToCamera(pose, world, camera);
    if (!(camera[2] > T(1e-6))) return false;  // behind the camera: reject the step
    T pixel[2];
    ProjectBrownConrady(camera_, camera, pixel);
    residual[0] = (pixel[0] - observed_.x()) * inverse_sigma_;
    residual[1] = (pixel[1] - observed_.y()) * inverse_sigma_;
    return true;
  }

  static ceres::CostFunction* Create(const CameraModel& camera, const Eigen::Vector3d& point_world,
                                     const Eigen::Vector2d& observed, double sigma_px) {
    return new ceres::AutoDiffCostFunction<TargetReprojectionCost, 2, 6>(
        new TargetReprojectionCost(camera, point_world, observed, sigma_px));
  }

 private:
  CameraModel camera_;
  Eigen::Vector3d point_;
  Eigen::Vector2d observed_;
  double inverse_sigma_;
};

}  // namespace polescan
