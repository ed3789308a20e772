// GenerateBodyOptions to and from JSON
// (util/options_json.h), every field under its own name. polescan-body
// records ToJson(options) as its provenance.
#pragma once

#include <nlohmann/json.hpp>

#include "polescan/body/body_generator.h"
#include "polescan/util/json.h"
#include "polescan/util/options_json.h"

namespace polescan {

POLESCAN_OPTIONS_FIELDS(GenerateBodyOptions, grid_mm, tolerance_mm, max_iterations, collapse_fraction)

POLESCAN_DECLARE_OPTIONS_JSON(GenerateBodyOptions)

}  // namespace polescan
