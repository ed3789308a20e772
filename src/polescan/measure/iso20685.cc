#include "polescan/measure/iso20685.h"

#include <algorithm>
#include <cmath>
#include <map>

namespace polescan {

std::optional<double> Iso20685AllowableErrorMm(const std::string& measurement) {
  static const std::map<std::string, double> kAllowed = {
      {"stature", 4},          {"cervicale_height", 4}, {"waist_height", 4},     {"crotch_height", 4},
      {"shoulder_breadth", 4}, {"neck_girth", 4},       {"thigh_girth", 4},      {"knee_girth", 4},
      {"calf_girth", 4},       {"ankle_girth", 4},      {"upper_arm_girth", 4},  {"wrist_girth", 4},
      {"arm_length", 5},       {"chest_girth", 9},      {"under_bust_girth", 9},
      {"waist_girth", 9},      {"hip_girth", 9}};
  const auto it = kAllowed.find(measurement);
  if (it == kAllowed.end()) return std::nullopt;
  return it->second;
}

namespace {

// P(|T| < t) for Student's t with integer df >= 1 (the closed forms in
// theta = atan(t / sqrt(df)); Abramowitz and Stegun 26.7.3 and 26.7.4).
double StudentCentralProbability(double t, int df) {
  const double theta = std::atan(t / std::sqrt(double(df)));
  const double s = std::sin(theta), c = std::cos(theta), c2 = c * c;
  double sum = 0, term = 0;
  if (df % 2 == 1) {
    if (df > 1) {
      term = c;
      sum = term;
      for (int k = 3; k <= df - 2; k += 2) {
        term *= c2 * (k - 1) / k;
        sum += term;
      }
    }
    return 2 / M_PI * (theta + s * sum);
  }
  term = 1;
  sum = 1;
  for (int k = 2; k <= df - 2; k += 2) {
    term *= c2 * (k - 1) / k;
    sum += term;
  }
  return s * sum;
}

}  // namespace

double StudentT975(int df) {
  df = std::max(df, 1);
  double low = 0, high = 64;  // t(0.975, 1) = 12.71
  for (int i = 0; i < 200 && high - low > 1e-12; ++i) {
    const double mid = 0.5 * (low + high);
    (StudentCentralProbability(mid, df) < 0.95 ? low : high) = mid;
  }
  return 0.5 * (low + high);
}

IsoVerdict Iso20685Verdict(const std::vector<double>& errors_mm, double allowed_mm) {
  IsoVerdict v;
  v.n = int(errors_mm.size());
  v.allowed_mm = allowed_mm;
  if (v.n == 0) return v;
  double sum = 0;
  for (double e : errors_mm) sum += e;
  v.mean_mm = sum / v.n;
  v.ci_low_mm = v.ci_high_mm = v.mean_mm;
  if (v.n < 2) return v;
  double squares = 0;
  for (double e : errors_mm) squares += (e - v.mean_mm) * (e - v.mean_mm);
  v.sd_mm = std::sqrt(squares / (v.n - 1));
  const double half = StudentT975(v.n - 1) * v.sd_mm / std::sqrt(double(v.n));
  v.ci_low_mm = v.mean_mm - half;
  v.ci_high_mm = v.mean_mm + half;
  v.enough = true;
  v.pass = -allowed_mm <= v.ci_low_mm && v.ci_high_mm <= allowed_mm;
  return v;
}

}  // namespace polescan
