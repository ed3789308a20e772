#include "polescan/geometry/triangulation.h"

#include <cmath>

#include <Eigen/Geometry>

namespace polescan {

LightPlane ProjectorLightPlane(const CameraModel& projector, const Rigid3d& camera_from_projector, bool axis_is_u,
                               double coordinate) {
  // Two projector rays on the line of constant coordinate span the plane with the centre.
  Eigen::Vector2d a, b;
  if (axis_is_u) {
    a = Eigen::Vector2d(coordinate, projector.cy - 0.25 * projector.height);
    b = Eigen::Vector2d(coordinate, projector.cy + 0.25 * projector.height);
  } else {
    a = Eigen::Vector2d(projector.cx - 0.25 * projector.width, coordinate);
    b = Eigen::Vector2d(projector.cx + 0.25 * projector.width, coordinate);
  }
  const Eigen::Vector3d ray_a = camera_from_projector.rotation * projector.PixelToRay(a);
  const Eigen::Vector3d ray_b = camera_from_projector.rotation * projector.PixelToRay(b);
  LightPlane plane;
  plane.normal = ray_a.cross(ray_b).normalized();
  plane.offset = plane.normal.dot(camera_from_projector.translation);
  return plane;
}

std::optional<Eigen::Vector3d> IntersectRayPlane(const Eigen::Vector3d& ray_in_camera, const LightPlane& plane) {
  const double denominator = plane.normal.dot(ray_in_camera);
  if (std::abs(denominator) < 1e-12 * ray_in_camera.norm()) return std::nullopt;
  const double t = plane.offset / denominator;
  if (t <= 0) return std::nullopt;
  return Eigen::Vector3d(t * ray_in_camera);
}

std::optional<Eigen::Vector3d> TriangulateRays(const Eigen::Vector3d& ray_in_camera, const CameraModel& projector,
                                               const Rigid3d& camera_from_projector, const Eigen::Vector2d& projector_pixel,
                                               double* gap_mm) {
  const Eigen::Vector3d d1 = ray_in_camera.normalized();
  const Eigen::Vector3d d2 = (camera_from_projector.rotation * projector.PixelToRay(projector_pixel)).normalized();
  const Eigen::Vector3d o2 = camera_from_projector.translation;
  // Closest points o1 + s d1 and o2 + t d2 with o1 = 0.
  const double b = d1.dot(d2);
  const double denominator = 1 - b * b;
  if (denominator < 1e-12) return std::nullopt;
  const double d = d1.dot(-o2), e = d2.dot(-o2);
  const double s = (b * e - d) / denominator;
  const double t = (e - b * d) / denominator;
  if (s <= 0) return std::nullopt;
  const Eigen::Vector3d p1 = s * d1, p2 = o2 + t * d2;
  if (gap_mm) *gap_mm = (p1 - p2).norm();
  return Eigen::Vector3d(0.5 * (p1 + p2));
}

}  // namespace polescan
