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

template <class Visitor>
void VisitFields(Visitor& visit, SensorOptions& options) {
  visit("full_well_e", options.full_well_e);
  visit("read_noise_e", options.read_noise_e);
  visit("black_level_fraction", options.black_level_fraction);
  visit("shot_noise", options.shot_noise);
  visit("read_noise", options.read_noise);
}

template <class Visitor>
void VisitFields(Visitor& visit, LightOptions& options) {
  visit("pattern_white_level", options.pattern_white_level);
  visit("ambient_level", options.ambient_level);
  visit("texture_level", options.texture_level);
  visit("vignetting", options.vignetting);
}

template <class Visitor>
void VisitFields(Visitor& visit, BlurOptions& options) {
  visit("slit_blur_px", options.slit_blur_px);
  visit("projector_blur_px", options.projector_blur_px);
  visit("camera_psf_px", options.camera_psf_px);
  visit("aperture_mm", options.aperture_mm);
  visit("subsurface_mm", options.subsurface_mm);
  visit("subsurface_fraction", options.subsurface_fraction);
  visit("glare_fraction", options.glare_fraction);
  visit("glare_sigma_fraction", options.glare_sigma_fraction);
}

template <class Visitor>
void VisitFields(Visitor& visit, RenderOptions& options) {
  visit.Object("sensor", options.sensor);
  visit.Object("light", options.light);
  visit.Object("blur", options.blur);
  visit("noise", options.noise);
}

template <class Visitor>
void VisitFields(Visitor& visit, SwayOptions& options) {
  visit("ap_rms_mm", options.ap_rms_mm);
  visit("ml_rms_mm", options.ml_rms_mm);
  visit("yaw_rms_deg", options.yaw_rms_deg);
  visit("correlation_time_s", options.correlation_time_s);
  visit("pivot_height_mm", options.pivot_height_mm);
  visit("scale", options.scale);
  visit("within_slot", options.within_slot);
}

template <class Visitor>
void VisitFields(Visitor& visit, RigErrorOptions& options) {
  visit("pole_position_mm", options.pole_position_mm);
  visit("pole_heading_deg", options.pole_heading_deg);
  visit("mount_angle_deg", options.mount_angle_deg);
  visit("mount_position_mm", options.mount_position_mm);
  visit("scale", options.scale);
}

template <class Visitor>
void VisitFields(Visitor& visit, AcquireOptions& options) {
  visit.Object("render", options.render);
  visit.Object("sway", options.sway);
  visit.Object("rig_error", options.rig_error);
  visit.Object("writer", options.writer);
  visit("seed", options.seed);
  visit("subject_id", options.subject_id);
  visit("session_id", options.session_id);
  visit("created_utc", options.created_utc);
}

template <class Visitor>
void VisitFields(Visitor& visit, PlanOptions& options) {
  visit("sample_spacing_mm", options.sample_spacing_mm);
  visit("max_view_angle_deg", options.max_view_angle_deg);
  visit("max_incidence_deg", options.max_incidence_deg);
  visit("conflict_area_mm2", options.conflict_area_mm2);
  visit("floor_contact_mm", options.floor_contact_mm);
  visit("plan_slots", options.plan_slots);
}

template <class Visitor>
void VisitFields(Visitor& visit, MeshPlacementOptions& options) {
  visit("units", options.units);
  visit("up", options.up);
  visit("front", options.front);
}

template <class Visitor>
void VisitFields(Visitor& visit, SkinOptions& options) {
  visit("rgb", options.rgb);
  visit("laser", options.laser);
  visit("variation", options.variation);
  visit("hair_reflectance", options.hair_reflectance);
  visit("subsurface", options.subsurface);
  visit("seed", options.seed);
}

template <class Visitor>
void VisitFields(Visitor& visit, CylinderTargetOptions& options) {
  visit("diameter_mm", options.diameter_mm);
  visit("height_mm", options.height_mm);
  visit("columns", options.columns);
  visit("rows", options.rows);
  visit("facets", options.facets);
  visit("position_mm", options.position_mm);
  visit("rotation_deg", options.rotation_deg);
}

template <class Visitor>
void VisitFields(Visitor& visit, BoardTargetOptions& options) {
  visit("columns", options.columns);
  visit("rows", options.rows);
  visit("square_mm", options.square_mm);
  visit("world_from_board", options.world_from_board);
}

nlohmann::json ToJson(const SensorOptions& options);
void FromJson(const JsonField& json, SensorOptions* options);
nlohmann::json ToJson(const LightOptions& options);
void FromJson(const JsonField& json, LightOptions* options);
nlohmann::json ToJson(const BlurOptions& options);
void FromJson(const JsonField& json, BlurOptions* options);
nlohmann::json ToJson(const RenderOptions& options);
void FromJson(const JsonField& json, RenderOptions* options);
nlohmann::json ToJson(const SwayOptions& options);
void FromJson(const JsonField& json, SwayOptions* options);
nlohmann::json ToJson(const RigErrorOptions& options);
void FromJson(const JsonField& json, RigErrorOptions* options);
nlohmann::json ToJson(const AcquireOptions& options);
void FromJson(const JsonField& json, AcquireOptions* options);
nlohmann::json ToJson(const PlanOptions& options);
void FromJson(const JsonField& json, PlanOptions* options);
nlohmann::json ToJson(const MeshPlacementOptions& options);
void FromJson(const JsonField& json, MeshPlacementOptions* options);
nlohmann::json ToJson(const SkinOptions& options);
void FromJson(const JsonField& json, SkinOptions* options);
nlohmann::json ToJson(const CylinderTargetOptions& options);
void FromJson(const JsonField& json, CylinderTargetOptions* options);
nlohmann::json ToJson(const BoardTargetOptions& options);
void FromJson(const JsonField& json, BoardTargetOptions* options);

}  // namespace polescan
