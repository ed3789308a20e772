// ISO 20685-1 validation of scan-derived measurements: the maximum allowable
// error of each measurement polescan takes, and the verdict on a sample of
// errors (scan-derived minus truth): the 95 % confidence interval of the mean
// error must lie within +- the allowable error.
//
//   const IsoVerdict v = Iso20685Verdict(errors_mm, *Iso20685AllowableErrorMm("stature"));
//   if (v.pass) ...
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace polescan {

// Heights, small girths and breadths 4 mm; segment lengths and depths 5 mm;
// large girths (chest or bust, under-bust, waist, hip) 9 mm. nullopt for a key
// the standard's table has no entry for in polescan (docs/measurements.md).
std::optional<double> Iso20685AllowableErrorMm(const std::string& measurement);

// The 97.5th percentile of Student's t with `df` >= 1 degrees of freedom
// (the closed-form distribution inverted by bisection; within 1e-9).
double StudentT975(int df);

struct IsoVerdict {
  int n = 0;
  double mean_mm = 0;
  double sd_mm = 0;       // sample standard deviation (n - 1)
  double ci_low_mm = 0;   // 95 % confidence interval of the mean
  double ci_high_mm = 0;
  double allowed_mm = 0;
  bool enough = false;    // n >= 2: a confidence interval exists
  bool pass = false;      // enough, and the interval lies within +- allowed
};

IsoVerdict Iso20685Verdict(const std::vector<double>& errors_mm, double allowed_mm);

}  // namespace polescan
