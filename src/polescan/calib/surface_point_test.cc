#include "polescan/calib/surface_point.h"

#include <cmath>
#include <functional>
#include <limits>

#include <gtest/gtest.h>

#include "polescan/util/random.h"

namespace polescan {
namespace {

// A range image of the surface `depth_along_ray` (ray (x, y, 1) -> z, NaN: no surface).
RangeImage Synthetic(const std::function<double(const Eigen::Vector3d&)>& depth_along_ray, double noise_mm = 0) {
  RangeImage image;
  image.id = "T";
  image.width = 80;
  image.height = 60;
  image.camera.width = 80;
  image.camera.height = 60;
  image.camera.fx = image.camera.fy = 800;  // 6 px at 1 m: 7.5 mm, as the rig's cameras
  image.camera.cx = 39.5;
  image.camera.cy = 29.5;
  image.xyz_mm.assign(image.num_pixels() * 3, std::numeric_limits<float>::quiet_NaN());
  image.mask.assign(image.num_pixels(), kRangeLowContrast);
  Random random(7);
  for (int v = 0; v < image.height; ++v) {
    for (int u = 0; u < image.width; ++u) {
      const Eigen::Vector3d ray = image.camera.PixelToRay(Eigen::Vector2d(u, v));
      const double z = depth_along_ray(ray);
      if (!std::isfinite(z)) continue;
      const Eigen::Vector3d p = ray * (z + noise_mm * random.Normal());
      const std::size_t i = std::size_t(v) * 80 + std::size_t(u);
      for (int k = 0; k < 3; ++k) image.xyz_mm[3 * i + std::size_t(k)] = float(p[k]);
      image.mask[i] = kRangeValid;
    }
  }
  return image;
}

// A tilted plane n . X = d.
double PlaneDepth(const Eigen::Vector3d& ray) {
  const Eigen::Vector3d n = Eigen::Vector3d(0.3, -0.2, 1).normalized();
  return 1000 * n.z() / n.dot(ray);
}

TEST(SurfacePoint, OnATiltedPlaneAtSubPixel) {
  const RangeImage image = Synthetic(PlaneDepth);
  const Eigen::Vector2d pixel(31.37, 22.81);
  SurfacePoint s;
  ASSERT_TRUE(SurfacePointAt(image, pixel, {}, &s));
  const Eigen::Vector3d ray = image.camera.PixelToRay(pixel);
  // float storage of the samples limits it to about 1e-4 mm.
  EXPECT_LT((s.point - ray * PlaneDepth(ray)).norm(), 1e-3);
  EXPECT_GE(s.points, 100);
}

TEST(SurfacePoint, OnASphereAndAveragingNoise) {
  const Eigen::Vector3d centre(30, -20, 1200);
  const double radius = 200;
  const auto sphere = [&](const Eigen::Vector3d& ray) {
    const Eigen::Vector3d d = ray.normalized();
    const double b = d.dot(centre), c = centre.squaredNorm() - radius * radius;
    const double disc = b * b - c;
    if (disc < 0) return std::numeric_limits<double>::quiet_NaN();
    return (b - std::sqrt(disc)) * d.z();  // z of the near hit
  };
  const Eigen::Vector2d pixel(44.6, 25.2);
  const Eigen::Vector3d ray = Synthetic(sphere).camera.PixelToRay(pixel);
  const Eigen::Vector3d truth = ray * sphere(ray);
  SurfacePoint s;
  ASSERT_TRUE(SurfacePointAt(Synthetic(sphere), pixel, {}, &s));
  EXPECT_LT((s.point - truth).norm(), 0.01);
  // Range noise of 0.3 mm per pixel averages to well under 0.1 mm.
  ASSERT_TRUE(SurfacePointAt(Synthetic(sphere, 0.3), pixel, {}, &s));
  EXPECT_LT((s.point - truth).norm(), 0.1);
  EXPECT_NEAR(s.rms_mm, 0.3, 0.08);
}

TEST(SurfacePoint, RefusesUncoveredAndOccludedDiscs) {
  // No surface right of column 31: a silhouette at the position asked for.
  const RangeImage edge = Synthetic([](const Eigen::Vector3d& ray) {
    return ray.x() * 800 + 39.5 > 31.2 ? std::numeric_limits<double>::quiet_NaN() : PlaneDepth(ray);
  });
  SurfacePoint s;
  EXPECT_FALSE(SurfacePointAt(edge, Eigen::Vector2d(31.5, 30), {}, &s));
  EXPECT_TRUE(SurfacePointAt(edge, Eigen::Vector2d(24.5, 30), {}, &s));
  // An occluder 150 mm in front over the left half of the disc: refused, not averaged in.
  const RangeImage occluded = Synthetic([](const Eigen::Vector3d& ray) {
    return PlaneDepth(ray) - (ray.x() * 800 + 39.5 < 30 ? 150 : 0);
  });
  EXPECT_FALSE(SurfacePointAt(occluded, Eigen::Vector2d(30.2, 30), {}, &s));
  // At the image border: nothing on one side.
  EXPECT_FALSE(SurfacePointAt(Synthetic(PlaneDepth), Eigen::Vector2d(-0.2, 30), {}, &s));
}

}  // namespace
}  // namespace polescan
