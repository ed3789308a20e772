#include "polescan/measure/body_measurements.h"

#include <cmath>

#include <gtest/gtest.h>

#include "polescan/measure/internal/test_shapes.h"
#include "polescan/util/error.h"

namespace polescan {
namespace {

using testing::Append;
using testing::Ellipse;
using testing::EllipsePerimeter;
using testing::Prism;
using testing::Rectangle;

// A body of separate closed pieces with known answers: an elliptic trunk
// (depth 240, breadth 320) from 800 to 1500 mm, a round neck of radius 60 up
// to 1600, a box head up to 1750, and two round legs of radius 90 at y = +-100.
struct BlockBody {
  TriangleMesh mesh;
  Landmarks landmarks;
  BlockBody() {
    mesh = Prism(Ellipse(120, 160, 2000), 800, 1500);
    Append(mesh, Prism(Ellipse(60, 60, 2000), 1500, 1600));
    Append(mesh, Prism(Rectangle(-100, -80, 100, 80), 1600, 1750));
    Append(mesh, Prism(Ellipse(90, 90, 2000, {0, 100}), 0, 800));
    Append(mesh, Prism(Ellipse(90, 90, 2000, {0, -100}), 0, 800));
    landmarks = {{kLandmarkChestPointLeft, {120, 60, 1300}},  {kLandmarkChestPointRight, {120, -60, 1300}},
                 {kLandmarkOmphalion, {120, 0, 1050}},        {kLandmarkButtockPoint, {-120, -30, 900}},
                 {kLandmarkNeckFront, {60, 0, 1550}},         {kLandmarkNeckBack, {-60, 0, 1550}},
                 {kLandmarkGlutealFurrowRight, {-90, -100, 780}}, {kLandmarkCrotch, {0, 0, 800}},
                 {kLandmarkAcromionLeft, {0, 180, 1450}},     {kLandmarkAcromionRight, {0, -180, 1450}},
                 {kLandmarkRadialeRight, {0, -400, 1200}},    {kLandmarkStylionRight, {0, -400, 950}},
                 {kLandmarkAxillaLeft, {0, 170, 1380}},       {kLandmarkAxillaRight, {0, -170, 1380}}};
  }
};

TEST(BodyMeasurements, BlockBodyHasItsAnalyticMeasurements) {
  const BlockBody body;
  const BodyMeasurements m = MeasureBody(body.mesh, body.landmarks);
  ASSERT_EQ(m.values_mm.size(), BodyMeasurementKeys().size());
  const double trunk = EllipsePerimeter(120, 160);
  EXPECT_NEAR(m.values_mm.at(kStature), 1750, 1e-9);
  EXPECT_NEAR(m.values_mm.at(kChestGirth), trunk, 0.01);
  EXPECT_NEAR(m.values_mm.at(kWaistGirth), trunk, 0.01);
  EXPECT_NEAR(m.values_mm.at(kHipGirth), trunk, 0.01);
  EXPECT_NEAR(m.values_mm.at(kNeckGirth), 2 * M_PI * 60, 0.01);
  EXPECT_NEAR(m.values_mm.at(kThighGirth), 2 * M_PI * 90, 0.01);
  EXPECT_NEAR(m.values_mm.at(kCrotchHeight), 800, 1e-9);
  EXPECT_NEAR(m.values_mm.at(kArmLength), std::hypot(220, 250) + 250, 1e-9);
  EXPECT_NEAR(m.values_mm.at(kShoulderBreadth), 360, 1e-9);
  EXPECT_EQ(m.girths.at(kThighGirth).num_contours, 2);
  EXPECT_EQ(m.girths.at(kThighGirth).selected.size(), 1u);
}

TEST(BodyMeasurements, HipGirthBelowTheCrotchGoesAroundBothThighs) {
  BlockBody body;
  body.landmarks[kLandmarkButtockPoint] = {-90, -100, 700};
  const BodyMeasurements m = MeasureBody(body.mesh, body.landmarks);
  // Both legs (the mirror of the buttock point selects the left one): a stadium.
  EXPECT_EQ(m.girths.at(kHipGirth).selected.size(), 2u);
  EXPECT_NEAR(m.values_mm.at(kHipGirth), 2 * 200 + 2 * M_PI * 90, 0.01);
}

TEST(BodyMeasurements, ChestGirthLeavesOutArmsThatTouchTheChest) {
  BlockBody body;
  // A trunk 240 deep and 320 broad with arms 80 thick hanging against its sides
  // (one contour, a plus sign): the armpit planes at y = +-160 cut the arms off
  // and the tape is the trunk's 2 (240 + 320).
  const std::vector<Eigen::Vector2d> plus = {{120, -160}, {120, 160},  {40, 160},   {40, 240},   {-40, 240},
                                             {-40, 160},  {-120, 160}, {-120, -160}, {-40, -160}, {-40, -240},
                                             {40, -240},  {40, -160}};
  TriangleMesh mesh = Prism(plus, 800, 1500);
  Append(mesh, Prism(Ellipse(60, 60, 2000), 1500, 1600));
  Append(mesh, Prism(Rectangle(-100, -80, 100, 80), 1600, 1750));
  Append(mesh, Prism(Ellipse(90, 90, 2000, {0, 100}), 0, 800));
  Append(mesh, Prism(Ellipse(90, 90, 2000, {0, -100}), 0, 800));
  body.landmarks[kLandmarkAxillaLeft] = {0, 160, 1380};
  body.landmarks[kLandmarkAxillaRight] = {0, -160, 1380};
  EXPECT_NEAR(MeasureBody(mesh, body.landmarks).values_mm.at(kChestGirth), 2 * (240 + 320), 1e-9);
  // Armpit planes beyond the arms: the tape goes around them too.
  body.landmarks[kLandmarkAxillaLeft] = {0, 400, 1380};
  body.landmarks[kLandmarkAxillaRight] = {0, -400, 1380};
  EXPECT_NEAR(MeasureBody(mesh, body.landmarks).values_mm.at(kChestGirth), 2 * 320 + 2 * 80 + 4 * std::hypot(80, 80),
              1e-9);
}

TEST(BodyMeasurements, NeckGirthIsPerpendicularToTheNeckAxis) {
  BlockBody body;
  // A neck leaning 20 degrees forward: tape landmarks on the plane
  // perpendicular to its axis give the circle, not the horizontal ellipse.
  const double tilt = 20 * M_PI / 180;
  TriangleMesh neck = Prism(Ellipse(60, 60, 2000), -60, 60);
  const Eigen::Vector3d axis(std::sin(tilt), 0, std::cos(tilt)), front(std::cos(tilt), 0, -std::sin(tilt));
  const Eigen::Vector3d centre(0, 0, 1550);
  for (auto& v : neck.vertices) v = centre + v.x() * front + v.y() * Eigen::Vector3d::UnitY() + v.z() * axis;
  TriangleMesh mesh = Prism(Ellipse(120, 160, 200), 800, 1450);
  Append(mesh, neck);
  body.landmarks[kLandmarkNeckFront] = centre + 60 * front;
  body.landmarks[kLandmarkNeckBack] = centre - 60 * front;
  const Plane plane = NeckGirthPlane(body.landmarks);
  EXPECT_NEAR(plane.normal.dot(axis), 1.0, 1e-12);
  const Plane horizontal = Plane::Horizontal(1550);
  const Girth tape = MeasureGirth(SliceMesh(mesh, plane), plane, {centre});
  EXPECT_NEAR(tape.girth_mm, 2 * M_PI * 60, 0.01);
  const Girth level = MeasureGirth(SliceMesh(mesh, horizontal), horizontal, {centre});
  EXPECT_NEAR(level.girth_mm, EllipsePerimeter(60 / std::cos(tilt), 60), 0.01);
}

TEST(BodyMeasurements, CrotchRayFindsTheFirstSurfaceAbove) {
  const BlockBody body;
  EXPECT_NEAR(*FirstHitAbove(body.mesh, 0, 0, -10), 800, 1e-9);
  EXPECT_NEAR(*FirstHitAbove(body.mesh, 0, 100, -10), 0, 1e-9);  // inside a leg: its sole
  EXPECT_NEAR(*FirstHitAbove(body.mesh, 0, 100, 1), 800, 1e-9);   // then its top
  EXPECT_FALSE(FirstHitAbove(body.mesh, 500, 0, -10).has_value());
  Landmarks outside = body.landmarks;
  outside[kLandmarkCrotch] = {500, 0, 800};
  try {
    MeasureCrotchHeight(body.mesh, outside);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("crotch_height"), std::string::npos) << e.what();
  }
}

TEST(BodyMeasurements, MissingLandmarksAreNamed) {
  BlockBody body;
  body.landmarks.erase(kLandmarkNeckBack);
  try {
    MeasureBody(body.mesh, body.landmarks);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "landmarks: neck_back: missing");
  }
}

}  // namespace
}  // namespace polescan
