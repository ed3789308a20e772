#include "polescan/measure/iso20685.h"

#include <cmath>

#include <gtest/gtest.h>

namespace polescan {
namespace {

TEST(Iso20685, AllowableErrorsFollowTheStandardsGroups) {
  EXPECT_EQ(*Iso20685AllowableErrorMm("stature"), 4);
  EXPECT_EQ(*Iso20685AllowableErrorMm("arm_length"), 5);
  EXPECT_EQ(*Iso20685AllowableErrorMm("hip_girth"), 9);
  EXPECT_FALSE(Iso20685AllowableErrorMm("nose_length").has_value());
}

TEST(Iso20685, StudentTMatchesTables) {
  // Tabulated t(0.975): df 1 12.7062, 2 4.3027, 5 2.5706, 10 2.2281, 30 2.0423, 73 1.9930.
  EXPECT_NEAR(StudentT975(2), 4.3027, 1e-4);
  EXPECT_NEAR(StudentT975(5), 2.5706, 1e-4);
  EXPECT_NEAR(StudentT975(10), 2.2281, 1e-4);
  EXPECT_NEAR(StudentT975(30), 2.0423, 1e-4);
  EXPECT_NEAR(StudentT975(73), 1.9930, 1e-4);
  EXPECT_NEAR(StudentT975(1), 12.7062, 1e-4);
}

TEST(Iso20685, VerdictUsesTheConfidenceIntervalOfTheMean) {
  // Mean 1, sample SD 1, n 4: half width t(3) * 1 / 2.
  const IsoVerdict v = Iso20685Verdict({0, 0, 2, 2}, 4);
  EXPECT_EQ(v.n, 4);
  EXPECT_DOUBLE_EQ(v.mean_mm, 1);
  EXPECT_NEAR(v.sd_mm, std::sqrt(4.0 / 3.0), 1e-12);
  EXPECT_GT(v.ci_high_mm, 1);
  EXPECT_TRUE(v.pass);
  // A small mean with a wide interval fails; so does a mean outside.
  EXPECT_FALSE(Iso20685Verdict({-10, 10, -9, 9}, 4).pass);
  EXPECT_FALSE(Iso20685Verdict({5, 5.1, 4.9}, 4).pass);
  const IsoVerdict one = Iso20685Verdict({1}, 4);
  EXPECT_FALSE(one.enough);
  EXPECT_FALSE(one.pass);
}

}  // namespace
}  // namespace polescan
