#include "polescan/body/internal/implicit_shapes.h"

#include <cmath>

#include <gtest/gtest.h>

namespace polescan::body_shapes {
namespace {

TEST(SmoothMin, IsMinAwayFromTheSeamAndBelowItNear) {
  EXPECT_DOUBLE_EQ(SmoothMin(1, 50, 20), 1);
  EXPECT_DOUBLE_EQ(SmoothMin(3, -2, 0), -2);
  EXPECT_NEAR(SmoothMin(5, 5, 12), 5 - 2, 1e-12);  // k / 6 at the seam
  EXPECT_LT(SmoothMin(5, 10, 12), 5);
  EXPECT_DOUBLE_EQ(SmoothMin(5, 10, 12), SmoothMin(10, 5, 12));
  EXPECT_DOUBLE_EQ(SmoothMax(1, 50, 20), 50);
}

TEST(Profile, PassesThroughItsKnotsWithoutOvershoot) {
  const Profile p({0, 0.3, 0.6, 1}, {{10, 20, 20, 5}, {1, 1, 1, 1}});
  EXPECT_DOUBLE_EQ(p.Channel(0, 0.3), 20);
  EXPECT_DOUBLE_EQ(p.Channel(0, 0.6), 20);
  EXPECT_DOUBLE_EQ(p.Channel(1, 0.45), 1);
  for (double t = 0.3; t <= 0.6; t += 0.01) EXPECT_LE(p.Channel(0, t), 20 + 1e-12);  // flat between equal knots
  for (double t = 0; t < 0.3; t += 0.01) EXPECT_LE(p.Channel(0, t), p.Channel(0, t + 0.01) + 1e-12);  // monotone
  EXPECT_DOUBLE_EQ(p.Channel(0, -1), 10);
  EXPECT_DOUBLE_EQ(p.Channel(0, 2), 5);
}

TEST(TaperedSegment, IsASignedDistanceBesideAndPastItsEnds) {
  // A round rod of radius 30 along +z from 0 to 200, with hemispherical caps.
  const TaperedSegment rod({0, 0, 0}, {0, 0, 200}, Eigen::Vector3d::UnitX(), {{0, 30, 30}, {1, 30, 30}});
  EXPECT_NEAR(rod.Evaluate({50, 0, 100}), 20, 1e-9);
  EXPECT_NEAR(rod.Evaluate({0, 10, 100}), -20, 1e-9);
  EXPECT_NEAR(rod.Evaluate({0, 0, 250}), 20, 1e-9);
  EXPECT_NEAR(rod.Evaluate({0, 0, -30}), 0, 1e-9);
  // Elliptic section 40 x 20: zero on the ellipse, and about the distance
  // off its ends (the gradient normalisation).
  const TaperedSegment flat({0, 0, 0}, {0, 0, 200}, Eigen::Vector3d::UnitX(), {{0, 40, 20}, {1, 40, 20}});
  EXPECT_NEAR(flat.Evaluate({40, 0, 100}), 0, 1e-9);
  EXPECT_NEAR(flat.Evaluate({0, 20, 100}), 0, 1e-9);
  EXPECT_NEAR(flat.Evaluate({45, 0, 100}), 5, 0.3);
  EXPECT_NEAR(flat.Evaluate({0, 25, 100}), 5, 0.3);
  // A floor cuts it flat.
  TaperedSegment foot({0, 0, 0}, {200, 0, 0}, Eigen::Vector3d::UnitZ(), {{0, 30, 30}, {1, 30, 30}});
  foot.SetFloor(0, 0);
  EXPECT_NEAR(foot.Evaluate({100, 0, -10}), 10, 1e-9);
  EXPECT_LT(foot.Evaluate({100, 0, 10}), 0);
}

TEST(Ellipsoid, ZeroOnItsSurfaceAndAboutTheDistanceNearIt) {
  const Eigen::Matrix3d turn = Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Ellipsoid e({10, 20, 30}, {60, 30, 20}, turn);
  for (const Eigen::Vector3d& axis : {Eigen::Vector3d(60, 0, 0), Eigen::Vector3d(0, 30, 0), Eigen::Vector3d(0, 0, 20)}) {
    const Eigen::Vector3d surface = Eigen::Vector3d(10, 20, 30) + turn * axis;
    EXPECT_NEAR(e.Evaluate(surface), 0, 1e-9);
    EXPECT_NEAR(e.Evaluate(surface + 3 * (turn * axis.normalized())), 3, 0.2);
  }
  EXPECT_LT(e.Evaluate({10, 20, 30}), 0);
}

TEST(Loft, SectionsAreSuperellipses) {
  // An elliptic column (n = 2), 120 deep in front, 80 behind, 150 across.
  const Loft loft({{0, 150, 120, 80, 10, 2}, {500, 150, 120, 80, 10, 2}}, 20, 20);
  EXPECT_NEAR(loft.Evaluate({130, 0, 250}), 0, 1e-9);
  EXPECT_NEAR(loft.Evaluate({-70, 0, 250}), 0, 1e-9);
  EXPECT_NEAR(loft.Evaluate({10, 150, 250}), 0, 1e-9);
  EXPECT_NEAR(loft.Evaluate({140, 0, 250}), 10, 0.5);
  EXPECT_LT(loft.Evaluate({10, 0, 250}), 0);
  // Rounded ends: the top is at 500, its rim pulled in by the rounding.
  EXPECT_NEAR(loft.Evaluate({10, 0, 510}), 10, 1e-6);
  EXPECT_GT(loft.Evaluate({129, 0, 499}), 0);
}

TEST(Perimeters, EllipseAndSquare) {
  EXPECT_NEAR(SuperellipsePerimeter(150, 100, 2), EllipsePerimeter(150, 100), 0.02);
  EXPECT_NEAR(EllipsePerimeter(100, 100), 2 * M_PI * 100, 1e-9);
  // Large exponents approach the rectangle.
  EXPECT_NEAR(SuperellipsePerimeter(150, 100, 40), 4 * 250, 25);
  EXPECT_GT(SuperellipsePerimeter(150, 100, 3), SuperellipsePerimeter(150, 100, 2.5));
}

}  // namespace
}  // namespace polescan::body_shapes
