// SurfaceOptions (Poisson) and AccuracyOptions to and from JSON
// (util/options_json.h), every field under its own name.
// polescan-poisson-mesh records ToJson(options) as its provenance.
#pragma once

#include <nlohmann/json.hpp>

#include "polescan/surface/mesh_accuracy.h"
#include "polescan/surface/poisson.h"
#include "polescan/util/json.h"
#include "polescan/util/options_json.h"

namespace polescan {

POLESCAN_OPTIONS_FIELDS(SurfaceOptions, depth, scale, point_weight, band_cells, max_iterations, tolerance,
                        far_distance_mm, collapse_fraction, project_vertices, cut_at_floor, floor_z_mm)

POLESCAN_OPTIONS_FIELDS(AccuracyOptions, captured_mm, truth_samples, max_distance_mm, seed)

POLESCAN_DECLARE_OPTIONS_JSON(SurfaceOptions)
POLESCAN_DECLARE_OPTIONS_JSON(AccuracyOptions)

}  // namespace polescan
