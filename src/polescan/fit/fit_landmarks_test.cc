#include "polescan/fit/fit_landmarks.h"

#include <cmath>

#include <gtest/gtest.h>

#include "polescan/body/body_parts.h"

namespace polescan {
namespace {

const BodyTemplate& Shipped() {
  static const BodyTemplate t =
      ReadBodyTemplate(std::string(POLESCAN_SOURCE_DIR) + "/datasets/templates/body_template.ply");
  return t;
}

// The template is the generator's median man, arms 40 degrees from the body:
// the arm's axis and the acromion found from it agree with the landmarks the
// generator put on him (the template's landmark vertices).
TEST(FitLandmarks, AcromionFromTheArmAxisOfTheMedianMan) {
  const TriangleMesh& mesh = Shipped().mesh;
  for (const int side : {+1, -1}) {
    SCOPED_TRACE(side);
    const std::optional<AxisLine> axis = ArmAxis(mesh, side > 0 ? kPartUpperArmLeft : kPartUpperArmRight,
                                                 side > 0 ? kPartForearmLeft : kPartForearmRight);
    ASSERT_TRUE(axis.has_value());
    const double abduction = std::atan2(side * axis->direction.y(), -axis->direction.z()) * 180 / M_PI;
    EXPECT_NEAR(abduction, 40, 1.5);
    EXPECT_NEAR(axis->direction.x(), 0, 0.03);
    const Eigen::Vector3d truth =
        mesh.vertices[std::size_t(Shipped().landmark_vertices.at(side > 0 ? "acromion_left" : "acromion_right"))];
    // From a first guess 30 mm off in height.
    const std::optional<Eigen::Vector3d> found = AcromionFromArm(mesh, *axis, side, truth + Eigen::Vector3d(0, 0, 30));
    ASSERT_TRUE(found.has_value());
    std::printf("side %+d: acromion found %+.1f %+.1f %+.1f mm from the template's\n", side, found->x() - truth.x(),
                found->y() - truth.y(), found->z() - truth.z());
    EXPECT_LT((*found - truth).norm(), 8.0);
  }
}

// The neck tape on the median man, from his cervicale and submental point,
// against the tape the generator put on him.
TEST(FitLandmarks, NeckTapeOfTheMedianMan) {
  const BodyTemplate& t = Shipped();
  auto at = [&](const char* name) { return t.mesh.vertices[std::size_t(t.landmark_vertices.at(name))]; };
  const Eigen::Vector3d front = at("neck_front"), back = at("neck_back");
  const std::optional<NeckTape> tape = FindNeckTape(t.mesh, at("cervicale"), at("submental"), (front - back).norm());
  ASSERT_TRUE(tape.has_value());
  std::printf("neck tape: front %+.1f %+.1f %+.1f, back %+.1f %+.1f %+.1f mm from the template's; lean %.1f deg\n",
              tape->front.x() - front.x(), tape->front.y() - front.y(), tape->front.z() - front.z(),
              tape->back.x() - back.x(), tape->back.y() - back.y(), tape->back.z() - back.z(), tape->tilt_deg);
  // The template's landmark vertices are the nearest vertices (11 mm apart) to
  // the generator's landmarks: its neck_front and neck_back lie 4 and 5 mm
  // below them.
  EXPECT_LT((tape->front - front).norm(), 10.0);
  EXPECT_LT((tape->back - back).norm(), 10.0);
  EXPECT_GE(tape->tilt_deg, 12.0);
  EXPECT_LE(tape->tilt_deg, 30.0);
  // No neck there: a cervicale in the air above the head.
  EXPECT_FALSE(FindNeckTape(t.mesh, at("cervicale") + Eigen::Vector3d(0, 0, 600), at("submental"), 100).has_value());
}

TEST(FitLandmarks, NoAcromionWithoutAnArmOrAboveARaisedOne) {
  TriangleMesh mesh = Shipped().mesh;
  EXPECT_FALSE(ArmAxis(mesh, kPartUpperArmLeft, kPartHead + 100).has_value());  // no such region
  const AxisLine raised{Eigen::Vector3d(0, 300, 1400), Eigen::Vector3d(0, 1, 0)};
  EXPECT_FALSE(AcromionFromArm(mesh, raised, +1, Eigen::Vector3d(0, 200, 1400)).has_value());
}

}  // namespace
}  // namespace polescan
