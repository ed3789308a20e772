// Rigid transforms. A transform is named target_from_source and maps
//   x_in_target = rotation * x_in_source + translation
// (millimetres). world_from_camera * camera_from_projector = world_from_projector.
#pragma once

#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

namespace polescan {

struct Rigid3d {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();

  Rigid3d() = default;
  Rigid3d(const Eigen::Matrix3d& r, const Eigen::Vector3d& t) : rotation(r), translation(t) {}

  Eigen::Vector3d operator*(const Eigen::Vector3d& x) const { return rotation * x + translation; }
  Rigid3d operator*(const Rigid3d& other) const {
    return Rigid3d(rotation * other.rotation, rotation * other.translation + translation);
  }
  Rigid3d Inverse() const { return Rigid3d(rotation.transpose(), -(rotation.transpose() * translation)); }

  // The 4 x 4 homogeneous matrix [R t; 0 0 0 1].
  Eigen::Matrix4d ToMatrix() const;
  // From a 4 x 4 matrix; returns false (and leaves *out alone) unless the upper
  // 3 x 3 block is a rotation (|R^T R - I| <= tolerance, det R > 0) and the last
  // row is 0 0 0 1. `why` receives the reason.
  static bool FromMatrix(const Eigen::Matrix4d& m, Rigid3d* out, std::string* why, double tolerance = 1e-6);

  // Rotation angle of the transform's rotation, radians in [0, pi].
  double RotationAngle() const;
};

// The 4 x 4 matrix as JSON rows, [[r00, r01, r02, t0], ..., [0, 0, 0, 1]].
nlohmann::json MatrixRowsJson(const Rigid3d& transform);

// The rotation angle between two rotations, radians.
double RotationAngleBetween(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b);

}  // namespace polescan
