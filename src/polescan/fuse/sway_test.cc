#include "polescan/fuse/sway.h"

#include <cmath>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "polescan/util/random.h"

namespace polescan {
namespace {

// A torso-sized bumpy ellipsoid (a smooth one would let the slots slide along
// it) seen in three overlapping bands (slots), two of them moved by a known
// sway: the alignment brings them back.
Eigen::Vector3d Surface(double theta, double phi) {
  const Eigen::Vector3d axes(160, 110, 350), centre(0, 0, 1100);
  const double bump = 1 + 0.04 * std::sin(5 * phi) * std::sin(4 * theta) + 0.03 * std::cos(3 * phi + 7 * theta);
  const Eigen::Vector3d u(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta));
  return centre + bump * axes.cwiseProduct(u);
}
TEST(AlignTimeSlots, RecoversKnownSwayOfOverlappingSlots) {
  Random random(3);
  std::vector<Eigen::Vector3f> positions, normals;
  std::vector<int> slot;
  const Rigid3d sway[3] = {
      Rigid3d(),
      Rigid3d(Eigen::AngleAxisd(0.006, Eigen::Vector3d(0.3, 1, 0.1).normalized()).toRotationMatrix(), Eigen::Vector3d(3, -2, 1)),
      Rigid3d(Eigen::AngleAxisd(0.004, Eigen::Vector3d(1, 0, 0.4).normalized()).toRotationMatrix(), Eigen::Vector3d(-2.5, 1, -0.5))};
  for (int i = 0; i < 120000; ++i) {
    const double theta = std::acos(random.Uniform(-0.95, 0.95)), phi = random.Uniform(-M_PI, M_PI);
    const Eigen::Vector3d p = Surface(theta, phi);
    const double h = 1e-5;
    const Eigen::Vector3d dt = Surface(theta + h, phi) - Surface(theta - h, phi), dp = Surface(theta, phi + h) - Surface(theta, phi - h);
    Eigen::Vector3d n = dt.cross(dp).normalized();
    if (n.dot(p - Eigen::Vector3d(0, 0, 1100)) < 0) n = -n;
    // Slots by angle around the axis, overlapping by 30 degrees.
    const double deg = phi * 180 / M_PI + 180;  // 0..360
    std::vector<int> in;
    if (deg < 150 || deg > 345) in.push_back(0);
    if (deg > 105 && deg < 255) in.push_back(1);
    if (deg > 225) in.push_back(2);
    for (int s : in) {
      const Eigen::Vector3d noisy = p + 0.2 * random.Normal() * n;
      positions.push_back((sway[s].Inverse() * noisy).cast<float>());
      normals.push_back((sway[s].Inverse().rotation * n).cast<float>());
      slot.push_back(s);
    }
  }
  const SlotAlignment a = AlignTimeSlots(positions, normals, slot, 3, {});
  // Relative to the reference slot, each correction undoes the sway.
  const Rigid3d reference = sway[a.reference_slot];
  for (int s = 0; s < 3; ++s) {
    const Rigid3d expected = reference.Inverse() * sway[s];  // corrected (reference frame) from measured
    const Rigid3d error = a.corrected_from_measured[std::size_t(s)].Inverse() * expected;
    // On the surface, the corrected points land within 0.1 mm of where they belong (0.2 mm noise).
    double worst = 0;
    for (const Eigen::Vector3d& x : {Eigen::Vector3d(160, 0, 1100), Eigen::Vector3d(0, 110, 1450), Eigen::Vector3d(-160, 0, 750)}) {
      worst = std::max(worst, (error * x - x).norm());
    }
    EXPECT_LT(worst, 0.1) << "slot " << s;
    EXPECT_LT(a.overlap_rms_mm[std::size_t(s)], 0.35) << "slot " << s;
  }
}

TEST(AlignTimeSlots, ASlotWithoutOverlapKeepsItsPose) {
  std::vector<Eigen::Vector3f> positions, normals;
  std::vector<int> slot;
  for (int i = 0; i < 1000; ++i) {
    positions.emplace_back(float(i % 40), float(i / 40), 0.0f);
    normals.emplace_back(0.0f, 0.0f, 1.0f);
    slot.push_back(0);
    positions.emplace_back(float(i % 40) + 500, float(i / 40), 0.0f);
    normals.emplace_back(0.0f, 0.0f, 1.0f);
    slot.push_back(1);
  }
  const SlotAlignment a = AlignTimeSlots(positions, normals, slot, 2, {});
  for (const Rigid3d& t : a.corrected_from_measured) {
    EXPECT_EQ(t.translation, Eigen::Vector3d::Zero());
    EXPECT_EQ(t.rotation, Eigen::Matrix3d::Identity());
  }
}

}  // namespace
}  // namespace polescan
