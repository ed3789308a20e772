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

template <class Visitor>
void VisitFields(Visitor& visit, CornerDetectionOptions& options) {
  visit("max_window_px", options.max_window_px);
  visit("min_window_px", options.min_window_px);
  visit("window_margin_fraction", options.window_margin_fraction);
  visit("max_shift_px", options.max_shift_px);
  visit("max_disagreement_px", options.max_disagreement_px);
  visit("min_quadrant_contrast", options.min_quadrant_contrast);
  visit("max_view_angle_deg", options.max_view_angle_deg);
}

template <class Visitor>
void VisitFields(Visitor& visit, SurfacePointOptions& options) {
  visit("radius_px", options.radius_px);
  visit("min_points", options.min_points);
  visit("min_per_quadrant", options.min_per_quadrant);
  visit("max_rms_mm", options.max_rms_mm);
}

template <class Visitor>
void VisitFields(Visitor& visit, RobustFitOptions& options) {
  visit("inlier_mm", options.inlier_mm);
  visit("refine_sigmas", options.refine_sigmas);
  visit("min_inlier_mm", options.min_inlier_mm);
  visit("iterations", options.iterations);
  visit("seed", options.seed);
}

template <class Visitor>
void VisitFields(Visitor& visit, RigCalibrationOptions& options) {
  visit.Object("corners", options.corners);
  visit.Object("surface", options.surface);
  visit.Object("fit", options.fit);
  visit("min_corners", options.min_corners);
  visit("sigma_px", options.sigma_px);
  visit("sigma_point_mm", options.sigma_point_mm);
  visit("sigma_shared_mm", options.sigma_shared_mm);
  visit("sigma_surface_mm", options.sigma_surface_mm);
  visit("surface_stride_px", options.surface_stride_px);
  visit("surface_band_mm", options.surface_band_mm);
  visit("huber_sigmas", options.huber_sigmas);
  visit("max_residual_sigmas", options.max_residual_sigmas);
  visit("max_solves", options.max_solves);
  visit("bundle_adjust", options.bundle_adjust);
}

template <class Visitor>
void VisitFields(Visitor& visit, BoardCalibrationOptions& options) {
  visit("window_px", options.window_px);
  visit("min_window_pixels", options.min_window_pixels);
  visit("max_window_residual_px", options.max_window_residual_px);
  visit("estimate_k3", options.estimate_k3);
  visit("min_view_corners", options.min_view_corners);
}

nlohmann::json ToJson(const CornerDetectionOptions& options);
void FromJson(const JsonField& json, CornerDetectionOptions* options);
nlohmann::json ToJson(const SurfacePointOptions& options);
void FromJson(const JsonField& json, SurfacePointOptions* options);
nlohmann::json ToJson(const RobustFitOptions& options);
void FromJson(const JsonField& json, RobustFitOptions* options);
nlohmann::json ToJson(const RigCalibrationOptions& options);
void FromJson(const JsonField& json, RigCalibrationOptions* options);
nlohmann::json ToJson(const BoardCalibrationOptions& options);
void FromJson(const JsonField& json, BoardCalibrationOptions* options);

}  // namespace polescan
