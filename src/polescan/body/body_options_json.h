// GenerateBodyOptions and MarchingOptions to and from JSON
// (util/options_json.h), every field under its own name. polescan-body
// records ToJson(options) as its provenance.
#pragma once

#include <nlohmann/json.hpp>

#include "polescan/body/body_generator.h"
#include "polescan/body/marching_tetrahedra.h"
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

template <class Visitor>
void VisitFields(Visitor& visit, MarchingOptions& options) {
  visit("spacing_mm", options.spacing_mm);
  visit("coarse_levels", options.coarse_levels);
  visit("lipschitz", options.lipschitz);
  visit("min_edge_fraction", options.min_edge_fraction);
}

nlohmann::json ToJson(const GenerateBodyOptions& options);
void FromJson(const JsonField& json, GenerateBodyOptions* options);
nlohmann::json ToJson(const MarchingOptions& options);
void FromJson(const JsonField& json, MarchingOptions* options);

}  // namespace polescan
