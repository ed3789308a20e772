#include "polescan/geometry/rigid3.h"

#include <algorithm>
#include <cmath>

namespace polescan {

Eigen::Matrix4d Rigid3d::ToMatrix() const {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = rotation;
  m.topRightCorner<3, 1>() = translation;
  return m;
}

bool Rigid3d::FromMatrix(const Eigen::Matrix4d& m, Rigid3d* out, std::string* why, double tolerance) {
  if (!m.allFinite()) {
    if (why) *why = "contains a non-finite value";
    return false;
  }
  const Eigen::RowVector4d last_row = m.row(3);
  if ((last_row - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > tolerance) {
    if (why) *why = "last row is not 0 0 0 1";
    return false;
  }
  const Eigen::Matrix3d r = m.topLeftCorner<3, 3>();
  const double orthogonality_error = (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (orthogonality_error > tolerance) {
    if (why) *why = "rotation block is not orthonormal (|R^T R - I| = " + std::to_string(orthogonality_error) + ")";
    return false;
  }
  if (r.determinant() <= 0) {
    if (why) *why = "rotation block is a reflection (det < 0)";
    return false;
  }
  *out = Rigid3d(r, m.topRightCorner<3, 1>());
  return true;
}

double Rigid3d::RotationAngle() const {
  // atan2 of sine and cosine: exact near 0 and pi, where acos of the trace
  // alone cannot resolve angles below about 1e-8 rad.
  const Eigen::Vector3d axis_times_sine(rotation(2, 1) - rotation(1, 2), rotation(0, 2) - rotation(2, 0),
                                        rotation(1, 0) - rotation(0, 1));
  return std::atan2(0.5 * axis_times_sine.norm(), 0.5 * (rotation.trace() - 1.0));
}

nlohmann::json MatrixRowsJson(const Rigid3d& transform) {
  const Eigen::Matrix4d m = transform.ToMatrix();
  nlohmann::json rows = nlohmann::json::array();
  for (int i = 0; i < 4; ++i) rows.push_back({m(i, 0), m(i, 1), m(i, 2), m(i, 3)});
  return rows;
}

double RotationAngleBetween(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Rigid3d(a.transpose() * b, Eigen::Vector3d::Zero()).RotationAngle();
}

}  // namespace polescan
