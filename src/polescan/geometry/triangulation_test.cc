#include "polescan/geometry/triangulation.h"

#include <gtest/gtest.h>

namespace polescan {
namespace {

CameraModel Pinhole(int width, int height, double f) {
  CameraModel c;
  c.width = width;
  c.height = height;
  c.fx = c.fy = f;
  c.cx = 0.5 * (width - 1);
  c.cy = 0.5 * (height - 1);
  return c;
}

// A projector 330 mm above the camera (camera -y), turned down to meet the
// camera axis at 1 m, like the paper's rangefinder.
Rigid3d CameraFromProjector() {
  const Eigen::Vector3d centre(0, -330, 0);
  const Eigen::Vector3d z = (Eigen::Vector3d(0, 0, 1000) - centre).normalized();
  Eigen::Matrix3d r;
  r.col(0) = Eigen::Vector3d::UnitX();
  r.col(2) = z;
  r.col(1) = z.cross(Eigen::Vector3d::UnitX());
  return Rigid3d(r, centre);
}

TEST(Triangulation, PlaneAndRaysRecoverAPoint) {
  const CameraModel camera = Pinhole(640, 480, 811);
  CameraModel projector = Pinhole(1024, 1024, 887);
  const Rigid3d camera_from_projector = CameraFromProjector();
  for (const Eigen::Vector3d& point : {Eigen::Vector3d(0, 0, 1000), Eigen::Vector3d(120, -80, 850),
                                      Eigen::Vector3d(-200, 150, 1300)}) {
    const Eigen::Vector2d pixel = camera.Project(point);
    const Eigen::Vector2d projector_pixel = projector.Project(camera_from_projector.Inverse() * point);
    const Eigen::Vector3d ray = camera.PixelToRay(pixel);
    const LightPlane plane = ProjectorLightPlane(projector, camera_from_projector, false, projector_pixel.y());
    const auto from_plane = IntersectRayPlane(ray, plane);
    ASSERT_TRUE(from_plane);
    EXPECT_LT((*from_plane - point).norm(), 1e-6);
    double gap = -1;
    const auto from_rays = TriangulateRays(ray, projector, camera_from_projector, projector_pixel, &gap);
    ASSERT_TRUE(from_rays);
    EXPECT_LT((*from_rays - point).norm(), 1e-6);
    EXPECT_LT(gap, 1e-6);
  }
}

TEST(Triangulation, OneStripeAtOneMetreIsAboutThreeMillimetres) {
  // Depth step of one projector row at 1 m: z^2 / (f_p * baseline) ~ 3.4 mm.
  const CameraModel camera = Pinhole(640, 480, 811);
  const CameraModel projector = Pinhole(1024, 1024, 887);
  const Rigid3d camera_from_projector = CameraFromProjector();
  const Eigen::Vector3d ray = camera.PixelToRay({319.5, 239.5});
  const auto a = IntersectRayPlane(ray, ProjectorLightPlane(projector, camera_from_projector, false, 511.5));
  const auto b = IntersectRayPlane(ray, ProjectorLightPlane(projector, camera_from_projector, false, 512.5));
  ASSERT_TRUE(a && b);
  EXPECT_NEAR(a->z(), 1000.0, 1e-6);
  EXPECT_NEAR(std::abs(b->z() - a->z()), 1000.0 * 1000.0 / (887.0 * 330.0) * (1 + 0.33 * 0.33), 0.3);
}

}  // namespace
}  // namespace polescan
