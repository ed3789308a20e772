#include "polescan/decode/truth_check.h"

#include <algorithm>
#include <cmath>

#include "polescan/util/error.h"
#include "polescan/util/statistics.h"

namespace polescan {

std::vector<ViewError> CompareWithTruth(const RangeBundle& range, const std::vector<RangefinderTruth>& truth) {
  std::vector<ViewError> out;
  for (const RangeImage& image : range.rangefinders) {
    const RangefinderTruth* t = nullptr;
    for (const RangefinderTruth& candidate : truth) {
      if (candidate.id == image.id) t = &candidate;
    }
    if (!t) throw InputError("truth: no rangefinder " + image.id);
    if (t->width != image.width || t->height != image.height) {
      throw InputError("truth: rangefinder " + image.id + " has another image size");
    }
    ViewError e;
    e.id = image.id;
    std::vector<double> errors;
    double sum2 = 0, sum2_1m = 0;
    double estimate_sum2[kRangeEstimateCount] = {};
    for (int v = 0; v < image.height; ++v) {
      for (int u = 0; u < image.width; ++u) {
        const std::size_t i = std::size_t(v) * std::size_t(image.width) + std::size_t(u);
        const std::uint8_t flags = t->flags[i];
        const bool lit = flags & kTruthLit, interfered = flags & kTruthInterfered;
        e.lit += lit && !interfered;
        e.interfered_pixels += lit && interfered;
        if (image.mask[i] != kRangeValid) continue;
        ++e.valid;
        if (!(flags & kTruthHit)) {
          ++e.valid_no_surface;
          continue;
        }
        // The truth point on the same camera ray: depth along z.
        const Eigen::Vector3d p(image.xyz_mm[3 * i], image.xyz_mm[3 * i + 1], image.xyz_mm[3 * i + 2]);
        const double true_z = t->depth_mm[i];
        const Eigen::Vector3d truth_point = p * (true_z / p.z());
        const double error = (p - truth_point).norm();
        if (!lit) {
          ++e.valid_shadowed;
          continue;
        }
        if (interfered) {
          ++e.valid_interfered;
          e.interfered_over_5mm += error > 5;
          continue;
        }
        ++e.valid_lit;
        if (!image.estimate.empty()) {
          const int k = std::min<int>(image.estimate[i], kRangeEstimateCount - 1);
          ++e.estimate_points[k];
          estimate_sum2[k] += error * error;
          e.estimate_over_5mm[k] += error > 5;
        }
        if (!image.IsSubStripe(i)) {
          ++e.codes;
          e.codes_over_5mm += error > 5;
          continue;
        }
        ++e.sub_stripe;
        errors.push_back(error);
        sum2 += error * error;
        e.over_5mm += error > 5;
        if (true_z >= 800 && true_z <= 1200) {
          ++e.near_1m;
          sum2_1m += error * error;
        }
      }
    }
    std::sort(errors.begin(), errors.end());
    if (!errors.empty()) {
      e.rms_mm = std::sqrt(sum2 / double(errors.size()));
      e.p99_mm = PercentileOfSorted(errors, 0.99);
      e.max_mm = errors.back();
    }
    if (e.near_1m > 0) e.rms_1m_mm = std::sqrt(sum2_1m / double(e.near_1m));
    for (int k = 0; k < kRangeEstimateCount; ++k) {
      if (e.estimate_points[k] > 0) e.estimate_rms_mm[k] = std::sqrt(estimate_sum2[k] / double(e.estimate_points[k]));
    }
    out.push_back(e);
  }
  return out;
}

}  // namespace polescan
