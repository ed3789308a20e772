#include "polescan/calib/rigid_fit.h"

#include <algorithm>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "polescan/util/random.h"

namespace polescan {
namespace {

Rigid3d Truth() {
  return Rigid3d(Eigen::AngleAxisd(2.1, Eigen::Vector3d(0.3, -0.5, 0.8).normalized()).toRotationMatrix(),
                 Eigen::Vector3d(900, -700, 1250));
}

std::vector<Eigen::Vector3d> Points(int n, std::uint64_t seed) {
  Random random(seed);
  std::vector<Eigen::Vector3d> p;
  for (int i = 0; i < n; ++i) p.emplace_back(random.Uniform(-200, 200), random.Uniform(-300, 300), random.Uniform(800, 1200));
  return p;
}

TEST(FitRigid, RecoversAnExactTransform) {
  const std::vector<Eigen::Vector3d> p = Points(20, 1);
  std::vector<Eigen::Vector3d> q;
  for (const Eigen::Vector3d& x : p) q.push_back(Truth() * x);
  Rigid3d t;
  ASSERT_TRUE(FitRigid(p, q, &t));
  EXPECT_LT((t.Inverse() * Truth()).RotationAngle(), 1e-12);
  EXPECT_LT((t.translation - Truth().translation).norm(), 1e-9);
}

TEST(FitRigid, NeverReturnsAReflection) {
  // Mirror images fit best by a reflection; the answer must still be a rotation.
  const std::vector<Eigen::Vector3d> p = Points(10, 2);
  std::vector<Eigen::Vector3d> q;
  for (const Eigen::Vector3d& x : p) q.emplace_back(-x.x(), x.y(), x.z());
  Rigid3d t;
  ASSERT_TRUE(FitRigid(p, q, &t));
  EXPECT_NEAR(t.rotation.determinant(), 1.0, 1e-12);
}

TEST(FitRigid, RefusesDegenerateSets) {
  std::vector<Eigen::Vector3d> line;
  for (int i = 0; i < 5; ++i) line.emplace_back(10.0 * i, 5.0 * i, 0);
  Rigid3d t;
  EXPECT_FALSE(FitRigid(line, line, &t));
  EXPECT_FALSE(FitRigid({Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitX()}, {Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitX()}, &t));
}

TEST(RobustFitRigid, IgnoresWronglyIdentifiedPoints) {
  const std::vector<Eigen::Vector3d> p = Points(40, 3);
  std::vector<Eigen::Vector3d> q;
  Random noise(4);
  for (const Eigen::Vector3d& x : p) q.push_back(Truth() * x + 0.1 * Eigen::Vector3d(noise.Normal(), noise.Normal(), noise.Normal()));
  // A third of the points get a neighbour's identity (a misread marker): off by tens of mm.
  std::vector<bool> wrong(p.size(), false);
  for (std::size_t i = 0; i < p.size(); i += 3) {
    q[i] = Truth() * p[(i + 1) % p.size()];
    wrong[i] = true;
  }
  const RobustFit fit = RobustFitRigid(p, q);
  ASSERT_TRUE(fit.ok);
  for (std::size_t i = 0; i < p.size(); ++i) EXPECT_EQ(fit.inlier[i], !wrong[i]) << i;
  // 0.1 mm of noise on 27 good points over some 400 mm: a few thousandths of a degree.
  EXPECT_LT((fit.q_from_p.Inverse() * Truth()).RotationAngle() * 180 / M_PI, 0.03);
  double worst = 0;
  for (const Eigen::Vector3d& x : p) worst = std::max(worst, (fit.q_from_p * x - Truth() * x).norm());
  EXPECT_LT(worst, 0.2);
  EXPECT_LT(fit.rms_mm, 0.25);
  // Deterministic.
  const RobustFit again = RobustFitRigid(p, q);
  EXPECT_EQ(again.q_from_p.translation, fit.q_from_p.translation);
}

}  // namespace
}  // namespace polescan
