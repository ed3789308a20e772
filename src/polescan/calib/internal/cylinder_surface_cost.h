// Ceres cost: a range point on the calibration cylinder (any point, not only
// a chart corner). Residual: its distance from the cylinder's axis (the
// world Z axis, the target's frame) minus the radius, after the pose block
// (pose_parameters.h) carries it to the world, divided by the range noise
// (mm). Constrains the pose across the whole visible surface, between the
// corners; it leaves rotation about and motion along the axis to the corners.
//
//   problem.AddResidualBlock(CylinderSurfaceCost::Create(point_in_camera, 207.5, 0.3), loss, pose.data());
#pragma once

#include <ceres/autodiff_cost_function.h>
#include <Eigen/Core>

#include "polescan/calib/internal/pose_parameters.h"

namespace polescan {

class CylinderSurfaceCost {
 public:
  CylinderSurfaceCost(const Eigen::Vector3d& point_in_camera, double radius_mm, double sigma_mm)
      : point_(point_in_camera), radius_(radius_mm), inverse_sigma_(1.0 / sigma_mm) {}

  template <typename T>
  bool operator()(const T* pose, T* residual) const {
    using std::sqrt;
    const T camera[3] = {T(point_.x()), T(point_.y()), T(point_.z())};
    T world[3];
    CameraToWorld(pose, camera, world);
    const T rho2 = world[0] * world[0] + world[1] * world[1];
    if (!(rho2 > T(1e-12))) return false;  // on the axis: the distance is not differentiable there
    residual[0] = (sqrt(rho2) - radius_) * inverse_sigma_;
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Vector3d& point_in_camera, double radius_mm, double sigma_mm) {
    return new ceres::AutoDiffCostFunction<CylinderSurfaceCost, 1, 6>(
        new CylinderSurfaceCost(point_in_camera, radius_mm, sigma_mm));
  }

 private:
  Eigen::Vector3d point_;
  double radius_;
  double inverse_sigma_;
};

}  // namespace polescan
