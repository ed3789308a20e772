// FuseOptions, SlotAlignmentOptions and CloudTruthOptions to and from JSON
// (util/options_json.h), every field under its own name. polescan-fuse
// records ToJson(options) as its provenance.
#pragma once

#include <nlohmann/json.hpp>

#include "polescan/fuse/cloud_truth.h"
#include "polescan/fuse/fuse.h"
#include "polescan/fuse/sway.h"
#include "polescan/util/json.h"
#include "polescan/util/options_json.h"

namespace polescan {

template <class Visitor>
void VisitFields(Visitor& visit, FuseOptions& options) {
  visit("normal_window_px", options.normal_window_px);
  visit("min_neighbours", options.min_neighbours);
  visit("max_step_mm", options.max_step_mm);
  visit("max_incidence_deg", options.max_incidence_deg);
  visit("merge_cell_mm", options.merge_cell_mm);
  visit("contrast_full", options.contrast_full);
  visit("distance_full_mm", options.distance_full_mm);
  visit("align_slots", options.align_slots);
  visit("free_space_margin_mm", options.free_space_margin_mm);
  visit("fragment_max_px", options.fragment_max_px);
  visit("fragment_max_fraction", options.fragment_max_fraction);
  visit("fragment_support_mm", options.fragment_support_mm);
  visit("fragment_min_support", options.fragment_min_support);
  visit("merge_overlaps", options.merge_overlaps);
}

template <class Visitor>
void VisitFields(Visitor& visit, SlotAlignmentOptions& options) {
  visit("rounds", options.rounds);
  visit("iterations", options.iterations);
  visit("max_distance_mm", options.max_distance_mm);
  visit("max_normal_angle_deg", options.max_normal_angle_deg);
  visit("sample_stride", options.sample_stride);
  visit("max_samples", options.max_samples);
  visit("min_pairs", options.min_pairs);
  visit("reference_slot", options.reference_slot);
}

template <class Visitor>
void VisitFields(Visitor& visit, CloudTruthOptions& options) {
  visit("coverage_mm", options.coverage_mm);
  visit("sample_area_mm2", options.sample_area_mm2);
  visit("max_distance_mm", options.max_distance_mm);
  visit("seam_radius_mm", options.seam_radius_mm);
}

nlohmann::json ToJson(const FuseOptions& options);
void FromJson(const JsonField& json, FuseOptions* options);
nlohmann::json ToJson(const SlotAlignmentOptions& options);
void FromJson(const JsonField& json, SlotAlignmentOptions* options);
nlohmann::json ToJson(const CloudTruthOptions& options);
void FromJson(const JsonField& json, CloudTruthOptions* options);

}  // namespace polescan
