#include "polescan/util/statistics.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>


namespace polescan {
namespace {

TEST(Statistics, MeanAndRootMeanSquare) {
  EXPECT_EQ(Mean({}), 0.0);
  EXPECT_EQ(RootMeanSquare({}), 0.0);
  EXPECT_DOUBLE_EQ(Mean({1, 2, 3, 6}), 3.0);
  EXPECT_DOUBLE_EQ(RootMeanSquare({3, -4}), std::sqrt(12.5));
}

TEST(Statistics, PercentileIsTheValueOfTheRoundedRank) {
  EXPECT_EQ(Percentile({}, 0.99), 0.0);
  EXPECT_EQ(Percentile({7}, 0.99), 7.0);
  // 11 values 0..10: rank q * 10 rounded.
  std::vector<double> values = {10, 0, 9, 1, 8, 2, 7, 3, 6, 4, 5};
  EXPECT_EQ(Percentile(values, 0.0), 0.0);
  EXPECT_EQ(Percentile(values, 0.5), 5.0);
  EXPECT_EQ(Percentile(values, 0.94), 9.0);   // 9.4 -> 9
  EXPECT_EQ(Percentile(values, 0.95), 10.0);  // 9.5 -> 10 (halves up)
  EXPECT_EQ(Percentile(values, 1.0), 10.0);
  // 1001 values: the 99th percentile is rank 990, one of the values.
  EXPECT_EQ(PercentileRank(1001, 0.99), 990u);
  EXPECT_EQ(PercentileRank(1, 0.99), 0u);
}

TEST(Statistics, PercentileAgreesWithSortingForAnyOrder) {
  std::mt19937_64 random(3);
  std::normal_distribution<double> normal(0, 2);
  for (int n : {2, 3, 10, 99, 100, 101, 12345}) {
    std::vector<double> values(static_cast<std::size_t>(n));
    for (double& v : values) v = std::abs(normal(random));
    std::vector<double> sorted = values;
    std::sort(sorted.begin(), sorted.end());
    for (double q : {0.01, 0.5, 0.9, 0.99}) {
      const double expected = sorted[std::size_t(std::lround(q * double(n - 1)))];
      EXPECT_EQ(Percentile(values, q), expected) << n << " " << q;
      EXPECT_EQ(PercentileOfSorted(sorted, q), expected) << n << " " << q;
    }
  }
}

}  // namespace
}  // namespace polescan
