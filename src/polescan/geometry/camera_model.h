// Pinhole camera with Brown-Conrady lens distortion, the model of OpenCV
// (k1 k2 p1 p2 k3). Camera frame: x right, y down, z forward (OpenCV).
// Pixel centres lie at integer coordinates: the centre of the top-left pixel
// is (0, 0) and the image spans [-0.5, width - 0.5] x [-0.5, height - 0.5].
//
//   normalised  (x, y) = (X / Z, Y / Z)
//   distorted   (xd, yd) = radial(r^2) * (x, y) + tangential(x, y)
//   pixel       u = fx * xd + skew * yd + cx,  v = fy * yd + cy
//
// A projector or laser scanner uses the same model, its "pixels" being the
// positions of its patterns (projector columns u, rows v).
#pragma once

#include <array>
#include <string>

#include <Eigen/Core>

namespace polescan {

struct CameraModel {
  int width = 0;   // pixels
  int height = 0;  // pixels
  double fx = 0, fy = 0;      // focal lengths, pixels
  double cx = 0, cy = 0;      // principal point, pixels (pixel-centre convention above)
  double skew = 0;            // pixels; 0 for square-pixel sensors
  std::array<double, 5> distortion{0, 0, 0, 0, 0};  // k1 k2 p1 p2 k3 (OpenCV order)

  Eigen::Matrix3d K() const;
  // Sets fx fy cx cy skew from a 3 x 3 upper-triangular K; false when K is not one.
  bool SetK(const Eigen::Matrix3d& k, std::string* why);
  // Returns "" when valid, else the reason (sizes, focal lengths, finite values).
  std::string Validate() const;

  bool HasDistortion() const;
  // Normalised image coordinates -> distorted normalised coordinates.
  Eigen::Vector2d Distort(const Eigen::Vector2d& normalized) const;
  // Inverse of Distort by fixed-point iteration (exact for no distortion).
  Eigen::Vector2d Undistort(const Eigen::Vector2d& distorted) const;
  // Camera-frame point -> pixel. The point must have z > 0.
  Eigen::Vector2d Project(const Eigen::Vector3d& point_in_camera) const;
  // Pixel -> unit-free ray direction (x, y, 1) in the camera frame.
  Eigen::Vector3d PixelToRay(const Eigen::Vector2d& pixel) const;
  bool Contains(const Eigen::Vector2d& pixel) const {
    return pixel.x() >= -0.5 && pixel.y() >= -0.5 && pixel.x() < width - 0.5 && pixel.y() < height - 0.5;
  }
};

// The lens model itself, written once for every number type: double for
// CameraModel and ceres::Jet for the calibration's automatic differentiation
// (calib/*_cost.h). The operation order is part of the contract: the plain
// and the differentiated projections give the same bits for the same inputs.
//
// Normalised image coordinates (x, y) -> distorted normalised (xd, yd).
template <typename T>
void DistortBrownConrady(const std::array<double, 5>& distortion, const T& x, const T& y, T* xd, T* yd) {
  const double k1 = distortion[0], k2 = distortion[1], p1 = distortion[2], p2 = distortion[3], k3 = distortion[4];
  const T r2 = x * x + y * y;
  const T radial = T(1.0) + r2 * (k1 + r2 * (k2 + r2 * k3));
  *xd = radial * x + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x);
  *yd = radial * y + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y;
}

// Camera-frame point (3 values, z > 0) -> pixel (2 values); CameraModel::Project.
template <typename T>
void ProjectBrownConrady(const CameraModel& camera, const T* point_in_camera, T* pixel) {
  const T x = point_in_camera[0] / point_in_camera[2], y = point_in_camera[1] / point_in_camera[2];
  T xd, yd;
  DistortBrownConrady(camera.distortion, x, y, &xd, &yd);
  pixel[0] = camera.fx * xd + camera.skew * yd + camera.cx;
  pixel[1] = camera.fy * yd + camera.cy;
}

// Which projector coordinates the patterns encode.
enum class CodedAxes { kU, kV, kUV };
std::string ToString(CodedAxes axes);
// Returns false for anything but "u", "v", "uv".
bool CodedAxesFromString(const std::string& text, CodedAxes* axes);

enum class ProjectorKind { kLaserSlitScanner, kProjector };
std::string ToString(ProjectorKind kind);
bool ProjectorKindFromString(const std::string& text, ProjectorKind* kind);

// The light source of a rangefinder. A laser slit scanner sweeps light planes
// along one axis (its width x height are the slit positions along each axis;
// only the coded one matters); a projector is a full pinhole light source.
struct ProjectorModel {
  ProjectorKind kind = ProjectorKind::kProjector;
  CodedAxes coded_axes = CodedAxes::kV;
  CameraModel lens;  // intrinsics and distortion in projector pixels
};

}  // namespace polescan
