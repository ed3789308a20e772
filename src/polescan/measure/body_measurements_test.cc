#include "polescan/measure/body_measurements.h"

#include <cmath>
#include <tuple>

#include <gtest/gtest.h>

#include "polescan/measure/internal/test_shapes.h"
#include "polescan/util/error.h"
#include "tests/support/testing.h"

namespace polescan {
namespace {

using testing::Append;
using testing::Ellipse;
using testing::EllipsePerimeter;
using testing::ErrorOf;
using testing::Prism;
using testing::Rectangle;
using testing::Revolution;

// The right leg, turned about (0, -100): (height, radius), mm. The ankle's
// narrowest (45) and the calf's widest (65) stretches are cylinders, so the
// searches' answers are exact; the knee (mid-patella at 500) and the ankle
// bone (100) have the same radius, so the line between the landmarks on the
// leg's outer side is parallel to its axis.
const std::vector<std::pair<double, double>> kRightLeg = {
    {0, 70},    {80, 70},   {100, 60},  {140, 45},  {180, 45},  {260, 55}, {340, 65},
    {380, 65},  {440, 58},  {500, 60},  {560, 70},  {700, 90},  {800, 90}};
// The right arm, turned about its axis from the shoulder kArmStart along
// kArmDirection (40 degrees out from the vertical): (distance along the axis,
// radius), mm. Acromion, radiale and stylion lie on its outer side at radius 32.
const std::vector<std::pair<double, double>> kRightArm = {
    {0, 50},     {40, 50},   {120, 45}, {180, 45}, {300, 32},
    {420, 40},   {510, 32},  {590, 32}, {640, 40}};
constexpr double kArmAbduction = 40 * M_PI / 180;
const Eigen::Vector3d kArmStart(0, -230, 1440);
const Eigen::Vector3d kArmDirection(0, -std::sin(kArmAbduction), -std::cos(kArmAbduction));
// Perpendicular to the arm in the frontal plane, outwards and up.
const Eigen::Vector3d kArmOutside(0, -std::cos(kArmAbduction), std::sin(kArmAbduction));

Eigen::Vector3d OnTheArm(double along, double radius) { return kArmStart + along * kArmDirection + radius * kArmOutside; }

// A body of separate closed pieces with known answers: an elliptic trunk
// (depth 240, breadth 320) from 800 to 1500 mm, a round neck of radius 60 up
// to 1600, a box head up to 1750, a round left leg of radius 90 at y = 100,
// the right leg kRightLeg and the right arm kRightArm.
struct BlockBody {
  TriangleMesh mesh;
  Landmarks landmarks;
  BlockBody() {
    mesh = Prism(Ellipse(120, 160, 2000), 800, 1500);
    Append(mesh, Prism(Ellipse(60, 60, 2000), 1500, 1600));
    Append(mesh, Prism(Rectangle(-100, -80, 100, 80), 1600, 1750));
    Append(mesh, Prism(Ellipse(90, 90, 2000, {0, 100}), 0, 800));
    Append(mesh, Revolution(kRightLeg, 2000, {0, -100}));
    TriangleMesh arm = Revolution(kRightArm, 2000);
    // (x, y, z) -> start + x X + y outside + z direction: a rotation (outside x direction = +X).
    for (auto& v : arm.vertices) v = kArmStart + v.x() * Eigen::Vector3d::UnitX() + v.y() * kArmOutside + v.z() * kArmDirection;
    Append(mesh, arm);
    const Eigen::Vector3d acromion = OnTheArm(0, 32);
    landmarks = {{kLandmarkChestPointLeft, {120, 60, 1300}},  {kLandmarkChestPointRight, {120, -60, 1300}},
                 {kLandmarkOmphalion, {120, 0, 1050}},        {kLandmarkButtockPoint, {-120, -30, 900}},
                 {kLandmarkNeckFront, {60, 0, 1550}},         {kLandmarkNeckBack, {-60, 0, 1550}},
                 {kLandmarkGlutealFurrowRight, {-90, -100, 780}}, {kLandmarkCrotch, {0, 0, 800}},
                 {kLandmarkAcromionLeft, {acromion.x(), -acromion.y(), acromion.z()}},
                 {kLandmarkAcromionRight, acromion},
                 {kLandmarkRadialeRight, OnTheArm(300, 32)},  {kLandmarkStylionRight, OnTheArm(550, 32)},
                 {kLandmarkAxillaLeft, {0, 170, 1380}},       {kLandmarkAxillaRight, {0, -170, 1380}},
                 {kLandmarkCervicale, {-60, 0, 1520}},
                 {kLandmarkInframammaryFoldLeft, {110, 60, 1250}}, {kLandmarkInframammaryFoldRight, {110, -60, 1250}},
                 {kLandmarkKneeRight, {60, -100, 500}},
                 {kLandmarkLateralFemoralEpicondyleRight, {0, -160, 500}},
                 {kLandmarkLateralMalleolusRight, {0, -160, 100}}};
  }
};

const std::vector<std::string>& AllKeys() { return BodyMeasurementKeys(Sex::kFemale); }

TEST(BodyMeasurements, BlockBodyHasItsAnalyticMeasurements) {
  const BlockBody body;
  EXPECT_TRUE(AnalyzeTopology(body.mesh).IsClosedManifold());
  const BodyMeasurements m = MeasureBody(body.mesh, body.landmarks, AllKeys());
  ASSERT_EQ(m.values_mm.size(), BodyMeasurementKeys().size());
  const double trunk = EllipsePerimeter(120, 160);
  EXPECT_NEAR(m.values_mm.at(kStature), 1750, 1e-9);
  EXPECT_NEAR(m.values_mm.at(kChestGirth), trunk, 0.01);
  EXPECT_NEAR(m.values_mm.at(kWaistGirth), trunk, 0.01);
  EXPECT_NEAR(m.values_mm.at(kHipGirth), trunk, 0.01);
  EXPECT_NEAR(m.values_mm.at(kNeckGirth), 2 * M_PI * 60, 0.01);
  EXPECT_NEAR(m.values_mm.at(kThighGirth), 2 * M_PI * 90, 0.01);
  EXPECT_NEAR(m.values_mm.at(kCrotchHeight), 800, 1e-9);
  EXPECT_NEAR(m.values_mm.at(kArmLength), 300 + 250, 1e-9);
  EXPECT_NEAR(m.values_mm.at(kShoulderBreadth), -2 * OnTheArm(0, 32).y(), 1e-9);
  EXPECT_EQ(m.girths.at(kThighGirth).num_contours, 2);
  EXPECT_EQ(m.girths.at(kThighGirth).selected.size(), 1u);
  EXPECT_NEAR(m.values_mm.at(kCervicaleHeight), 1520, 1e-9);
  EXPECT_NEAR(m.values_mm.at(kWaistHeight), 1050, 1e-9);
  EXPECT_NEAR(m.values_mm.at(kUnderBustGirth), trunk, 0.01);
  EXPECT_NEAR(m.values_mm.at(kKneeGirth), 2 * M_PI * 60, 0.01);
  EXPECT_NEAR(m.values_mm.at(kCalfGirth), 2 * M_PI * 65, 0.01);
  EXPECT_NEAR(m.values_mm.at(kAnkleGirth), 2 * M_PI * 45, 0.01);
  EXPECT_NEAR(m.values_mm.at(kUpperArmGirth), 2 * M_PI * 45, 0.01);
  EXPECT_NEAR(m.values_mm.at(kWristGirth), 2 * M_PI * 32, 0.01);
  // Every girth has its slice.
  for (const std::string& key : AllKeys()) {
    if (key.find("_girth") != std::string::npos) {
      EXPECT_TRUE(m.girths.count(key)) << key;
    }
  }
}

TEST(BodyMeasurements, HeightsAreAboveTheFloorNotTheMeshBottom) {
  BlockBody body;
  // A fit whose unseen soles dip 4 mm through the floor.
  for (auto& v : body.mesh.vertices) {
    if (v.z() < 1) v.z() -= 4;
  }
  const BodyMeasurements m = MeasureBody(body.mesh, body.landmarks, {kCervicaleHeight, kWaistHeight});
  EXPECT_NEAR(m.values_mm.at(kCervicaleHeight), 1520, 1e-9);
  EXPECT_NEAR(m.values_mm.at(kWaistHeight), 1050, 1e-9);
}

TEST(BodyMeasurements, LimbGirthsArePerpendicularToTheLimbAndFindTheirLevel) {
  const BlockBody body;
  const BodyMeasurements m = MeasureBody(body.mesh, body.landmarks, {kCalfGirth, kAnkleGirth, kWristGirth});
  // The calf's widest and the ankle's narrowest stretches, found by the searches.
  for (const auto& [key, lo, hi] : {std::make_tuple(kCalfGirth, 340.0, 380.0), std::make_tuple(kAnkleGirth, 140.0, 180.0)}) {
    const Girth& g = m.girths.at(key);
    ASSERT_EQ(g.selected.size(), 1u);
    for (const auto& p : g.contours[std::size_t(g.selected[0])].points) {
      ASSERT_GE(p.z(), lo - 1e-9) << key;
      ASSERT_LE(p.z(), hi + 1e-9) << key;
    }
  }
  // A horizontal tape around the abducted wrist would read an oblique ellipse.
  const Eigen::Vector3d wrist = OnTheArm(550, 0);
  const Plane horizontal = Plane::Horizontal(wrist.z());
  const Girth level = MeasureGirth(SliceMesh(body.mesh, horizontal), horizontal, {wrist});
  EXPECT_NEAR(level.girth_mm, EllipsePerimeter(32 / std::cos(kArmAbduction), 32), 0.01);
  EXPECT_NEAR(m.values_mm.at(kWristGirth), 2 * M_PI * 32, 0.01);
}

TEST(BodyMeasurements, MenHaveNoUnderBustGirth) {
  BlockBody body;
  body.landmarks.erase(kLandmarkInframammaryFoldLeft);
  body.landmarks.erase(kLandmarkInframammaryFoldRight);
  const BodyMeasurements m = MeasureBody(body.mesh, body.landmarks, BodyMeasurementKeys(Sex::kMale));
  EXPECT_EQ(m.values_mm.size(), BodyMeasurementKeys().size() - 1);
  EXPECT_FALSE(m.values_mm.count(kUnderBustGirth));
  EXPECT_EQ(BodyMeasurementKeys(Sex::kFemale), BodyMeasurementKeys());
  EXPECT_EQ(ErrorOf<InputError>([&] { MeasureBody(body.mesh, body.landmarks, {kUnderBustGirth}); }),
            "landmarks: inframammary_fold_left: missing");
}

TEST(BodyMeasurements, HipGirthBelowTheCrotchGoesAroundBothThighs) {
  BlockBody body;
  body.landmarks[kLandmarkButtockPoint] = {-90, -100, 700};
  const BodyMeasurements m = MeasureBody(body.mesh, body.landmarks, AllKeys());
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
  EXPECT_NEAR(MeasureBody(mesh, body.landmarks, {kChestGirth}).values_mm.at(kChestGirth), 2 * (240 + 320), 1e-9);
  // Armpit planes beyond the arms: the tape goes around them too.
  body.landmarks[kLandmarkAxillaLeft] = {0, 400, 1380};
  body.landmarks[kLandmarkAxillaRight] = {0, -400, 1380};
  EXPECT_NEAR(MeasureBody(mesh, body.landmarks, {kChestGirth}).values_mm.at(kChestGirth), 2 * 320 + 2 * 80 + 4 * std::hypot(80, 80),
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
  const std::string error = ErrorOf<InputError>([&] { MeasureCrotchHeight(body.mesh, outside); });
  EXPECT_NE(error.find("crotch_height"), std::string::npos) << error;
}

TEST(BodyMeasurements, MissingLandmarksAreNamed) {
  BlockBody body;
  body.landmarks.erase(kLandmarkNeckBack);
  EXPECT_EQ(ErrorOf<InputError>([&] { MeasureBody(body.mesh, body.landmarks, AllKeys()); }),
            "landmarks: neck_back: missing");
  body.landmarks.erase(kLandmarkLateralFemoralEpicondyleRight);
  EXPECT_EQ(ErrorOf<InputError>([&] { MeasureBody(body.mesh, body.landmarks, {kKneeGirth}); }),
            "landmarks: lateral_femoral_epicondyle_right: missing");
}

TEST(BodyMeasurements, KeysAreKnownAndAskedForOnce) {
  const BlockBody body;
  EXPECT_EQ(ErrorOf<InputError>([&] { MeasureBody(body.mesh, body.landmarks, {"inside_leg_length"}); }),
            "measurements: inside_leg_length: not a body measurement (BodyMeasurementKeys())");
  EXPECT_EQ(ErrorOf<InputError>([&] { MeasureBody(body.mesh, body.landmarks, {kStature, kStature}); }),
            "measurements: stature: asked for twice");
  EXPECT_EQ(MeasureBody(body.mesh, body.landmarks, {}).values_mm.size(), 0u);
}

}  // namespace
}  // namespace polescan
