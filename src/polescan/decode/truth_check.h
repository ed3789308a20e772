// A decoded range bundle against the simulator's ground truth (format/truth.md):
// per rangefinder, the error of every valid point along its camera ray, and
// whether points appear where the own projector does not light the surface
// (shadow) or where a second projector of the slot also lights it (interference).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "polescan/bundle/range_bundle.h"
#include "polescan/bundle/truth_bundle.h"

namespace polescan {

struct ViewError {
  std::string id;
  std::int64_t lit = 0;            // pixels the own projector lights, no second projector
  std::int64_t valid = 0;          // pixels with a point
  std::int64_t valid_lit = 0;      // of them, on lit, uninterfered surface
  // Over the sub-stripe points (fine, wide and noise fits; every valid point
  // of a format 1.0 bundle) on lit, uninterfered surface seen at 0.8-1.2 m
  // ("about 1 m").
  std::int64_t near_1m = 0;
  double rms_1m_mm = 0;
  // Over every sub-stripe point on lit, uninterfered surface.
  std::int64_t sub_stripe = 0;
  double rms_mm = 0, p99_mm = 0, max_mm = 0;
  std::int64_t over_5mm = 0;
  // Over the codes (stripe and block) on lit, uninterfered surface.
  std::int64_t codes = 0, codes_over_5mm = 0;
  // Valid points where the truth says no point can be measured.
  std::int64_t valid_no_surface = 0;   // the ray hits nothing
  std::int64_t valid_shadowed = 0;     // not lit by the own projector
  std::int64_t valid_interfered = 0;   // lit by a second projector of the slot too
  std::int64_t interfered_pixels = 0;  // lit by the own and a second projector
  std::int64_t interfered_over_5mm = 0;  // valid interfered points off by more than 5 mm
  // Per estimate (RangeEstimate; format 1.1 bundles), over valid points on
  // lit, uninterfered surface: how many, their RMS error, how many off by
  // more than 5 mm.
  std::int64_t estimate_points[kRangeEstimateCount] = {};
  double estimate_rms_mm[kRangeEstimateCount] = {};
  std::int64_t estimate_over_5mm[kRangeEstimateCount] = {};
};

// Matches rangefinders by id; an id missing from the truth is an InputError.
std::vector<ViewError> CompareWithTruth(const RangeBundle& range, const std::vector<RangefinderTruth>& truth);

}  // namespace polescan
