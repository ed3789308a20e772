// MarchingOptions to and from JSON (util/options_json.h), every field under
// its own name: the tools that march a surface record them in provenance.
#pragma once

#include <nlohmann/json.hpp>

#include "polescan/mesh/marching_tetrahedra.h"
#include "polescan/util/json.h"
#include "polescan/util/options_json.h"

namespace polescan {

POLESCAN_OPTIONS_FIELDS(MarchingOptions, spacing_mm, coarse_levels, lipschitz, min_edge_fraction)

POLESCAN_DECLARE_OPTIONS_JSON(MarchingOptions)

}  // namespace polescan
