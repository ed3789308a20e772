// The tables of a range image's estimates and reasons that polescan-decode
// and polescan-inspect print: valid points per estimate, pixels without a
// point per reason, and both per region of the image (a 3 x 3 grid), as
// text and as JSON.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "polescan/bundle/range_bundle.h"

namespace polescan::cli {

using NamedReasonTable = std::pair<std::string, RangeReasonTable>;

// Per rangefinder: valid points per estimate and, for those not from the
// fine fit, why they fell back; then pixels without a point per reason.
std::string FormatEstimateAndReasonTables(const std::vector<NamedReasonTable>& rangefinders);
// Per region of the image (every rangefinder's together): valid pixels and
// each reason as a share of the region's pixels.
std::string FormatRegionTable(const RangeReasonTable& all);
nlohmann::json ReasonTableJson(const RangeReasonTable& table);

}  // namespace polescan::cli
