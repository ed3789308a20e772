// ImportOptions, ProcamCalibrationOptions and CalibrationKeys to and from
// JSON (util/options_json.h), every field under its own name, nested structs
// as objects, enums by name. polescan-import records ToJson(options) as its
// provenance.
#pragma once

#include <nlohmann/json.hpp>

#include "polescan/bundle/bundle_options_json.h"
#include "polescan/geometry/geometry_json.h"
#include "polescan/import/image_folder.h"
#include "polescan/import/import.h"
#include "polescan/import/procam_calibration.h"
#include "polescan/util/json.h"
#include "polescan/util/options_json.h"

namespace polescan {

template <class Visitor>
void VisitFields(Visitor& visit, CalibrationKeys& keys) {
  visit("camera_matrix", keys.camera_matrix);
  visit("camera_distortion", keys.camera_distortion);
  visit("projector_matrix", keys.projector_matrix);
  visit("projector_distortion", keys.projector_distortion);
  visit("rotation", keys.rotation);
  visit("translation", keys.translation);
}

template <class Visitor>
void VisitFields(Visitor& visit, ProcamCalibrationOptions& options) {
  visit.Object("keys", options.keys);
  visit("translation_unit", options.translation_unit);
  visit("rt_direction", options.rt_direction);
}

template <class Visitor>
void VisitFields(Visitor& visit, ImportOptions& options) {
  visit("image_dir", options.image_dir);
  visit("sequence_path", options.sequence_path);
  visit("calibration_path", options.calibration_path);
  visit("out_path", options.out_path);
  visit("pattern", options.pattern);
  visit("subject_id", options.subject_id);
  visit("session_id", options.session_id);
  visit("rig_id", options.rig_id);
  visit("created_utc", options.created_utc);
  visit.Enum("kind", options.kind,
             {{CaptureKind::kSubject, "subject"}, {CaptureKind::kCalibrationTarget, "calibration-target"}});
  visit("pole_id", options.pole_id);
  visit("rangefinder_id", options.rangefinder_id);
  visit("nominal_world_from_camera", options.nominal_world_from_camera);
  visit("frame_period_s", options.frame_period_s);
  visit("exposure_s", options.exposure_s);
  visit.Enum("color", options.color, {{ColorToGrey::kLuma, "luma"}, {ColorToGrey::kRefuse, "refuse"}});
  visit("bit_depth", options.bit_depth);
  visit("texture", options.texture);
  visit.Object("calibration", options.calibration);
  visit.Object("writer", options.writer);
}

nlohmann::json ToJson(const CalibrationKeys& keys);
void FromJson(const JsonField& json, CalibrationKeys* keys);
nlohmann::json ToJson(const ProcamCalibrationOptions& options);
void FromJson(const JsonField& json, ProcamCalibrationOptions* options);
nlohmann::json ToJson(const ImportOptions& options);
void FromJson(const JsonField& json, ImportOptions* options);

}  // namespace polescan
