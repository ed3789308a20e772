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

POLESCAN_OPTIONS_FIELDS(FuseOptions, normal_window_px, min_neighbours, max_step_mm, max_incidence_deg, merge_cell_mm,
                        contrast_full, distance_full_mm, align_slots, free_space_margin_mm, fragment_max_px,
                        fragment_max_fraction, fragment_support_mm, fragment_min_support, merge_overlaps)

POLESCAN_OPTIONS_FIELDS(SlotAlignmentOptions, rounds, iterations, max_distance_mm, max_normal_angle_deg, sample_stride,
                        max_samples, min_pairs, reference_slot)

POLESCAN_OPTIONS_FIELDS(CloudTruthOptions, coverage_mm, sample_area_mm2, max_distance_mm, seam_radius_mm)

POLESCAN_DECLARE_OPTIONS_JSON(FuseOptions)
POLESCAN_DECLARE_OPTIONS_JSON(SlotAlignmentOptions)
POLESCAN_DECLARE_OPTIONS_JSON(CloudTruthOptions)

}  // namespace polescan
