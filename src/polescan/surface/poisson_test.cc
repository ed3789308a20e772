#include "polescan/surface/poisson.h"

#include <cmath>

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include "polescan/body/body_generator.h"
#include "polescan/mesh/primitives.h"
#include "polescan/surface/mesh_accuracy.h"
#include "polescan/surface/sample_cloud.h"
#include "polescan/util/error.h"

namespace polescan {
namespace {

constexpr double kNoiseMm = 0.25;  // along the normal, as a structured-light scanner's points

PointCloud EllipsoidCloud(const TriangleMesh& truth, long long points) {
  CloudSampling sampling;
  sampling.points = points;
  sampling.noise_mm = kNoiseMm;
  return SampleOrientedCloud(truth, sampling);
}

TEST(Surface, EllipsoidIsClosedAndWithinTheNoise) {
  const TriangleMesh truth = MakeEllipsoid(120, 90, 70, Eigen::Vector3d(10, -20, 900), 120, 240);
  const PointCloud cloud = EllipsoidCloud(truth, 60000);
  SurfaceOptions options;
  options.depth = 7;  // 1.9 mm cells, as depth 10 on a standing adult
  SurfaceReport report;
  const TriangleMesh mesh = ReconstructSurface(cloud, options, &report);
  const MeshTopology topology = AnalyzeTopology(mesh);
  EXPECT_TRUE(topology.IsClosedManifold()) << topology.Describe();
  EXPECT_EQ(topology.components, 1);
  EXPECT_NEAR(report.cell_mm, 1.1 * 240 / 128, 0.01);
  // Screened Poisson averages the noise: the surface lies well inside it.
  AccuracyOptions accuracy;
  accuracy.captured_mm = 5;
  const SurfaceAccuracy a = CompareWithTruth(mesh, truth, cloud, accuracy);
  EXPECT_GT(a.captured_fraction, 0.99);
  EXPECT_LT(a.mesh_to_truth.mean_mm, 0.4 * kNoiseMm);
  EXPECT_LT(a.truth_to_mesh.mean_mm, 0.4 * kNoiseMm);
  EXPECT_LT(a.mesh_to_truth.p99_mm, 1.2 * kNoiseMm);
  EXPECT_LT(a.truth_to_mesh.p99_mm, 1.2 * kNoiseMm);
  EXPECT_NEAR(mesh.SignedVolume() / truth.SignedVolume(), 1.0, 0.003);
  EXPECT_LT(report.far_area_fraction, 0.001);  // no hole to bridge
}

TEST(Surface, SameMeshAtAnyThreadCount) {
  const TriangleMesh truth = MakeEllipsoid(80, 60, 50, Eigen::Vector3d::Zero(), 60, 120);
  const PointCloud cloud = EllipsoidCloud(truth, 20000);
  SurfaceOptions options;
  options.depth = 6;
  TriangleMesh one, two;
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
    one = ReconstructSurface(cloud, options);
  }
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
    two = ReconstructSurface(cloud, options);
  }
  ASSERT_EQ(one.vertices.size(), two.vertices.size());
  ASSERT_EQ(one.faces, two.faces);
  for (std::size_t v = 0; v < one.vertices.size(); ++v) ASSERT_EQ(one.vertices[v], two.vertices[v]) << v;
}

TEST(Surface, BodyWithHolesIsClosedAndMeetsTheIssueTargets) {
  const GeneratedBody body = GenerateBody(MedianBody(Sex::kMale));
  CloudSampling sampling;
  sampling.points = 150000;
  sampling.noise_mm = kNoiseMm;
  const std::vector<char> unseen = UnseenBodyFaces(body);
  const PointCloud cloud = SampleOrientedCloud(body.mesh, sampling, unseen);
  SurfaceOptions options;
  options.depth = 8;  // 7.5 mm cells
  SurfaceReport report;
  const TriangleMesh mesh = ReconstructSurface(cloud, options, &report);
  const MeshTopology topology = AnalyzeTopology(mesh);
  EXPECT_TRUE(topology.IsClosedManifold()) << topology.Describe();
  EXPECT_EQ(topology.components, 1);
  // Issue 6: mean at most 0.5 mm, 99th percentile at most 3 mm over the captured area.
  AccuracyOptions accuracy;
  accuracy.captured_mm = 6;  // about twice the sample spacing of this sparser cloud
  const SurfaceAccuracy a = CompareWithTruth(mesh, body.mesh, cloud, accuracy);
  EXPECT_GT(a.captured_fraction, 0.9);
  EXPECT_LT(a.mesh_to_truth.mean_mm, 0.5);
  EXPECT_LT(a.truth_to_mesh.mean_mm, 0.5);
  EXPECT_LT(a.mesh_to_truth.p99_mm, 3.0);
  EXPECT_LT(a.truth_to_mesh.p99_mm, 3.0);
  // The soles and armpits are bridged: some of the area is far from the data,
  // and the trimmed mesh leaves it out, open there.
  double unseen_area = 0;
  for (int f = 0; f < body.mesh.num_faces(); ++f) unseen_area += unseen[std::size_t(f)] ? body.mesh.FaceArea(f) : 0.0;
  EXPECT_GT(report.far_area_fraction, 0.3 * unseen_area / body.mesh.SurfaceArea());
  const TriangleMesh trimmed = TrimFarSurface(mesh, cloud, report.far_distance_mm);
  EXPECT_GT(AnalyzeTopology(trimmed).boundary_edges, 0);
  EXPECT_NEAR(trimmed.SurfaceArea() / mesh.SurfaceArea(), 1 - report.far_area_fraction, 1e-9);
}

TEST(Surface, BadInputIsRefused) {
  PointCloud empty;
  EXPECT_THROW(ReconstructSurface(empty, {}), InputError);
  PointCloud unoriented;
  unoriented.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  try {
    CheckOrientedCloud(unoriented, "scan.ply");
    FAIL() << "a cloud without normals was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("scan.ply"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("normals"), std::string::npos) << e.what();
  }
  PointCloud one_place;
  one_place.positions.assign(10, Eigen::Vector3f(1, 2, 3));
  one_place.normals.assign(10, Eigen::Vector3f(0, 0, 1));
  EXPECT_THROW(ReconstructSurface(one_place, {}), InputError);
  PointCloud zero_normal = one_place;
  zero_normal.positions[1] = {5, 5, 5};
  zero_normal.normals[3] = Eigen::Vector3f::Zero();
  EXPECT_THROW(ReconstructSurface(zero_normal, {}), InputError);
  SurfaceOptions bad;
  bad.depth = 20;
  std::string why;
  EXPECT_FALSE(bad.Check(&why));
  EXPECT_NE(why.find("depth"), std::string::npos);
}

}  // namespace
}  // namespace polescan
