// GenerateBodyOptions to and from JSON
// (util/options_json.h), every field under its own name. polescan-body
// records ToJson(options) as its provenance.
#pragma once

#include <nlohmann/json.hpp>

#include "polescan/body/body_generator.h"
#include "polescan/util/json.h"
#include "polescan/util/options_json.h"

namespace polescan {

template <class Visitor>
void VisitFields(Visitor& visit, GenerateBodyOptions& options) {
  visit("grid_mm", options.grid_mm);
  visit("tolerance_mm", options.tolerance_mm);
  visit("max_iterations", options.max_iterations);
  visit("collapse_fraction", options.collapse_fraction);
}

nlohmann::json ToJson(const GenerateBodyOptions& options);
void FromJson(const JsonField& json, GenerateBodyOptions* options);

}  // namespace polescan
