// The calibration stage's options to and from JSON (util/options_json.h),
// every field under its own name, nested structs as objects.
// polescan-calibrate records ToJson(options) as its provenance.
#pragma once

#include <nlohmann/json.hpp>

#include "polescan/calib/board_calibration.h"
#include "polescan/calib/rig_calibration.h"
#include "polescan/calib/rigid_fit.h"
#include "polescan/calib/surface_point.h"
#include "polescan/calib/target_corners.h"
#include "polescan/util/json.h"
#include "polescan/util/options_json.h"

namespace polescan {

POLESCAN_OPTIONS_FIELDS(CornerDetectionOptions, max_window_px, min_window_px, window_margin_fraction, max_shift_px,
                        max_disagreement_px, min_quadrant_contrast, max_view_angle_deg)

POLESCAN_OPTIONS_FIELDS(SurfacePointOptions, radius_px, min_points, min_per_quadrant, max_rms_mm)

POLESCAN_OPTIONS_FIELDS(RobustFitOptions, inlier_mm, refine_sigmas, min_inlier_mm, iterations, seed)

POLESCAN_OPTIONS_OBJECTS_FIELDS(RigCalibrationOptions, (corners, surface, fit), min_corners, sigma_px, sigma_point_mm,
                                sigma_shared_mm, sigma_surface_mm, surface_stride_px, surface_band_mm, huber_sigmas,
                                max_residual_sigmas, max_solves, bundle_adjust)

POLESCAN_OPTIONS_FIELDS(BoardCalibrationOptions, window_px, min_window_pixels, max_window_residual_px, estimate_k3,
                        min_view_corners)

POLESCAN_DECLARE_OPTIONS_JSON(CornerDetectionOptions)
POLESCAN_DECLARE_OPTIONS_JSON(SurfacePointOptions)
POLESCAN_DECLARE_OPTIONS_JSON(RobustFitOptions)
POLESCAN_DECLARE_OPTIONS_JSON(RigCalibrationOptions)
POLESCAN_DECLARE_OPTIONS_JSON(BoardCalibrationOptions)

}  // namespace polescan
