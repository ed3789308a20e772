// Summary figures of a sample of values (distances, errors, mm), as every
// stage reports them: mean, root mean square and percentiles.
//
//   const double p99 = Percentile(distances, 0.99);
//   const double rms = RootMeanSquare(distances);
//
// Percentile definition (one for the whole project): the q-quantile of n
// values is the value of 0-based rank round(q * (n - 1)) in ascending order,
// halves rounded up, that is the sample nearest to linear interpolation's
// position; no interpolation, so the figure is always one of the values.
// Sums run in index order, so the same values give the same bits.
#pragma once

#include <cstddef>
#include <vector>

namespace polescan {

// 0 for no values.
double Mean(const std::vector<double>& values);
// sqrt(mean of squares); 0 for no values.
double RootMeanSquare(const std::vector<double>& values);

// The rank (0-based, ascending) that Percentile picks among n > 0 values for
// 0 <= q <= 1.
std::size_t PercentileRank(std::size_t n, double q);
// The q-quantile of `values` (any order; taken by value and partly
// reordered); 0 for no values.
double Percentile(std::vector<double> values, double q);
// The same for values already sorted ascending.
double PercentileOfSorted(const std::vector<double>& sorted, double q);

}  // namespace polescan
