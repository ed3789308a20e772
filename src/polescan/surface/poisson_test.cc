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
  options.cut_at_floor = false;  // a whole ellipsoid about the origin, standing on no floor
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
  const std::vector<char> unseen = UnseenBodyFaces(body.mesh, body.zones);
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

// The faces with all three vertices exactly at z = floor_z_mm: their area, and
// how many of them face up (none may: the cap is the underside of the body).
struct FloorFaces {
  double area_mm2 = 0;
  int facing_up = 0;
};
FloorFaces FacesOnTheFloor(const TriangleMesh& mesh, double floor_z_mm) {
  FloorFaces floor;
  for (int f = 0; f < mesh.num_faces(); ++f) {
    bool on = true;
    for (int v : mesh.faces[std::size_t(f)]) on = on && mesh.vertices[std::size_t(v)].z() == floor_z_mm;
    if (!on) continue;
    floor.area_mm2 += mesh.FaceArea(f);
    floor.facing_up += mesh.FaceNormal(f).z() > 0;
  }
  return floor;
}

// Area of the faces of `mesh` below z_mm whose normal points down more than
// min_down (cosine), projected onto the floor when asked.
double DownwardArea(const TriangleMesh& mesh, double z_mm, double min_down, bool projected) {
  double area = 0;
  for (int f = 0; f < mesh.num_faces(); ++f) {
    bool low = true;
    for (int v : mesh.faces[std::size_t(f)]) low = low && mesh.vertices[std::size_t(v)].z() < z_mm;
    const double down = -mesh.FaceNormal(f).z();
    if (low && down > min_down) area += mesh.FaceArea(f) * (projected ? down : 1.0);
  }
  return area;
}

// Issue 18, item 5: the median man stands on the floor z = 0 and the rig sees
// no soles. Before the floor cut this cloud gave a mesh 28.3 mm below the
// floor and 0.90 % too much volume (the dome Poisson bridges under the soles);
// with it, the lowest vertex is on the floor and the volume 0.30 % high
// (measured; on the 1.5 M point cloud, of its 0.29 %: 0.24 % the bridges over
// the armpits, 0.04 % the soles' rim).
TEST(Surface, BodyIsCutAtTheFloorAndClosedByAFlatCap) {
  const GeneratedBody body = GenerateBody(MedianBody(Sex::kMale));
  ASSERT_NEAR(body.mesh.Min().z(), 0.0, 0.5) << "the generator's body stands on the floor";
  CloudSampling sampling;
  sampling.points = 300000;
  sampling.noise_mm = kNoiseMm;
  const PointCloud cloud = SampleOrientedCloud(body.mesh, sampling, UnseenBodyFaces(body.mesh, body.zones));  // no soles, no armpits
  SurfaceOptions options;  // depth 10, floor at z = 0
  SurfaceReport report;
  const TriangleMesh mesh = ReconstructSurface(cloud, options, &report);
  const MeshTopology topology = AnalyzeTopology(mesh);
  EXPECT_TRUE(topology.IsClosedManifold()) << topology.Describe();
  EXPECT_EQ(topology.components, 1);
  EXPECT_TRUE(report.floor_cut);
  // Not a vertex below the floor (the issue asks no lower than -1 mm): the cap lies on it exactly.
  EXPECT_EQ(mesh.Min().z(), 0.0);
  EXPECT_EQ(report.lowest_z_mm, 0.0);
  EXPECT_NEAR(mesh.SignedVolume() / body.mesh.SignedVolume(), 1.0, 0.005);
  EXPECT_NEAR(report.volume_mm3, mesh.SignedVolume(), 1e-6 * report.volume_mm3);
  // The cap is flat, faces down, and covers the soles: at least the true
  // body's flat contact with the floor, at most its whole underside within
  // 10 mm of the floor seen from below.
  const FloorFaces cap = FacesOnTheFloor(mesh, 0.0);
  EXPECT_EQ(cap.facing_up, 0);
  EXPECT_NEAR(cap.area_mm2, report.floor_contact_mm2, 1e-6 * cap.area_mm2);
  EXPECT_GT(report.floor_contact_mm2, DownwardArea(body.mesh, 0.5, 0.99, false));
  EXPECT_LT(report.floor_contact_mm2, DownwardArea(body.mesh, 10, 0.0, true));
  // The cap is no bridge: the bridged share leaves it out, and the trimmed
  // mesh with the floor keeps it.
  EXPECT_LT(report.bridged_area_fraction, report.far_area_fraction);
  EXPECT_GE(report.bridged_area_fraction, report.far_area_fraction - report.floor_contact_mm2 / report.area_mm2 - 1e-12);
  const TriangleMesh trimmed = TrimFarSurface(mesh, cloud, report.far_distance_mm, report.floor_z_mm);
  EXPECT_NEAR(trimmed.SurfaceArea() / mesh.SurfaceArea(), 1 - report.bridged_area_fraction, 1e-9);
  EXPECT_NEAR(FacesOnTheFloor(trimmed, 0.0).area_mm2, report.floor_contact_mm2, 1e-6 * report.floor_contact_mm2);
}

