#include "polescan/util/random.h"

#include <cmath>

#include <gtest/gtest.h>

namespace polescan {
namespace {

TEST(Random, ReproducibleAndIndependentStreams) {
  Random a(SeedFrom("noise/P1-1", 3)), b(SeedFrom("noise/P1-1", 3)), c(SeedFrom("noise/P1-2", 3));
  for (int i = 0; i < 100; ++i) {
    const std::uint64_t x = a.Next();
    EXPECT_EQ(x, b.Next());
    EXPECT_NE(x, c.Next());
  }
  // Pinned against an independent Python implementation of SplitMix64 + xoshiro256**:
  // a change of generator or seeding would change every simulation.
  Random pinned(12345);
  EXPECT_EQ(pinned.Next(), 13720838825685603483ULL);
}

TEST(Random, NormalHasUnitMoments) {
  Random random(7);
  const int n = 200000;
  double sum = 0, sum2 = 0;
  for (int i = 0; i < n; ++i) {
    const double x = random.Normal();
    sum += x;
    sum2 += x * x;
  }
  const double mean = sum / n, variance = sum2 / n - mean * mean;
  EXPECT_NEAR(mean, 0.0, 5.0 / std::sqrt(double(n)));
  EXPECT_NEAR(variance, 1.0, 0.02);
}

TEST(Random, PoissonMeanAndVariance) {
  Random random(9);
  for (double mean : {0.5, 12.0, 400.0}) {
    const int n = 100000;
    double sum = 0, sum2 = 0;
    for (int i = 0; i < n; ++i) {
      const double x = random.Poisson(mean);
      sum += x;
      sum2 += x * x;
    }
    const double m = sum / n, v = sum2 / n - m * m;
    EXPECT_NEAR(m, mean, 5 * std::sqrt(mean / n)) << mean;
    EXPECT_NEAR(v / mean, 1.0, 0.05) << mean;
  }
}

}  // namespace
}  // namespace polescan
