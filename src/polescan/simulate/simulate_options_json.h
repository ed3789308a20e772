// The simulator's options (capture, rendering, sway, rig error, subjects,
// placement of a user's mesh, planning) to and from JSON
// (util/options_json.h), every field under its own name, nested structs as
// objects. polescan-acquire and polescan-plan record them as their provenance.
#pragma once

#include <nlohmann/json.hpp>

#include "polescan/bundle/bundle_options_json.h"
#include "polescan/geometry/geometry_json.h"
#include "polescan/simulate/acquire.h"
#include "polescan/simulate/placement.h"
#include "polescan/simulate/plan.h"
#include "polescan/simulate/render.h"
#include "polescan/simulate/subject.h"
#include "polescan/simulate/sway.h"
#include "polescan/util/json.h"
#include "polescan/util/options_json.h"

namespace polescan {

POLESCAN_OPTIONS_FIELDS(SensorOptions, full_well_e, read_noise_e, black_level_fraction, shot_noise, read_noise)

POLESCAN_OPTIONS_FIELDS(LightOptions, pattern_white_level, ambient_level, texture_level, vignetting)

POLESCAN_OPTIONS_FIELDS(BlurOptions, slit_blur_px, projector_blur_px, camera_psf_px, aperture_mm, subsurface_mm,
                        subsurface_fraction, glare_fraction, glare_sigma_fraction)

POLESCAN_OPTIONS_OBJECTS_FIELDS(RenderOptions, (sensor, light, blur), noise)

POLESCAN_OPTIONS_FIELDS(SwayOptions, ap_rms_mm, ml_rms_mm, yaw_rms_deg, correlation_time_s, pivot_height_mm, scale,
                        within_slot)

POLESCAN_OPTIONS_FIELDS(RigErrorOptions, pole_position_mm, pole_heading_deg, mount_angle_deg, mount_position_mm, scale)

POLESCAN_OPTIONS_OBJECTS_FIELDS(AcquireOptions, (render, sway, rig_error, writer), seed, subject_id, session_id,
                                created_utc)

POLESCAN_OPTIONS_FIELDS(PlanOptions, sample_spacing_mm, max_view_angle_deg, max_incidence_deg, conflict_area_mm2,
                        floor_contact_mm, plan_slots)

POLESCAN_OPTIONS_FIELDS(MeshPlacementOptions, units, up, front)

POLESCAN_OPTIONS_FIELDS(SkinOptions, rgb, laser, variation, hair_reflectance, subsurface, seed)

POLESCAN_OPTIONS_FIELDS(CylinderTargetOptions, diameter_mm, height_mm, columns, rows, facets, position_mm, rotation_deg)

POLESCAN_OPTIONS_FIELDS(BoardTargetOptions, columns, rows, square_mm, world_from_board)

POLESCAN_DECLARE_OPTIONS_JSON(SensorOptions)
POLESCAN_DECLARE_OPTIONS_JSON(LightOptions)
POLESCAN_DECLARE_OPTIONS_JSON(BlurOptions)
POLESCAN_DECLARE_OPTIONS_JSON(RenderOptions)
POLESCAN_DECLARE_OPTIONS_JSON(SwayOptions)
POLESCAN_DECLARE_OPTIONS_JSON(RigErrorOptions)
POLESCAN_DECLARE_OPTIONS_JSON(AcquireOptions)
POLESCAN_DECLARE_OPTIONS_JSON(PlanOptions)
POLESCAN_DECLARE_OPTIONS_JSON(MeshPlacementOptions)
POLESCAN_DECLARE_OPTIONS_JSON(SkinOptions)
POLESCAN_DECLARE_OPTIONS_JSON(CylinderTargetOptions)
POLESCAN_DECLARE_OPTIONS_JSON(BoardTargetOptions)

}  // namespace polescan
