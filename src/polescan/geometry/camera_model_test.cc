#include "polescan/geometry/camera_model.h"

#include <gtest/gtest.h>

namespace polescan {
namespace {

CameraModel DistortedVga() {
  CameraModel c;
  c.width = 640;
  c.height = 480;
  c.fx = 800;
  c.fy = 802;
  c.cx = 319.5;
  c.cy = 239.5;
  c.distortion = {-0.21, 0.09, 0.0007, -0.0004, -0.01};
  return c;
}

TEST(CameraModel, ProjectThenRayIsIdentityAcrossTheImage) {
  const CameraModel camera = DistortedVga();
  for (double u = -0.5; u <= 639.5; u += 64) {
    for (double v = -0.5; v <= 479.5; v += 48) {
      const Eigen::Vector3d ray = camera.PixelToRay({u, v});
      const Eigen::Vector2d back = camera.Project(ray * 1234.0);
      EXPECT_NEAR(back.x(), u, 1e-6);
      EXPECT_NEAR(back.y(), v, 1e-6);
    }
  }
}

TEST(CameraModel, MatchesOpenCvConventionsForThePrincipalPoint) {
  const CameraModel camera = DistortedVga();
  // A point on the optical axis lands on the principal point, whatever the distortion.
  const Eigen::Vector2d p = camera.Project({0, 0, 1000});
  EXPECT_DOUBLE_EQ(p.x(), 319.5);
  EXPECT_DOUBLE_EQ(p.y(), 239.5);
  // +x right, +y down.
  EXPECT_GT(camera.Project({10, 0, 1000}).x(), 319.5);
  EXPECT_GT(camera.Project({0, 10, 1000}).y(), 239.5);
}

TEST(CameraModel, Validation) {
  CameraModel camera = DistortedVga();
  EXPECT_EQ(camera.Validate(), "");
  camera.fx = -1;
  EXPECT_NE(camera.Validate(), "");
  Eigen::Matrix3d k = Eigen::Matrix3d::Identity();
  k(2, 0) = 1;
  std::string why;
  EXPECT_FALSE(camera.SetK(k, &why));
  EXPECT_FALSE(why.empty());
}

TEST(CodedAxes, RoundTripThroughStrings) {
  for (CodedAxes axes : {CodedAxes::kU, CodedAxes::kV, CodedAxes::kUV}) {
    CodedAxes parsed;
    ASSERT_TRUE(CodedAxesFromString(ToString(axes), &parsed));
    EXPECT_EQ(parsed, axes);
  }
  CodedAxes parsed;
  EXPECT_FALSE(CodedAxesFromString("w", &parsed));
}

}  // namespace
}  // namespace polescan
