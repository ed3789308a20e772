// MarchingOptions to and from JSON (util/options_json.h), every field under
// its own name: the tools that march a surface record them in provenance.
#pragma once

#include <nlohmann/json.hpp>

#include "polescan/mesh/marching_tetrahedra.h"
#include "polescan/util/json.h"
#include "polescan/util/options_json.h"

namespace polescan {

template <class Visitor>
void VisitFields(Visitor& visit, MarchingOptions& options) {
  visit("spacing_mm", options.spacing_mm);
  visit("coarse_levels", options.coarse_levels);
  visit("lipschitz", options.lipschitz);
  visit("min_edge_fraction", options.min_edge_fraction);
}

nlohmann::json ToJson(const MarchingOptions& options);
void FromJson(const JsonField& json, MarchingOptions* options);

}  // namespace polescan
