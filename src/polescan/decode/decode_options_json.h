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
  visit("min_contrast", options.min_contrast);
  visit("reject_saturated", options.reject_saturated);
  visit("bit_confidence", options.bit_confidence);
  visit("edge_min_step", options.edge_min_step);
  visit("window_px", options.window_px);
  visit("wide_window_px", options.wide_window_px);
  visit("max_residual_stripes", options.max_residual_stripes);
  visit("max_coarse_disagreement_stripes", options.max_coarse_disagreement_stripes);
  visit("interference_ratio", options.interference_ratio);
  visit("interference_margin_stripes", options.interference_margin_stripes);
  visit("interference_reference_max_run_stripes", options.interference_reference_max_run_stripes);
  visit("interference_coarse_ratio", options.interference_coarse_ratio);
  visit("interference_grow_ratio", options.interference_grow_ratio);
  // DecodeCapture sets it per view from the bundle's time slots.
  visit("foreign_projectors", options.foreign_projectors);
  visit("failed_neighbours", options.failed_neighbours);
  visit("interference_noise_sigmas", options.interference_noise_sigmas);
  visit("fallback", options.fallback);
  visit("fallback_window_px", options.fallback_window_px);
  visit("weak_edge_sigmas", options.weak_edge_sigmas);
  visit("noise_fit_floor_px", options.noise_fit_floor_px);
  visit("noise_fit_max_chi2", options.noise_fit_max_chi2);
  visit("noise_fit_max_sigma_stripes", options.noise_fit_max_sigma_stripes);
  visit("certain_bit_sigmas", options.certain_bit_sigmas);
  visit("systematic_fraction", options.systematic_fraction);
  visit("max_block_bits", options.max_block_bits);
  visit("stripe_average_px", options.stripe_average_px);
  visit("sub_stripe", options.sub_stripe);
}

template <class Visitor>
void VisitFields(Visitor& visit, DecodeOptions& options) {
  visit.Object("space_code", options.space_code);
  visit("scan_distance_mm", options.scan_distance_mm);
  visit("min_depth_mm", options.min_depth_mm);
  visit("max_depth_mm", options.max_depth_mm);
  visit("max_ray_gap_mm", options.max_ray_gap_mm);
  visit("foreign_code_tolerance_mm", options.foreign_code_tolerance_mm);
  visit("floating_fragment_max_px", options.floating_fragment_max_px);
  visit("floating_jump_mm", options.floating_jump_mm);
}

nlohmann::json ToJson(const SpaceCodeOptions& options);
void FromJson(const JsonField& json, SpaceCodeOptions* options);
nlohmann::json ToJson(const DecodeOptions& options);
void FromJson(const JsonField& json, DecodeOptions* options);

}  // namespace polescan