// A floor anywhere (here 123.4 mm up, between lattice planes): the same
// mesh at any thread count, closed, its cap on that floor.
TEST(Surface, FloorCutIsTheSameAtAnyThreadCountAndAnyFloorHeight) {
  GeneratedBody body = GenerateBody(MedianBody(Sex::kMale));
  const std::vector<char> unseen = UnseenBodyFaces(body.mesh, body.zones);
  for (Eigen::Vector3d& v : body.mesh.vertices) v.z() += 123.4;
  CloudSampling sampling;
  sampling.points = 100000;
  sampling.noise_mm = kNoiseMm;
  const PointCloud cloud = SampleOrientedCloud(body.mesh, sampling, unseen);
  SurfaceOptions options;
  options.depth = 8;  // 7.5 mm cells
  options.floor_z_mm = 123.4;
  TriangleMesh one, two;
  SurfaceReport report;
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
    one = ReconstructSurface(cloud, options, &report);
  }
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
    two = ReconstructSurface(cloud, options);
  }
  ASSERT_EQ(one.vertices.size(), two.vertices.size());
  ASSERT_EQ(one.faces, two.faces);
  for (std::size_t v = 0; v < one.vertices.size(); ++v) ASSERT_EQ(one.vertices[v], two.vertices[v]) << v;
  EXPECT_TRUE(AnalyzeTopology(one).IsClosedManifold()) << AnalyzeTopology(one).Describe();
  EXPECT_TRUE(report.floor_cut);
  EXPECT_EQ(one.Min().z(), 123.4);
  const FloorFaces cap = FacesOnTheFloor(one, 123.4);
  EXPECT_EQ(cap.facing_up, 0);
  EXPECT_GT(cap.area_mm2, DownwardArea(body.mesh, 123.9, 0.99, false));
  EXPECT_NEAR(one.SignedVolume() / body.mesh.SignedVolume(), 1.0, 0.01);
}

// An ellipsoid about the origin, sampled all round, cut at the floor z = 0:
// half its volume, and a cap inside its section pi a b, short of it by at
// most the one cell wide rim where the cap meets the side.
TEST(Surface, EllipsoidIsCutInHalfAtTheFloor) {
  const double a = 80, b = 60, c = 50;
  const TriangleMesh truth = MakeEllipsoid(a, b, c, Eigen::Vector3d::Zero(), 60, 120);
  const PointCloud cloud = EllipsoidCloud(truth, 20000);
  SurfaceOptions options;
  options.depth = 6;
  SurfaceReport report;
  const TriangleMesh mesh = ReconstructSurface(cloud, options, &report);
  EXPECT_TRUE(AnalyzeTopology(mesh).IsClosedManifold()) << AnalyzeTopology(mesh).Describe();
  EXPECT_TRUE(report.floor_cut);
  EXPECT_EQ(mesh.Min().z(), 0.0);
  EXPECT_NEAR(mesh.SignedVolume() / (2.0 / 3.0 * M_PI * a * b * c), 1.0, 0.005);
  const double perimeter = M_PI * (3 * (a + b) - std::sqrt((3 * a + b) * (a + 3 * b)));  // Ramanujan
  EXPECT_LT(report.floor_contact_mm2, M_PI * a * b);
  EXPECT_GT(report.floor_contact_mm2, M_PI * a * b - perimeter * report.cell_mm);
  EXPECT_EQ(FacesOnTheFloor(mesh, 0.0).facing_up, 0);
  // Without the floor the whole ellipsoid comes back.
  options.cut_at_floor = false;
  const TriangleMesh whole = ReconstructSurface(cloud, options, &report);
  EXPECT_FALSE(report.floor_cut);
  EXPECT_LT(whole.Min().z(), -0.98 * c);
}

// Nothing to cut: a surface that stays above the floor comes out exactly as
// without it, even 0.5 mm above it, closer than the cut plane (half a 2.8 mm
// cell up).
TEST(Surface, SurfaceJustAboveTheFloorIsNotCut) {
  const TriangleMesh truth = MakeEllipsoid(80, 60, 50, Eigen::Vector3d(0, 0, 50.5), 60, 120);
  const PointCloud cloud = EllipsoidCloud(truth, 20000);
  SurfaceOptions options;
  options.depth = 6;
  SurfaceReport report;
  const TriangleMesh with_floor = ReconstructSurface(cloud, options, &report);
  EXPECT_FALSE(report.floor_cut);
  EXPECT_EQ(report.floor_contact_mm2, 0.0);
  EXPECT_EQ(report.bridged_area_fraction, report.far_area_fraction);
  EXPECT_GT(with_floor.Min().z(), 0.0);
  EXPECT_LT(with_floor.Min().z(), 0.5 * report.cell_mm);
  options.cut_at_floor = false;
  const TriangleMesh without = ReconstructSurface(cloud, options);
  ASSERT_EQ(with_floor.faces, without.faces);
  ASSERT_EQ(with_floor.vertices, without.vertices);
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
  SurfaceOptions no_floor;
  no_floor.floor_z_mm = std::nan("");
  EXPECT_FALSE(no_floor.Check(&why));
  EXPECT_NE(why.find("floor_z_mm"), std::string::npos);
}

}  // namespace
}  // namespace polescan
