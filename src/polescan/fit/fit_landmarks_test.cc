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

TEST(FitLandmarks, NoAcromionWithoutAnArmOrAboveARaisedOne) {
  TriangleMesh mesh = Shipped().mesh;
  EXPECT_FALSE(ArmAxis(mesh, kPartUpperArmLeft, kPartHead + 100).has_value());  // no such region
  const AxisLine raised{Eigen::Vector3d(0, 300, 1400), Eigen::Vector3d(0, 1, 0)};
  EXPECT_FALSE(AcromionFromArm(mesh, raised, +1, Eigen::Vector3d(0, 200, 1400)).has_value());
}

}  // namespace
}  // namespace polescan
