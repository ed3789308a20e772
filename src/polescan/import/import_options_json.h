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

POLESCAN_OPTIONS_FIELDS(CalibrationKeys, camera_matrix, camera_distortion, projector_matrix, projector_distortion,
                        rotation, translation)

POLESCAN_OPTIONS_OBJECTS_FIELDS(ProcamCalibrationOptions, (keys), translation_unit, rt_direction)

template <class Visitor>
void VisitFields(Visitor& visit, ImportOptions& options) {
  POLESCAN_VISIT_FIELDS(image_dir, sequence_path, calibration_path, out_path, pattern, subject_id, session_id, rig_id,
                        created_utc);
  visit.Enum("kind", options.kind,
             {{CaptureKind::kSubject, "subject"}, {CaptureKind::kCalibrationTarget, "calibration-target"}});
  POLESCAN_VISIT_FIELDS(pole_id, rangefinder_id, nominal_world_from_camera, frame_period_s, exposure_s);
  visit.Enum("color", options.color, {{ColorToGrey::kLuma, "luma"}, {ColorToGrey::kRefuse, "refuse"}});
  POLESCAN_VISIT_FIELDS(bit_depth, texture);
  visit.Object("calibration", options.calibration);
  visit.Object("writer", options.writer);
}

POLESCAN_DECLARE_OPTIONS_JSON(CalibrationKeys)
POLESCAN_DECLARE_OPTIONS_JSON(ProcamCalibrationOptions)
POLESCAN_DECLARE_OPTIONS_JSON(ImportOptions)

}  // namespace polescan
