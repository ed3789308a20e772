// Calibration files (format/calibration.md) from a calibration: the record
// rig/calibration.h writes (and reads back), filled from a RigCalibration and
// its range bundle; the JSON is the same bytes for the same inputs.
//
//   WriteFileAtomically("calibration/S1.json", CalibrationJson(c, range, provenance, nullptr).dump(2) + "\n");
//   const CalibrationFile f = ReadCalibration("calibration/S1.json");
//   const Rigid3d& world_from_camera = f.rangefinders[f.Find("P1-1")].world_from_camera;
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "polescan/bundle/range_bundle.h"
#include "polescan/calib/board_calibration.h"
#include "polescan/calib/colmap_model.h"
#include "polescan/calib/rig_calibration.h"
#include "polescan/geometry/camera_model.h"
#include "polescan/geometry/rigid3.h"
#include "polescan/rig/calibration.h"
#include "polescan/util/provenance.h"

namespace polescan {

// The whole record: poses, models, detection counts, residuals, Table 1
// before and after bundle adjustment, the solver summary, the pose errors
// when `truth` is given, provenance. No timings (they would break
// byte-identical re-runs): tools print those.
CalibrationRecord MakeCalibrationRecord(const RigCalibration& calibration, const RangeBundle& range,
                                        const Provenance& provenance, const std::vector<PoseError>* truth);
// CalibrationRecordJson of that record.
nlohmann::json CalibrationJson(const RigCalibration& calibration, const RangeBundle& range,
                               const Provenance& provenance, const std::vector<PoseError>* truth);

// The calibrated rig as a COLMAP model (colmap_model.h): one image per
// rangefinder at its adjusted pose, the target corners it kept as
// observations, and the corners as points with their known positions.
ColmapModel CalibrationColmapModel(const RigCalibration& calibration, const RangeBundle& range);

// Intrinsics from board captures (board_calibration.h), with the factory
// models of the rangefinder's bundle beside them for comparison
// (format/calibration.md, "Intrinsics file").
nlohmann::json IntrinsicsJson(const BoardProcamCalibration& calibration, const RangeImage& factory,
                              const std::vector<BoardView>& views, const Provenance& provenance);

}  // namespace polescan
