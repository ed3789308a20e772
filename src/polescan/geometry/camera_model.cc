#include "polescan/geometry/camera_model.h"

#include <cmath>

#include <Eigen/LU>

namespace polescan {

Eigen::Matrix3d CameraModel::K() const {
  Eigen::Matrix3d k;
  k << fx, skew, cx, 0, fy, cy, 0, 0, 1;
  return k;
}

bool CameraModel::SetK(const Eigen::Matrix3d& k, std::string* why) {
  if (!k.allFinite() || k(1, 0) != 0 || k(2, 0) != 0 || k(2, 1) != 0 || k(2, 2) != 1) {
    if (why) *why = "K must be upper triangular with K[2][2] = 1";
    return false;
  }
  fx = k(0, 0);
  skew = k(0, 1);
  cx = k(0, 2);
  fy = k(1, 1);
  cy = k(1, 2);
  return true;
}

std::string CameraModel::Validate() const {
  if (width <= 0 || height <= 0) return "width and height must be positive";
  if (!(std::isfinite(fx) && std::isfinite(fy) && fx > 0 && fy > 0)) return "focal lengths must be finite and positive";
  if (!(std::isfinite(cx) && std::isfinite(cy) && std::isfinite(skew))) return "principal point and skew must be finite";
  for (double d : distortion) {
    if (!std::isfinite(d)) return "distortion coefficients must be finite";
  }
  return "";
}

bool CameraModel::HasDistortion() const {
  for (double d : distortion) {
    if (d != 0) return true;
  }
  return false;
}

Eigen::Vector2d CameraModel::Distort(const Eigen::Vector2d& n) const {
  Eigen::Vector2d d;
  DistortBrownConrady(distortion, n.x(), n.y(), &d.x(), &d.y());
  return d;
}

Eigen::Vector2d CameraModel::Undistort(const Eigen::Vector2d& d) const {
  if (!HasDistortion()) return d;
  // Newton iterations on Distort(n) = d with a numeric Jacobian; converges in a
  // few steps for lens distortion of real cameras.
  Eigen::Vector2d n = d;
  for (int iteration = 0; iteration < 20; ++iteration) {
    const Eigen::Vector2d residual = Distort(n) - d;
    if (residual.squaredNorm() < 1e-24) break;
    constexpr double kStep = 1e-7;
    Eigen::Matrix2d jacobian;
    jacobian.col(0) = (Distort(n + Eigen::Vector2d(kStep, 0)) - Distort(n)) / kStep;
    jacobian.col(1) = (Distort(n + Eigen::Vector2d(0, kStep)) - Distort(n)) / kStep;
    n -= jacobian.partialPivLu().solve(residual);
  }
  return n;
}

Eigen::Vector2d CameraModel::Project(const Eigen::Vector3d& p) const {
  Eigen::Vector2d pixel;
  ProjectBrownConrady(*this, p.data(), pixel.data());
  return pixel;
}

Eigen::Vector3d CameraModel::PixelToRay(const Eigen::Vector2d& pixel) const {
  const double yd = (pixel.y() - cy) / fy;
  const double xd = (pixel.x() - cx - skew * yd) / fx;
  const Eigen::Vector2d n = Undistort(Eigen::Vector2d(xd, yd));
  return {n.x(), n.y(), 1.0};
}

std::string ToString(CodedAxes axes) {
  switch (axes) {
    case CodedAxes::kU: return "u";
    case CodedAxes::kV: return "v";
    case CodedAxes::kUV: return "uv";
  }
  return "?";
}

bool CodedAxesFromString(const std::string& text, CodedAxes* axes) {
  if (text == "u") *axes = CodedAxes::kU;
  else if (text == "v") *axes = CodedAxes::kV;
  else if (text == "uv") *axes = CodedAxes::kUV;
  else return false;
  return true;
}

std::string ToString(ProjectorKind kind) {
  return kind == ProjectorKind::kLaserSlitScanner ? "laser-slit-scanner" : "projector";
}

bool ProjectorKindFromString(const std::string& text, ProjectorKind* kind) {
  if (text == "laser-slit-scanner") *kind = ProjectorKind::kLaserSlitScanner;
  else if (text == "projector") *kind = ProjectorKind::kProjector;
  else return false;
  return true;
}

}  // namespace polescan
