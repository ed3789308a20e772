// Every Ceres cost functor of calib: zero at the truth, the expected value
// for a known error, and automatic derivatives that match central
// differences (a functor whose residual and Jacobian disagree would make
// Ceres converge to the wrong place or not at all).
#include <cmath>
#include <memory>
#include <vector>

#include <ceres/ceres.h>
#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "polescan/calib/internal/cylinder_surface_cost.h"
#include "polescan/calib/internal/pose_parameters.h"
#include "polescan/calib/internal/reprojection_cost.h"
#include "polescan/calib/internal/shared_point_cost.h"
#include "polescan/calib/internal/target_point_cost.h"

namespace polescan {
namespace {

// A camera at `centre` looking at `at`, world +Z up in its image.
Rigid3d LookAt(const Eigen::Vector3d& centre, const Eigen::Vector3d& at) {
  const Eigen::Vector3d z = (at - centre).normalized();
  const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ()).normalized();
  Eigen::Matrix3d r;
  r << x, z.cross(x), z;
  return Rigid3d(r, centre);
}

Rigid3d SomePose(double angle_deg, const Eigen::Vector3d& axis, const Eigen::Vector3d& t) {
  return Rigid3d(Eigen::AngleAxisd(angle_deg * M_PI / 180, axis.normalized()).toRotationMatrix(), t);
}

CameraModel Vga() {
  CameraModel c;
  c.width = 640;
  c.height = 480;
  c.fx = 811;
  c.fy = 809;
  c.cx = 319.5;
  c.cy = 239.5;
  c.distortion = {-0.08, 0.05, 0.001, -0.0005, 0.01};
  return c;
}

// Residuals of `cost` at the parameter blocks.
std::vector<double> Evaluate(const ceres::CostFunction& cost, const std::vector<double*>& blocks) {
  std::vector<double> r(std::size_t(cost.num_residuals()));
  EXPECT_TRUE(cost.Evaluate(blocks.data(), r.data(), nullptr));
  return r;
}

// Compares the automatic Jacobian of every block with central differences.
void ExpectJacobiansMatchNumeric(const ceres::CostFunction& cost, std::vector<PoseBlock> blocks, double tolerance) {
  const int m = cost.num_residuals();
  std::vector<double*> pointers;
  for (PoseBlock& b : blocks) pointers.push_back(b.data());
  std::vector<std::vector<double>> jacobians(blocks.size(), std::vector<double>(std::size_t(m * 6)));
  std::vector<double*> jacobian_pointers;
  for (auto& j : jacobians) jacobian_pointers.push_back(j.data());
  std::vector<double> r(static_cast<std::size_t>(m));
  ASSERT_TRUE(cost.Evaluate(pointers.data(), r.data(), jacobian_pointers.data()));
  for (std::size_t b = 0; b < blocks.size(); ++b) {
    for (int p = 0; p < 6; ++p) {
      const double h = p < 3 ? 1e-6 : 1e-4;
      const double saved = blocks[b][std::size_t(p)];
      blocks[b][std::size_t(p)] = saved + h;
      const std::vector<double> plus = Evaluate(cost, pointers);
      blocks[b][std::size_t(p)] = saved - h;
      const std::vector<double> minus = Evaluate(cost, pointers);
      blocks[b][std::size_t(p)] = saved;
      for (int i = 0; i < m; ++i) {
        const double numeric = (plus[std::size_t(i)] - minus[std::size_t(i)]) / (2 * h);
        const double automatic = jacobians[b][std::size_t(i * 6 + p)];
        EXPECT_NEAR(automatic, numeric, tolerance * std::max(1.0, std::abs(numeric)))
            << "block " << b << " parameter " << p << " residual " << i;
      }
    }
  }
}

TEST(PoseParameters, RoundTripAndConventions) {
  const Rigid3d pose = SomePose(37, Eigen::Vector3d(0.3, -1, 0.4), Eigen::Vector3d(900, -650, 1200));
  const PoseBlock block = ToPoseBlock(pose);
  const Rigid3d back = FromPoseBlock(block);
  EXPECT_LT((back.rotation - pose.rotation).norm(), 1e-12);
  EXPECT_LT((back.translation - pose.translation).norm(), 1e-12);
  const Eigen::Vector3d camera(10, -20, 900);
  double world[3], again[3];
  CameraToWorld(block.data(), camera.data(), world);
  EXPECT_LT((Eigen::Vector3d(world[0], world[1], world[2]) - pose * camera).norm(), 1e-9);
  WorldToCamera(block.data(), world, again);
  EXPECT_LT((Eigen::Vector3d(again[0], again[1], again[2]) - camera).norm(), 1e-9);
}

TEST(TargetReprojectionCost, ZeroAtTruthScaledBySigmaAndDerivatives) {
  const CameraModel camera = Vga();
  const Rigid3d world_from_camera = SomePose(20, Eigen::Vector3d(1, 2, 0.5), Eigen::Vector3d(100, 200, -300));
  const Eigen::Vector3d in_camera(150, -90, 1100);
  const Eigen::Vector3d world = world_from_camera * in_camera;
  // The templated projection is CameraModel::Project.
  double pixel[2];
  ProjectBrownConrady(camera, in_camera.data(), pixel);
  const Eigen::Vector2d expected = camera.Project(in_camera);
  EXPECT_NEAR(pixel[0], expected.x(), 1e-9);
  EXPECT_NEAR(pixel[1], expected.y(), 1e-9);
  PoseBlock pose = ToPoseBlock(world_from_camera);
  std::unique_ptr<ceres::CostFunction> at_truth(TargetReprojectionCost::Create(camera, world, expected, 0.2));
  for (double r : Evaluate(*at_truth, {pose.data()})) EXPECT_NEAR(r, 0, 1e-9);
  // An observation 0.3 px off along u: residual 0.3 / 0.2.
  std::unique_ptr<ceres::CostFunction> off(
      TargetReprojectionCost::Create(camera, world, expected + Eigen::Vector2d(0.3, 0), 0.2));
  const std::vector<double> r = Evaluate(*off, {pose.data()});
  EXPECT_NEAR(r[0], -1.5, 1e-9);
  EXPECT_NEAR(r[1], 0, 1e-9);
  ExpectJacobiansMatchNumeric(*off, {pose}, 1e-5);
  // Behind the camera: the evaluation fails, so Ceres rejects such a step.
  std::unique_ptr<ceres::CostFunction> behind(
      TargetReprojectionCost::Create(camera, world_from_camera * Eigen::Vector3d(0, 0, -500), expected, 0.2));
  double residual[2];
  double* blocks[] = {pose.data()};
  EXPECT_FALSE(behind->Evaluate(blocks, residual, nullptr));
}

TEST(TargetPointCost, ZeroAtTruthScaledBySigmaAndDerivatives) {
  const Rigid3d world_from_camera = SomePose(-50, Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(-1200, 200, 900));
  const Eigen::Vector3d in_camera(-40, 30, 1000);
  const Eigen::Vector3d world = world_from_camera * in_camera;
  PoseBlock pose = ToPoseBlock(world_from_camera);
  std::unique_ptr<ceres::CostFunction> cost(TargetPointCost::Create(in_camera, world, 0.5));
  for (double r : Evaluate(*cost, {pose.data()})) EXPECT_NEAR(r, 0, 1e-9);
  // The pose 1 mm off along world y: residual (0, 2, 0).
  PoseBlock moved = pose;
  moved[4] += 1.0;
  const std::vector<double> r = Evaluate(*cost, {moved.data()});
  EXPECT_NEAR(r[0], 0, 1e-9);
  EXPECT_NEAR(r[1], 2, 1e-9);
  EXPECT_NEAR(r[2], 0, 1e-9);
  ExpectJacobiansMatchNumeric(*cost, {moved}, 1e-5);
}

TEST(SharedPointCost, ZeroWhenBothMeasurementsMeetAndDerivatives) {
  const Rigid3d a = SomePose(30, Eigen::Vector3d(0.2, 1, 0), Eigen::Vector3d(900, 700, 400));
  const Rigid3d b = SomePose(-80, Eigen::Vector3d(0, 0.3, 1), Eigen::Vector3d(-1100, 200, 800));
  const Eigen::Vector3d world(50, -120, 900);
  const Eigen::Vector3d in_a = a.Inverse() * world, in_b = b.Inverse() * world;
  PoseBlock pa = ToPoseBlock(a), pb = ToPoseBlock(b);
  std::unique_ptr<ceres::CostFunction> cost(SharedPointCost::Create(in_a, in_b, 0.7));
  for (double r : Evaluate(*cost, {pa.data(), pb.data()})) EXPECT_NEAR(r, 0, 1e-9);
  // Rangefinder b measured the point 1.4 mm further along its ray: |residual| = 2.
  const Eigen::Vector3d longer = in_b + 1.4 * in_b.normalized();
  std::unique_ptr<ceres::CostFunction> off(SharedPointCost::Create(in_a, longer, 0.7));
  const std::vector<double> r = Evaluate(*off, {pa.data(), pb.data()});
  EXPECT_NEAR(Eigen::Vector3d(r[0], r[1], r[2]).norm(), 2.0, 1e-9);
  ExpectJacobiansMatchNumeric(*off, {pa, pb}, 1e-5);
}

TEST(CylinderSurfaceCost, DistanceFromTheAxisMinusRadiusAndDerivatives) {
  const Rigid3d world_from_camera = SomePose(140, Eigen::Vector3d(0.1, 0.2, 1), Eigen::Vector3d(900, 750, 1000));
  const double radius = 207.5;
  const double angle = 0.7;
  const Eigen::Vector3d on_surface(radius * std::cos(angle), radius * std::sin(angle), 640);
  PoseBlock pose = ToPoseBlock(world_from_camera);
  std::unique_ptr<ceres::CostFunction> cost(
      CylinderSurfaceCost::Create(world_from_camera.Inverse() * on_surface, radius, 0.25));
  EXPECT_NEAR(Evaluate(*cost, {pose.data()})[0], 0, 1e-9);
  // 1 mm outside, and any height: residual 4.
  const Eigen::Vector3d outside(on_surface.x() * (radius + 1) / radius, on_surface.y() * (radius + 1) / radius, 1500);
  std::unique_ptr<ceres::CostFunction> out(
      CylinderSurfaceCost::Create(world_from_camera.Inverse() * outside, radius, 0.25));
  EXPECT_NEAR(Evaluate(*out, {pose.data()})[0], 4.0, 1e-9);
  ExpectJacobiansMatchNumeric(*out, {pose}, 1e-5);
}

// A small problem of the functors together recovers a perturbed pose exactly.
TEST(CostFunctors, TogetherRecoverAPose) {
  const CameraModel camera = Vga();
  const Rigid3d truth = LookAt(Eigen::Vector3d(900, 760, 900), Eigen::Vector3d(0, 0, 650));
  const double radius = 207.5;
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < 12; ++i) {
    const double a = 0.45 + 0.1 * i;  // facing the camera at about 40 degrees
    points.emplace_back(radius * std::cos(a), radius * std::sin(a), 500 + 60 * (i % 4));
  }
  PoseBlock pose = ToPoseBlock(SomePose(3, Eigen::Vector3d(1, 1, 0), Eigen::Vector3d(20, -15, 10)) * truth);
  ceres::Problem problem;
  for (const Eigen::Vector3d& x : points) {
    const Eigen::Vector3d in_camera = truth.Inverse() * x;
    ASSERT_GT(in_camera.z(), 0);
    problem.AddResidualBlock(TargetReprojectionCost::Create(camera, x, camera.Project(in_camera), 0.15), nullptr,
                             pose.data());
    problem.AddResidualBlock(TargetPointCost::Create(in_camera, x, 0.5), nullptr, pose.data());
    problem.AddResidualBlock(CylinderSurfaceCost::Create(in_camera, radius, 0.5), nullptr, pose.data());
  }
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  options.function_tolerance = 1e-14;
  options.parameter_tolerance = 1e-14;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  const Rigid3d solved = FromPoseBlock(pose);
  EXPECT_LT((solved.Inverse() * truth).RotationAngle(), 1e-9);
  EXPECT_LT((solved.translation - truth.translation).norm(), 1e-6);
}

}  // namespace
}  // namespace polescan
