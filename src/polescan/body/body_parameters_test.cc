#include "polescan/body/body_parameters.h"

#include <cmath>

#include <gtest/gtest.h>

#include "polescan/body/ansur2_statistics.h"
#include "polescan/measure/body_measurements.h"
#include "polescan/util/error.h"

namespace polescan {
namespace {

std::string ErrorOf(const std::string& text) {
  try {
    ParseBodyParameters(JsonDocument::Parse(text, "body.json"));
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

TEST(BodyDistribution, ReproducesTheSurveyTable) {
  for (Sex sex : {Sex::kMale, Sex::kFemale}) {
    const BodyDistribution& d = BodyDistribution::For(sex);
    const Ansur2Table& t = Ansur2TableFor(sex);
    ASSERT_EQ(d.num_variables(), t.num_variables);
    EXPECT_EQ(d.keys().size() + 1, TargetKeys().size() + DriverKeys().size());  // + arm_length
    for (int i = 0; i < d.num_variables(); ++i) {
      EXPECT_DOUBLE_EQ(d.mean()(i), t.mean_mm[i]);
      EXPECT_DOUBLE_EQ(d.covariance()(i, i), t.sd_mm[i] * t.sd_mm[i]);
    }
  }
  // The numbers quoted in the data's README (rounded there).
  const BodyDistribution& men = BodyDistribution::For(Sex::kMale);
  EXPECT_NEAR(men.Mean(kStature), 1756, 1);
  EXPECT_NEAR(men.Sd(kStature), 69, 1);
  EXPECT_NEAR(BodyDistribution::For(Sex::kFemale).Mean(kHipGirth), 1021, 1);
  EXPECT_EQ(DimensionAnsurName(kHipGirth), "buttockcircumference");
  EXPECT_EQ(DimensionAnsurName(kArmLength), "acromionradialelength + radialestylionlength");
}

TEST(BodyDistribution, ConditionalMeanFollowsTheCorrelations) {
  const BodyDistribution& d = BodyDistribution::For(Sex::kMale);
  const auto unconditioned = d.ConditionalMean({});
  EXPECT_NEAR(unconditioned.at(kCrotchHeight), d.Mean(kCrotchHeight), 1e-9);
  // One SD taller: the crotch rises by r(stature, crotch) SDs, about 0.86 x 46.5 mm.
  const auto taller = d.ConditionalMean({{kStature, d.Mean(kStature) + d.Sd(kStature)}});
  const int s = d.Index(kStature), c = d.Index(kCrotchHeight);
  const double r = d.covariance()(s, c) / (d.sd()(s) * d.sd()(c));
  EXPECT_NEAR(r, 0.86, 0.01);
  EXPECT_NEAR(taller.at(kCrotchHeight) - d.Mean(kCrotchHeight), r * d.Sd(kCrotchHeight), 1e-6);
  // arm_length is a linear combination: conditioning on it splits it between its parts.
  const auto arm = d.ConditionalMean({{kArmLength, 650}});
  EXPECT_NEAR(arm.at("upper_arm_length") + arm.at("forearm_length"), 650, 1e-9);
  EXPECT_THROW(d.ConditionalMean({{kArmLength, 650}, {"upper_arm_length", 350}, {"forearm_length", 280}}), InputError);
}

TEST(BodyParameters, TypedDriverKeysAreTheDriverKeys) {
  // The generator looks drivers up by Driver; every one must name a driver
  // of the survey table, all of them, in the table's order.
  std::vector<std::string> names;
  for (const Driver driver : AllDrivers()) names.push_back(DriverName(driver));
  EXPECT_EQ(names, DriverKeys());
  const BodyParameters median = MedianBody(Sex::kFemale);
  EXPECT_EQ(median.at(Driver::kWaistDepth), median.at("waist_depth"));
}

TEST(BodyParameters, MedianBodiesUseTheSurveyMedians) {
  for (Sex sex : {Sex::kMale, Sex::kFemale}) {
    const BodyParameters p = MedianBody(sex);
    p.Check();
    const BodyDistribution& d = BodyDistribution::For(sex);
    for (const std::string& key : TargetKeys()) EXPECT_DOUBLE_EQ(p.at(key), d.Median(key)) << key;
    EXPECT_NEAR(p.at("upper_arm_length") + p.at("forearm_length"), p.at(kArmLength), 1e-9);
    // Drivers sit near their means for a median body.
    for (const std::string& key : DriverKeys()) {
      EXPECT_LT(std::abs(p.at(key) - d.Mean(key)), 0.6 * d.Sd(key)) << key;
    }
  }
  EXPECT_DOUBLE_EQ(MedianBody(Sex::kMale).at(kStature), 1755);
  EXPECT_DOUBLE_EQ(MedianBody(Sex::kFemale).at(kChestGirth), 940);
}

TEST(BodyParameters, SamplesAreReproducibleAndFollowTheSurvey) {
  const BodyParameters a = SampleBody(Sex::kFemale, 7, 3), b = SampleBody(Sex::kFemale, 7, 3);
  EXPECT_EQ(a.dimensions_mm, b.dimensions_mm);
  EXPECT_EQ(a.id, "F-7-0003");
  EXPECT_NE(SampleBody(Sex::kFemale, 7, 4).dimensions_mm, a.dimensions_mm);
  EXPECT_NE(SampleBody(Sex::kFemale, 8, 3).dimensions_mm, a.dimensions_mm);
  EXPECT_NE(SampleBody(Sex::kMale, 7, 3).dimensions_mm, a.dimensions_mm);
  // 400 draws: means within 4 standard errors, the stature-crotch correlation
  // within 0.05, nothing beyond the 3 SD truncation.
  const BodyDistribution& d = BodyDistribution::For(Sex::kMale);
  const int n = 400;
  double sum_s = 0, sum_c = 0, sum_ss = 0, sum_cc = 0, sum_sc = 0;
  for (int i = 0; i < n; ++i) {
    const BodyParameters p = SampleBody(Sex::kMale, 1, i);
    p.Check();
    for (const std::string& key : DriverKeys()) {
      ASSERT_LE(std::abs(p.at(key) - d.Mean(key)), 3 * d.Sd(key) + 1e-9) << key;
    }
    const double s = p.at(kStature), c = p.at(kCrotchHeight);
    sum_s += s, sum_c += c, sum_ss += s * s, sum_cc += c * c, sum_sc += s * c;
  }
  const double ms = sum_s / n, mc = sum_c / n;
  EXPECT_NEAR(ms, d.Mean(kStature), 4 * d.Sd(kStature) / std::sqrt(n));
  EXPECT_NEAR(mc, d.Mean(kCrotchHeight), 4 * d.Sd(kCrotchHeight) / std::sqrt(n));
  const double r = (sum_sc / n - ms * mc) / std::sqrt((sum_ss / n - ms * ms) * (sum_cc / n - mc * mc));
  EXPECT_NEAR(r, 0.86, 0.05);
}

TEST(BodyParameters, ParsesADescription) {
  const BodyParameters p = ParseBodyParameters(JsonDocument::Parse(R"({
      "format_name": "polescan-body", "format_version": "1.0.0", "sex": "female", "id": "tall",
      "targets_mm": {"stature": 1800, "hip_girth": 1100},
      "drivers_mm": {"foot_length": 270},
      "arm_abduction_deg": 35, "leg_spread_deg": 5})",
                                                                   "tall.json"));
  EXPECT_EQ(p.sex, Sex::kFemale);
  EXPECT_EQ(p.id, "tall");
  EXPECT_DOUBLE_EQ(p.at(kStature), 1800);
  EXPECT_DOUBLE_EQ(p.at(kHipGirth), 1100);
  EXPECT_DOUBLE_EQ(p.at("foot_length"), 270);
  EXPECT_DOUBLE_EQ(p.arm_abduction_deg, 35);
  EXPECT_DOUBLE_EQ(p.leg_spread_deg, 5);
  // Unspecified values follow the specified ones: a tall woman has a high crotch.
  EXPECT_GT(p.at(kCrotchHeight), BodyDistribution::For(Sex::kFemale).Mean(kCrotchHeight) + 60);
  // Fully specified parameters survive a round trip.
  const BodyParameters back =
      ParseBodyParameters(JsonDocument::Parse(BodyParametersToJson(p).dump(), "back.json"));
  for (const auto& [key, value] : p.dimensions_mm) EXPECT_NEAR(back.at(key), value, 1e-6) << key;
  // The file name is the default id.
  EXPECT_EQ(ParseBodyParameters(JsonDocument::Parse(
                R"({"format_name": "polescan-body", "format_version": "1.2.0", "sex": "male"})", "dir/S007.json"))
                .id,
            "S007");
}

TEST(BodyParameters, ErrorsNameTheField) {
  const std::string head = R"({"format_name": "polescan-body", "format_version": "1.0.0", "sex": "male", )";
  EXPECT_EQ(ErrorOf(head + R"("targets_mm": {"stature": 3000}})"),
            "body.json: targets_mm.stature: value 3000 is outside [1413.0, 2099.0]");
  EXPECT_NE(ErrorOf(head + R"("targets_mm": {"statur": 1700}})").find("body.json: targets_mm.statur: unknown target"),
            std::string::npos);
  EXPECT_NE(ErrorOf(head + R"("targets_mm": {"foot_length": 260}})").find("targets_mm.foot_length: is a driver"),
            std::string::npos);
  EXPECT_NE(ErrorOf(head + R"("drivers_mm": {"stature": 1700}})").find("drivers_mm.stature: is a target"),
            std::string::npos);
  EXPECT_NE(ErrorOf(head + R"("drivers_mm": {"foot_size": 260}})").find("drivers_mm.foot_size: unknown driver"),
            std::string::npos);
  EXPECT_NE(ErrorOf(head + R"("drivers_mm": {"foot_length": "big"}})").find("drivers_mm.foot_length: expected a number"),
            std::string::npos);
  EXPECT_NE(ErrorOf(head + R"("arm_abduction_deg": 95})").find("body.json: arm_abduction_deg: value 95 is outside"),
            std::string::npos);
  EXPECT_NE(ErrorOf(head + R"("leg_spread_deg": -1})").find("leg_spread_deg"), std::string::npos);
  EXPECT_NE(ErrorOf(head + R"("pose": "A"})").find("pose"), std::string::npos);
  EXPECT_NE(ErrorOf(head + R"("targets_mm": {"arm_length": 600}, "drivers_mm": {"upper_arm_length": 330,
                                "forearm_length": 260}})")
                .find("arm_length"),
            std::string::npos);
  EXPECT_NE(ErrorOf(R"({"format_name": "polescan-body", "format_version": "1.0.0", "sex": "other"})").find("body.json: sex:"),
            std::string::npos);
  EXPECT_NE(ErrorOf(R"({"format_name": "polescan-rig", "format_version": "1.0.0", "sex": "male"})").find("format_name"),
            std::string::npos);
  EXPECT_NE(ErrorOf(R"({"format_name": "polescan-body", "format_version": "2.0.0", "sex": "male"})")
                .find("format_version: unsupported version \"2.0.0\""),
            std::string::npos);
  EXPECT_NE(ErrorOf(R"({"format_name": "polescan-body", "format_version": "1.0.0"})").find("body.json: sex: required"),
            std::string::npos);
  BodyParameters p = MedianBody(Sex::kMale);
  p.dimensions_mm.erase("foot_length");
  try {
    p.Check();
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "median-male: dimensions_mm.foot_length: missing");
  }
}

}  // namespace
}  // namespace polescan
