#include "polescan/util/random.h"

#include <cmath>

namespace polescan {
namespace {

std::uint64_t SplitMix64(std::uint64_t& x) {
  std::uint64_t z = (x += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

inline std::uint64_t RotateLeft(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

}  // namespace

std::uint64_t SeedFrom(const std::string& label, std::uint64_t number) {
  std::uint64_t hash = 0xcbf29ce484222325ULL;
  for (unsigned char c : label) {
    hash ^= c;
    hash *= 0x100000001b3ULL;
  }
  std::uint64_t x = hash ^ (number * 0x9e3779b97f4a7c15ULL);
  SplitMix64(x);
  return SplitMix64(x);
}

Random::Random(std::uint64_t seed) {
  std::uint64_t x = seed;
  for (auto& s : state_) s = SplitMix64(x);
}

std::uint64_t Random::Next() {
  const std::uint64_t result = RotateLeft(state_[1] * 5, 7) * 9;
  const std::uint64_t t = state_[1] << 17;
  state_[2] ^= state_[0];
  state_[3] ^= state_[1];
  state_[1] ^= state_[2];
  state_[0] ^= state_[3];
  state_[2] ^= t;
  state_[3] = RotateLeft(state_[3], 45);
  return result;
}

double Random::Uniform01() { return double(Next() >> 11) * 0x1.0p-53; }

double Random::Normal() {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  double u, v, s;
  do {
    u = 2.0 * Uniform01() - 1.0;
    v = 2.0 * Uniform01() - 1.0;
    s = u * u + v * v;
  } while (s >= 1.0 || s == 0.0);
  const double factor = std::sqrt(-2.0 * std::log(s) / s);
  spare_ = v * factor;
  has_spare_ = true;
  return u * factor;
}

std::uint32_t Random::Poisson(double mean) {
  if (mean <= 0) return 0;
  if (mean < 30) {
    // Knuth's multiplication method.
    const double limit = std::exp(-mean);
    double product = Uniform01();
    std::uint32_t count = 0;
    while (product > limit) {
      ++count;
      product *= Uniform01();
    }
    return count;
  }
  const double x = std::round(mean + std::sqrt(mean) * Normal());
  return x < 0 ? 0 : std::uint32_t(x);
}

}  // namespace polescan
