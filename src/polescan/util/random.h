// Reproducible pseudo-random numbers. The C++ standard fixes the output of
// std::mt19937_64 but not that of std::normal_distribution and friends, which
// differ between standard libraries and versions; polescan's simulations must
// give the same bytes years later, so every distribution here is our own.
//
//   Random random(SeedFrom("S001", 42));
//   double x = random.Normal();        // N(0, 1)
//   double u = random.Uniform01();     // [0, 1)
#pragma once

#include <cstdint>
#include <string>

namespace polescan {

// A 64-bit seed from a label and a number (SplitMix64 over FNV-1a of the label),
// so that independent streams ("sway", "noise/P1-1", ...) never share a seed.
std::uint64_t SeedFrom(const std::string& label, std::uint64_t number = 0);

// xoshiro256** (Blackman and Vigna), seeded through SplitMix64.
class Random {
 public:
  explicit Random(std::uint64_t seed);
  std::uint64_t Next();
  // Uniform in [0, 1) with 53 random bits.
  double Uniform01();
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform01(); }
  // Standard normal by the Marsaglia polar method.
  double Normal();
  // Poisson-distributed count with the given mean (exact for mean < 30, else
  // the normal approximation rounded, adequate for photon counts).
  std::uint32_t Poisson(double mean);

 private:
  std::uint64_t state_[4];
  bool has_spare_ = false;
  double spare_ = 0;
};

}  // namespace polescan
