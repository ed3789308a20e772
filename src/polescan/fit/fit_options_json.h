// FitOptions to and from JSON (util/options_json.h), every field under its
// own name: polescan-fit-model records ToJson(options) as its provenance.
#pragma once

#include <nlohmann/json.hpp>

#include "polescan/fit/fit_model.h"
#include "polescan/util/json.h"
#include "polescan/util/options_json.h"

namespace polescan {

POLESCAN_OPTIONS_FIELDS(FitOptions, scan_samples, stature_passes, stature_iterations, shape_iterations, shape_start_mm,
                        shape_end_mm, shape_smoothness, shape_alike, stiffness, rounds_per_stiffness, max_distance_mm,
                        max_normal_angle_deg, support_mm, rim_mm)

POLESCAN_DECLARE_OPTIONS_JSON(FitOptions)

}  // namespace polescan
