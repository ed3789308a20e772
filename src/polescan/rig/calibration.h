// Calibration files (format/calibration.md) as the stages after calibration
// read them: where every rangefinder stands (world_from_camera, in the
// calibration target's frame) and its models. polescan-calibrate (calib/)
// writes them; polescan-fuse reads them through this, not through calib/.
//
//   const CalibrationFile f = ReadCalibration("calibration/S1.json");
//   const Rigid3d& world_from_camera = f.rangefinders[f.Find("P1-1")].world_from_camera;
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "polescan/geometry/camera_model.h"
#include "polescan/geometry/rigid3.h"

namespace polescan {

class JsonField;

constexpr const char* kCalibrationFormatName = "polescan-calibration";
constexpr const char* kCalibrationFormatVersion = "1.0.0";

struct CalibratedRangefinder {
  std::string id;
  Rigid3d world_from_camera;
  CameraModel camera;
  ProjectorModel projector;
  Rigid3d camera_from_projector;
};

struct CalibrationFile {
  std::string rig_id, session_id, target_id;
  std::vector<CalibratedRangefinder> rangefinders;
  int Find(const std::string& id) const;  // index or -1
};

// Reads and checks a calibration file: InputError "<file>: <field>: <problem>".
CalibrationFile ReadCalibration(const std::string& path);

// A lens model as calibration files hold it: width, height, K (3 x 3 rows), distortion (k1 k2 p1 p2 k3).
nlohmann::json CameraModelJson(const CameraModel& camera);
CameraModel CameraModelFromJson(const JsonField& field);
// A 4 x 4 row-major rigid transform field.
Rigid3d RigidFromJson(const JsonField& field);

}  // namespace polescan
