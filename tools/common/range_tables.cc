#include "tools/common/range_tables.h"

#include <fmt/format.h>

namespace polescan::cli {

namespace {

// The reasons a pixel without a point can have, in the tables' column order.
constexpr RangeReason kInvalidReasons[] = {
    RangeReason::kLowContrast,      RangeReason::kSaturated,   RangeReason::kImpossibleCode,
    RangeReason::kFewEdges,         RangeReason::kFitInconsistent, RangeReason::kWeakBits,
    RangeReason::kFailedNeighbours, RangeReason::kInterfered,  RangeReason::kFloatingFragment,
    RangeReason::kSurfaceEdge,      RangeReason::kTriangulation, RangeReason::kForeignCode};
// Short column headings.
const char* Heading(RangeReason reason) {
  switch (reason) {
    case RangeReason::kLowContrast: return "low contrast";
    case RangeReason::kSaturated: return "saturated";
    case RangeReason::kImpossibleCode: return "impossible";
    case RangeReason::kFewEdges: return "few edges";
    case RangeReason::kFitInconsistent: return "inconsistent";
    case RangeReason::kWeakBits: return "weak bits";
    case RangeReason::kFailedNeighbours: return "failed nb";
    case RangeReason::kInterfered: return "interfered";
    case RangeReason::kFloatingFragment: return "floating";
    case RangeReason::kTriangulation: return "triangulation";
    case RangeReason::kForeignCode: return "foreign code";
    case RangeReason::kSurfaceEdge: return "surface edge";
    case RangeReason::kNone: break;
  }
  return "none";
}

std::string Percent(std::int64_t part, std::int64_t whole) {
  if (whole <= 0) return "no pixels";
  return fmt::format("{:.2f}%", 100.0 * double(part) / double(whole));
}

}  // namespace

std::string FormatEstimateAndReasonTables(const std::vector<NamedReasonTable>& rangefinders) {
  std::string out;
  bool any = false;
  for (const NamedReasonTable& r : rangefinders) any |= r.second.pixels > 0;
  if (!any) return "  (no estimate or reason maps: a format 1.0 range bundle)\n";
  out += "  valid points per estimate (sub-stripe: fine, wide and noise fits; whole stripes: stripe and block codes),\n"
         "  and why a point is not from the fine fit:\n";
  out += fmt::format("  {:<11} {:>9} {:>9} {:>8} {:>8} {:>8} {:>8}   {:>9} {:>12} {:>9}\n", "rangefinder", "valid", "fine",
                     "wide", "noise", "stripe", "block", "few edges", "inconsistent", "failed nb");
  for (const auto& [id, t] : rangefinders) {
    const std::int64_t valid = t.pixels - t.estimate[0];
    out += fmt::format("  {:<11} {:>9} {:>9} {:>8} {:>8} {:>8} {:>8}   {:>9} {:>12} {:>9}\n", id, valid,
                       t.estimate[int(RangeEstimate::kFineFit)], t.estimate[int(RangeEstimate::kWideFit)],
                       t.estimate[int(RangeEstimate::kNoiseFit)], t.estimate[int(RangeEstimate::kStripeCode)],
                       t.estimate[int(RangeEstimate::kBlockCode)], t.fell_back[int(RangeReason::kFewEdges)],
                       t.fell_back[int(RangeReason::kFitInconsistent)], t.fell_back[int(RangeReason::kFailedNeighbours)]);
  }
  out += "  pixels without a point, per reason:\n";
  out += fmt::format("  {:<11}", "rangefinder");
  for (const RangeReason reason : kInvalidReasons) out += fmt::format(" {:>13}", Heading(reason));
  out += "\n";
  for (const auto& [id, t] : rangefinders) {
    out += fmt::format("  {:<11}", id);
    for (const RangeReason reason : kInvalidReasons) out += fmt::format(" {:>13}", t.reason[int(reason)]);
    out += "\n";
  }
  return out;
}

std::string FormatRegionTable(const RangeReasonTable& all) {
  if (all.pixels == 0) return "";
  std::string out = "  per region of the image (every rangefinder; share of the region's pixels):\n";
  out += fmt::format("  {:<13} {:>9}", "region", "valid");
  for (const RangeReason reason : kInvalidReasons) out += fmt::format(" {:>13}", Heading(reason));
  out += "\n";
  for (int r = 0; r < RangeReasonTable::kRegions; ++r) {
    out += fmt::format("  {:<13} {:>9}", RangeReasonTable::kRegionNames[r], Percent(all.region_valid[r], all.region_pixels[r]));
    for (const RangeReason reason : kInvalidReasons) {
      out += fmt::format(" {:>13}", Percent(all.region_reason[r][int(reason)], all.region_pixels[r]));
    }
    out += "\n";
  }
  return out;
}

nlohmann::json ReasonTableJson(const RangeReasonTable& t) {
  nlohmann::json estimates = nlohmann::json::object(), fell_back = nlohmann::json::object(),
                 reasons = nlohmann::json::object(), regions = nlohmann::json::array();
  for (int e = 1; e < kRangeEstimateCount; ++e) estimates[NameOf(RangeEstimate(e))] = t.estimate[e];
  for (const RangeReason reason : {RangeReason::kFewEdges, RangeReason::kFitInconsistent, RangeReason::kFailedNeighbours}) {
    fell_back[NameOf(reason)] = t.fell_back[int(reason)];
  }
  for (const RangeReason reason : kInvalidReasons) reasons[NameOf(reason)] = t.reason[int(reason)];
  for (int r = 0; r < RangeReasonTable::kRegions; ++r) {
    nlohmann::json region = {{"region", RangeReasonTable::kRegionNames[r]},
                             {"pixels", t.region_pixels[r]},
                             {"valid", t.region_valid[r]}};
    for (const RangeReason reason : kInvalidReasons) region["reasons"][NameOf(reason)] = t.region_reason[r][int(reason)];
    regions.push_back(region);
  }
  return {{"pixels", t.pixels}, {"valid_by_estimate", estimates}, {"fell_back_because", fell_back},
          {"invalid_by_reason", reasons}, {"regions", regions}};
}

}  // namespace polescan::cli
