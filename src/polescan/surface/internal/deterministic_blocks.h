// Parallel loops over fixed blocks, and sums over them in a fixed order: the
// Poisson stage's results do not depend on the number of threads.
//
//   ParallelBlocks(n, [&](std::size_t begin, std::size_t end) { ... });
//   const double sum = DeterministicSum(n, [&](std::size_t i) { return x[i] * y[i]; });
#pragma once

#include <algorithm>
#include <cstddef>
#include <numeric>
#include <vector>

#include <tbb/parallel_for.h>

namespace polescan {

// Fixed block size of parallel loops and reductions: sums do not depend on the thread count.
constexpr std::size_t kParallelBlock = 8192;

template <typename Body>
void ParallelBlocks(std::size_t n, const Body& body) {
  const std::size_t blocks = (n + kParallelBlock - 1) / kParallelBlock;
  tbb::parallel_for(std::size_t(0), blocks, [&](std::size_t b) { body(b * kParallelBlock, std::min(n, (b + 1) * kParallelBlock)); });
}

// sum over n of term(n), in a fixed order of fixed blocks.
template <typename Term>
double DeterministicSum(std::size_t n, const Term& term) {
  const std::size_t blocks = (n + kParallelBlock - 1) / kParallelBlock;
  std::vector<double> partial(blocks, 0.0);
  tbb::parallel_for(std::size_t(0), blocks, [&](std::size_t b) {
    double s = 0;
    for (std::size_t i = b * kParallelBlock; i < std::min(n, (b + 1) * kParallelBlock); ++i) s += term(i);
    partial[b] = s;
  });
  return std::accumulate(partial.begin(), partial.end(), 0.0);
}

}  // namespace polescan
