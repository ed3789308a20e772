#include "polescan/util/statistics.h"

#include <algorithm>
#include <cmath>
#include <iterator>

namespace polescan {

double Mean(const std::vector<double>& values) {
  if (values.empty()) return 0;
  double sum = 0;
  for (double v : values) sum += v;
  return sum / double(values.size());
}

double RootMeanSquare(const std::vector<double>& values) {
  if (values.empty()) return 0;
  double sum2 = 0;
  for (double v : values) sum2 += v * v;
  return std::sqrt(sum2 / double(values.size()));
}

std::size_t PercentileRank(std::size_t n, double q) {
  return std::min(n - 1, std::size_t(q * double(n - 1) + 0.5));
}

double Percentile(std::vector<double> values, double q) {
  if (values.empty()) return 0;
  const std::size_t k = PercentileRank(values.size(), q);
  std::nth_element(values.begin(), values.begin() + std::ptrdiff_t(k), values.end());
  return values[k];
}

double PercentileOfSorted(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) return 0;
  return sorted[PercentileRank(sorted.size(), q)];
}

}  // namespace polescan
