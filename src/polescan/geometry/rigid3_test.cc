#include "polescan/geometry/rigid3.h"

#include <cmath>

#include <gtest/gtest.h>

namespace polescan {
namespace {

TEST(Rigid3d, ComposeAndInvert) {
  const Rigid3d a(Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix(), {10, -20, 30});
  const Rigid3d b(Eigen::AngleAxisd(-1.1, Eigen::Vector3d(0, 1, 0)).toRotationMatrix(), {-5, 0, 2});
  const Eigen::Vector3d x(1, 2, 3);
  EXPECT_LT(((a * b) * x - a * (b * x)).norm(), 1e-12);
  EXPECT_LT((a.Inverse() * (a * x) - x).norm(), 1e-12);
  EXPECT_NEAR(a.RotationAngle(), 0.3, 1e-12);
  EXPECT_NEAR(RotationAngleBetween(a.rotation, a.rotation), 0.0, 1e-15);
  // Tiny and near-half-turn angles are resolved (calibration compares poses to 1e-9 rad).
  for (double angle : {1e-10, 3e-8, M_PI - 1e-7}) {
    const Rigid3d r(Eigen::AngleAxisd(angle, Eigen::Vector3d(-2, 1, 0.5).normalized()).toRotationMatrix(), Eigen::Vector3d::Zero());
    EXPECT_NEAR(r.RotationAngle(), angle, 1e-15 + 1e-12 * angle) << angle;
  }
}

TEST(Rigid3d, MatrixRoundTripAndRejection) {
  const Rigid3d a(Eigen::AngleAxisd(2.0, Eigen::Vector3d(0, 0, 1)).toRotationMatrix(), {1, 2, 3});
  Rigid3d back;
  std::string why;
  ASSERT_TRUE(Rigid3d::FromMatrix(a.ToMatrix(), &back, &why)) << why;
  EXPECT_LT((back.ToMatrix() - a.ToMatrix()).norm(), 1e-15);

  Eigen::Matrix4d scaled = a.ToMatrix();
  scaled.topLeftCorner<3, 3>() *= 1.01;
  EXPECT_FALSE(Rigid3d::FromMatrix(scaled, &back, &why));
  Eigen::Matrix4d mirrored = a.ToMatrix();
  mirrored.col(0) *= -1;
  EXPECT_FALSE(Rigid3d::FromMatrix(mirrored, &back, &why));
  EXPECT_NE(why.find("reflection"), std::string::npos);
  Eigen::Matrix4d bad_row = a.ToMatrix();
  bad_row(3, 0) = 0.5;
  EXPECT_FALSE(Rigid3d::FromMatrix(bad_row, &back, &why));
}

}  // namespace
}  // namespace polescan
