// Calibration files (format/calibration.md), the one place that writes and
// reads them. The writer takes the whole record polescan-calibrate fills
// (calib/calibration_file.h builds it from a RigCalibration); the reader
// gives what the stages after calibration need: where every rangefinder
// stands (world_from_camera, in the calibration target's frame) and its
// models. polescan-fuse reads them through this, not through calib/.
//
//   WriteFileAtomically("calibration/S1.json", CalibrationRecordJson(record).dump(2) + "\n");
//   const CalibrationFile f = ReadCalibration("calibration/S1.json");
//   const Rigid3d& world_from_camera = f.rangefinders[f.Find("P1-1")].world_from_camera;
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "polescan/geometry/camera_model.h"
#include "polescan/geometry/rigid3.h"
#include "polescan/util/provenance.h"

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

// ---- the whole file, as polescan-calibrate writes it ----

// Table 1 of the paper: how far apart two rangefinders put the same corners.
struct DisagreementRow {
  std::string a, b;   // rangefinder ids ("" for the total row)
  int points = 0;     // corners measured by both
  double mean_mm = 0, sd_mm = 0, max_mm = 0;
};

struct DisagreementTable {
  DisagreementRow total;
  std::vector<DisagreementRow> pairs;
};

struct SolverReport {
  bool run = false;
  int solves = 0;
  int iterations = 0;
  int residual_blocks = 0;
  int dropped_observations = 0;
  double initial_cost = 0, final_cost = 0;
  std::string termination;  // Ceres's, of the last solve
};

// A pose against the simulation's truth.
struct PoseError {
  std::string id;
  double least_squares_deg = 0, least_squares_mm = 0;   // rotation angle and camera-centre distance
  double bundle_adjusted_deg = 0, bundle_adjusted_mm = 0;
};

// One target corner as a rangefinder saw it.
struct CalibrationCornerRecord {
  int id = -1;
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();
  int markers = 0;           // detected markers that predicted it (0: predicted by the pose)
  bool used = false;         // 3D term kept by the bundle adjustment
  bool reprojected = false;  // image term kept by the bundle adjustment
  bool measured = false;     // in_camera_mm holds its range-image point (written only then)
  Eigen::Vector3d in_camera_mm = Eigen::Vector3d::Zero();
};

// Detection counts of one rangefinder (rig_calibration.h says what each counts).
struct CalibrationDetectionRecord {
  int markers_found = 0, markers_rejected = 0, corners_from_markers = 0, corners_detected = 0;
  int corners_rejected_pattern = 0, corners_rejected_disagreement = 0, corners_rejected_identity = 0;
  int corners_measured = 0, corners_inlier = 0, corners_used = 0, surface_points = 0;
};

struct CalibrationResidualsRecord {
  double least_squares_rms_mm = 0, reprojection_rms_px = 0, point_rms_mm = 0, surface_rms_mm = 0;
};

struct CalibrationRangefinderRecord {
  std::string id;
  Rigid3d world_from_camera, least_squares_world_from_camera, nominal_world_from_camera;
  CameraModel camera;
  ProjectorModel projector;
  Rigid3d camera_from_projector;
  CalibrationDetectionRecord detection;
  CalibrationResidualsRecord residuals;
  std::vector<CalibrationCornerRecord> corners;
};

// The cylinder target and its chart.
struct CalibrationTargetRecord {
  std::string target_id;
  double diameter_mm = 0, height_mm = 0;
  std::string dictionary;
  int columns = 0, rows = 0;
  double marker_fraction = 0;
};

struct CalibrationRecord {
  std::string rig_id, session_id, source_range, source_range_sha256;
  CalibrationTargetRecord target;
  std::vector<CalibrationRangefinderRecord> rangefinders;
  DisagreementTable least_squares_table, bundle_adjusted_table;
  SolverReport solver;
  Provenance provenance;
  bool has_pose_errors = false;  // pose_errors written (simulations with truth)
  std::vector<PoseError> pose_errors;
};

// The file's JSON: no timings, so the same inputs give the same bytes.
nlohmann::json CalibrationRecordJson(const CalibrationRecord& record);

// ---- reading ----

// Reads and checks a calibration file: InputError "<file>: <field>: <problem>".
CalibrationFile ReadCalibration(const std::string& path);

// A lens model as calibration files hold it: width, height, K (3 x 3 rows), distortion (k1 k2 p1 p2 k3).
nlohmann::json CameraModelJson(const CameraModel& camera);
CameraModel CameraModelFromJson(const JsonField& field);
// A 4 x 4 row-major rigid transform field.
Rigid3d RigidFromJson(const JsonField& field);

}  // namespace polescan
