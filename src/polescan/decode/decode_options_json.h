// DecodeOptions and SpaceCodeOptions to and from JSON (util/options_json.h):
// every field, under the field's own name, SpaceCodeOptions nested as
// "space_code". polescan-decode records ToJson(options) as its provenance.
#pragma once

#include <nlohmann/json.hpp>

#include "polescan/decode/decode_capture.h"
#include "polescan/decode/space_code.h"
#include "polescan/util/json.h"
#include "polescan/util/options_json.h"

namespace polescan {

template <class Visitor>
void VisitFields(Visitor& visit, SpaceCodeOptions& options) {
  POLESCAN_VISIT_FIELDS(min_contrast, reject_saturated, bit_confidence, edge_min_step, window_px, wide_window_px,
                        max_residual_stripes, max_coarse_disagreement_stripes, interference_ratio,
                        interference_margin_stripes, interference_reference_max_run_stripes, interference_coarse_ratio,
                        interference_grow_ratio);
  // DecodeCapture sets it per view from the bundle's time slots.
  POLESCAN_VISIT_FIELDS(foreign_projectors, failed_neighbours, interference_noise_sigmas, fallback, fallback_window_px,
                        weak_edge_sigmas, noise_fit_floor_px, noise_fit_max_chi2, noise_fit_max_sigma_stripes,
                        certain_bit_sigmas, systematic_fraction, max_block_bits, stripe_average_px, sub_stripe);
}

POLESCAN_OPTIONS_OBJECTS_FIELDS(DecodeOptions, (space_code), scan_distance_mm, min_depth_mm, max_depth_mm,
                                max_ray_gap_mm, foreign_code_tolerance_mm, floating_fragment_max_px, floating_jump_mm)

POLESCAN_DECLARE_OPTIONS_JSON(SpaceCodeOptions)
POLESCAN_DECLARE_OPTIONS_JSON(DecodeOptions)

}  // namespace polescan
