#include "polescan/body/body_generator.h"

#include <cmath>
#include <set>

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include "polescan/measure/body_measurements.h"
#include "polescan/util/error.h"

namespace polescan {
namespace {

// The acceptance tolerance for the ANSUR median bodies; the generator itself
// iterates to 0.5 mm.
constexpr double kMedianToleranceMm = 2.0;

const GeneratedBody& Median(Sex sex) {
  static const GeneratedBody male = GenerateBody(MedianBody(Sex::kMale));
  static const GeneratedBody female = GenerateBody(MedianBody(Sex::kFemale));
  return sex == Sex::kMale ? male : female;
}

class MedianBodies : public ::testing::TestWithParam<Sex> {};

// The measurements the generator takes without fitting them, against the
// ANSUR II values they reproduce: the body's own dimension where its
// parameters hold that ANSUR II variable (the driver that shaped that part),
// else the ANSUR II population. Tolerances follow from how the shape is built
// (body_shape.cc), and each is a few SD of ANSUR II tighter than "anything".
void ExpectMeasuredOnlyMatchAnsur(const GeneratedBody& body) {
  const auto& m = body.measured_mm;
  const BodyParameters& p = body.parameters;
  const BodyDistribution& ansur = BodyDistribution::For(body.sex);
  // Cervicale and omphalion stand at their ANSUR heights (unless anatomical
  // order pushes them apart, which no body here needs) and the lowest vertex
  // lies within a fraction of a cell of the floor at z = 0.
  EXPECT_NEAR(m.at(kCervicaleHeight), p.at(Driver::kCervicaleHeight), 1.0) << body.id;
  EXPECT_NEAR(m.at(kWaistHeight), p.at(Driver::kWaistHeight), 1.0) << body.id;
  // The ankle's narrowest section is the driver's circle, flattened to semi-axes
  // 1.05 and 0.95 of its radius (+0.3 % of perimeter): within 1 %.
  EXPECT_NEAR(m.at(kAnkleGirth), p.at(Driver::kAnkleGirth), 0.01 * p.at(Driver::kAnkleGirth)) << body.id;
  // The calf's belly is the driver's girth (section 1.08 by 0.92 of its radius,
  // +0.5 %). Where the lower thigh is much fuller than the calf, the shank
  // tapers from the knee without a bulge and the largest girth of the search
  // lies at its top (20 % down the leg), a few per cent above the driver.
  EXPECT_GE(m.at(kCalfGirth), p.at(Driver::kCalfGirth) - 2.0) << body.id;
  EXPECT_LE(m.at(kCalfGirth), 1.04 * p.at(Driver::kCalfGirth)) << body.id;
  // The forearm and the hand meet at the stylion with a 14 mm seam, which
  // swells the surface there by up to 14 / 6 = 2.3 mm (15 mm of girth), on a
  // section of semi-axes 1.15 and 0.85 of the driver's radius (+1.8 %).
  EXPECT_GE(m.at(kWristGirth), p.at(Driver::kWristGirth)) << body.id;
  EXPECT_LE(m.at(kWristGirth), 1.018 * p.at(Driver::kWristGirth) + 15.0) << body.id;
  // ANSUR II's biceps girth is flexed; the relaxed arm (the generator's 0.90
  // of it at the biceps, the deltoid's taper above adding or taking up to
  // 8 % at the tape's level) reads less, by no more than 18 %.
  EXPECT_LT(m.at(kUpperArmGirth), p.at(Driver::kBicepsGirthFlexed)) << body.id;
  EXPECT_GT(m.at(kUpperArmGirth), 0.82 * p.at(Driver::kBicepsGirthFlexed)) << body.id;
  // No ANSUR II knee girth: no fuller than the thigh just above the knee
  // (lowerthighcircumference, +2 % for the seam of thigh and shank), within
  // that variable's population range, and fuller than the calf's driver.
  EXPECT_LE(m.at(kKneeGirth), 1.02 * p.at(Driver::kLowerThighGirth)) << body.id;
  EXPECT_GT(m.at(kKneeGirth), ansur.Mean("lower_thigh_girth") - 3 * ansur.Sd("lower_thigh_girth")) << body.id;
  EXPECT_LT(m.at(kKneeGirth), ansur.Mean("lower_thigh_girth") + 3 * ansur.Sd("lower_thigh_girth")) << body.id;
  // No ANSUR II under-bust girth: below the bust by 50 to 200 mm (2 to 8
  // inches, the bust-to-band differences of cup sizes B to H). Men have none.
  if (body.sex == Sex::kFemale) {
    EXPECT_GT(m.at(kChestGirth) - m.at(kUnderBustGirth), 50.0) << body.id;
    EXPECT_LT(m.at(kChestGirth) - m.at(kUnderBustGirth), 200.0) << body.id;
  } else {
    EXPECT_FALSE(m.count(kUnderBustGirth)) << body.id;
  }
}

TEST_P(MedianBodies, LandWithinTwoMillimetresOfEveryTarget) {
  const GeneratedBody& body = Median(GetParam());
  ASSERT_EQ(body.measured_mm.size(), BodyMeasurementKeys(GetParam()).size());
  for (const std::string& key : BodyMeasurementKeys(GetParam())) EXPECT_TRUE(body.measured_mm.count(key)) << key;
  ASSERT_EQ(body.targets_mm.size(), TargetKeys().size());
  ASSERT_EQ(body.deviation_mm.size(), TargetKeys().size());
  for (const std::string& key : TargetKeys()) {
    EXPECT_NEAR(body.measured_mm.at(key), body.targets_mm.at(key), kMedianToleranceMm) << key;
    EXPECT_DOUBLE_EQ(body.targets_mm.at(key), MedianBody(GetParam()).at(key)) << key;
  }
  EXPECT_TRUE(body.converged) << "worst " << body.MaxAbsDeviation() << " mm";
  // The reported measurements are the measure module's, on the returned mesh.
  const BodyMeasurements again = MeasureBody(body.mesh, body.landmarks, BodyMeasurementKeys(GetParam()));
  ASSERT_EQ(again.values_mm.size(), body.measured_mm.size());
  for (const auto& [key, value] : again.values_mm) EXPECT_NEAR(value, body.measured_mm.at(key), 1e-9) << key;
}

TEST_P(MedianBodies, MeasuredOnlyMeasurementsMatchAnsur) { ExpectMeasuredOnlyMatchAnsur(Median(GetParam())); }

TEST_P(MedianBodies, AreOneClosedManifold) {
  const GeneratedBody& body = Median(GetParam());
  const MeshTopology t = AnalyzeTopology(body.mesh);
  EXPECT_TRUE(t.IsClosedManifold()) << t.Describe();
  EXPECT_EQ(t.components, 1) << t.Describe();
  EXPECT_EQ(t.unreferenced_vertices, 0);
  EXPECT_GT(body.mesh.SignedVolume(), 0);
  // A body of 50 to 90 litres, 1.4 to 2.3 m^2 of skin; the feet on the floor.
  EXPECT_GT(body.mesh.SignedVolume(), 40e6);
  EXPECT_LT(body.mesh.SignedVolume(), 100e6);
  EXPECT_GT(body.mesh.SurfaceArea(), 1.3e6);
  EXPECT_LT(body.mesh.SurfaceArea(), 2.4e6);
  EXPECT_NEAR(body.mesh.Min().z(), 0, 1.0);
  EXPECT_NEAR(body.mesh.Max().z(), body.targets_mm.at(kStature), kMedianToleranceMm);
}

TEST_P(MedianBodies, HavePartsZonesAndLandmarks) {
  const GeneratedBody& body = Median(GetParam());
  ASSERT_EQ(body.mesh.vertex_labels.size(), body.mesh.vertices.size());
  ASSERT_EQ(body.zones.size(), body.mesh.vertices.size());
  std::vector<int> count(kNumBodyParts, 0);
  for (int label : body.mesh.vertex_labels) {
    ASSERT_GE(label, 0);
    ASSERT_LT(label, kNumBodyParts);
    ++count[std::size_t(label)];
  }
  for (int p = 0; p < kNumBodyParts; ++p) EXPECT_GT(count[std::size_t(p)], 100) << BodyPartNames()[std::size_t(p)];
  // Left is +Y: the left hand's vertices lie on the +Y side.
  for (std::size_t i = 0; i < body.mesh.vertices.size(); ++i) {
    const int label = body.mesh.vertex_labels[i];
    const Eigen::Vector3d& v = body.mesh.vertices[i];
    if (label == kPartHandLeft) {
      ASSERT_GT(v.y(), 200);
    } else if (label == kPartFootRight) {
      ASSERT_LT(v.y(), 0);
    } else if (label == kPartHead) {
      ASSERT_GT(v.z(), 1300);
    }
  }
  int zones[3] = {0, 0, 0};
  for (std::uint8_t z : body.zones) {
    for (int b = 0; b < 3; ++b) zones[b] += (z >> b) & 1;
  }
  for (int b = 0; b < 3; ++b) EXPECT_GT(zones[b], 50) << "zone bit " << b;
  for (const char* name : {"vertex", "acromion_left", "acromion_right", "radiale_right", "stylion_right", "omphalion",
                           "crotch", "gluteal_furrow_right", "chest_point_left", "chest_point_right", "neck_front",
                           "neck_back", "buttock_point", "cervicale", "axilla_left", "submental", "knee_right",
                           "lateral_femoral_epicondyle_right", "lateral_malleolus_right"}) {
    EXPECT_TRUE(body.landmarks.count(name)) << name;
  }
  const bool female = GetParam() == Sex::kFemale;
  EXPECT_EQ(body.landmarks.count(kLandmarkInframammaryFoldLeft), female ? 1u : 0u);
  EXPECT_EQ(body.landmarks.count(kLandmarkInframammaryFoldRight), female ? 1u : 0u);
  if (female) {
    // The folds lie below the bust points and behind them.
    const Eigen::Vector3d bust = body.landmarks.at(kLandmarkChestPointLeft),
                          fold = body.landmarks.at(kLandmarkInframammaryFoldLeft);
    EXPECT_LT(fold.z(), bust.z() - 20);
    EXPECT_GT(fold.z(), bust.z() - 150);
    EXPECT_LT(fold.x(), bust.x() - 10);
  }
  // Facing +X: the nose-side of the head and the navel are in front.
  EXPECT_GT(body.landmarks.at("omphalion").x(), body.landmarks.at("buttock_point").x() + 150);
  EXPECT_GT(body.landmarks.at("acromion_left").y(), 150);
  EXPECT_LT(body.landmarks.at("acromion_right").y(), -150);
  const nlohmann::json truth = body.ToTruthJson();
  EXPECT_EQ(truth["format_name"], "polescan-body-truth");
  EXPECT_EQ(truth["sex"], ToString(GetParam()));
  EXPECT_EQ(truth["measurements_mm"].size(), BodyMeasurementKeys(GetParam()).size());
  EXPECT_EQ(truth["measurements_mm"].contains(kUnderBustGirth), female);
  EXPECT_EQ(truth["targets_mm"].size(), 9u);
  EXPECT_TRUE(truth["mesh"]["closed_manifold"].get<bool>());
  EXPECT_EQ(truth["parts"].size(), std::size_t(kNumBodyParts));
}

INSTANTIATE_TEST_SUITE_P(Sexes, MedianBodies, ::testing::Values(Sex::kMale, Sex::kFemale),
                         [](const auto& info) { return ToString(info.param); });

TEST(GenerateBody, IsDeterministicAtAnyThreadCount) {
  const BodyParameters p = SampleBody(Sex::kFemale, 11, 2);
  const GeneratedBody a = GenerateBody(p);
  GeneratedBody b;
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    b = GenerateBody(p);
  }
  EXPECT_EQ(a.mesh.vertices, b.mesh.vertices);
  EXPECT_EQ(a.mesh.faces, b.mesh.faces);
  EXPECT_EQ(a.mesh.vertex_labels, b.mesh.vertex_labels);
  EXPECT_EQ(a.zones, b.zones);
  EXPECT_EQ(a.ToTruthJson().dump(), b.ToTruthJson().dump());
}

TEST(GenerateBody, SampledSubjectsArePlausible) {
  for (int i = 0; i < 4; ++i) {
    const Sex sex = i % 2 ? Sex::kFemale : Sex::kMale;
    const GeneratedBody body = GenerateBody(SampleBody(sex, 5, i));
    const auto& m = body.measured_mm;
    EXPECT_LT(body.MaxAbsDeviation(), 5.0) << body.id;
    EXPECT_LT(m.at(kWaistGirth), m.at(kChestGirth) + 300) << body.id;
    EXPECT_LT(m.at(kCrotchHeight), 0.5 * m.at(kStature) + 100) << body.id;
    EXPECT_GT(m.at(kCrotchHeight), 0.35 * m.at(kStature)) << body.id;
    EXPECT_LT(m.at(kNeckGirth), m.at(kChestGirth) / 2) << body.id;
    EXPECT_LT(m.at(kShoulderBreadth), m.at(kStature) / 3) << body.id;
    ExpectMeasuredOnlyMatchAnsur(body);
    const MeshTopology t = AnalyzeTopology(body.mesh);
    EXPECT_TRUE(t.IsClosedManifold()) << body.id << ": " << t.Describe();
    EXPECT_EQ(t.components, 1) << body.id;
  }
}

TEST(GenerateBody, PoseFollowsTheAngles) {
  BodyParameters p = MedianBody(Sex::kMale);
  p.arm_abduction_deg = 25;
  p.leg_spread_deg = 3;
  const GeneratedBody narrow = GenerateBody(p);
  const GeneratedBody wide = Median(Sex::kMale);  // 40 and 8 degrees
  EXPECT_LT(narrow.landmarks.at("stylion_left").y(), wide.landmarks.at("stylion_left").y() - 80);
  EXPECT_LT(narrow.landmarks.at("lateral_malleolus_left").y(), wide.landmarks.at("lateral_malleolus_left").y() - 30);
  EXPECT_LT(narrow.MaxAbsDeviation(), kMedianToleranceMm);
  EXPECT_TRUE(AnalyzeTopology(narrow.mesh).IsClosedManifold());
}

TEST(GenerateBody, RejectsBadOptionsAndParameters) {
  GenerateBodyOptions options;
  options.grid_mm = 0.1;
  EXPECT_THROW(GenerateBody(MedianBody(Sex::kMale), options), InputError);
  BodyParameters p = MedianBody(Sex::kMale);
  p.arm_abduction_deg = 120;
  EXPECT_THROW(GenerateBody(p), InputError);
  EXPECT_EQ(BodyPartFromName("forearm_right"), kPartForearmRight);
  EXPECT_THROW(BodyPartFromName("tail"), InputError);
}

}  // namespace
}  // namespace polescan
