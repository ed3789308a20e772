// A camera + projector calibration from an OpenCV FileStorage file (XML, YAML
// or JSON, read with cv::FileStorage), as written by common procam
// calibration tools (kamino410/procam-calibration, cv::stereoCalibrate with
// the camera first). The file holds the camera's intrinsics and distortion,
// the projector's, and R, T between them. Every rule: format/import.md.
//
//   ProcamCalibration c = LoadProcamCalibration("calibration_result.xml", {});
//   c.camera_from_projector   // the bundle's projector/camera_from_projector, mm
#pragma once

#include <string>

#include "polescan/geometry/camera_model.h"
#include "polescan/geometry/rigid3.h"

namespace polescan {

// The names of the file's entries.
struct CalibrationKeys {
  std::string camera_matrix = "cam_int";          // camera K, 3 x 3
  std::string camera_distortion = "cam_dist";     // camera k1 k2 p1 p2 [k3]
  std::string projector_matrix = "proj_int";      // projector K, 3 x 3
  std::string projector_distortion = "proj_dist"; // projector k1 k2 p1 p2 [k3]
  // R, 3 x 3 (or a 3-vector in Rodrigues form). With the default name the
  // misspelling "roration" of kamino410/procam-calibration is also accepted.
  std::string rotation = "rotation";
  std::string translation = "translation";        // T, 3 entries, in translation_unit
};

struct ProcamCalibrationOptions {
  CalibrationKeys keys;
  // Unit of T in the file: "mm" (default), "cm" or "m". The bundle stores mm.
  std::string translation_unit = "mm";
  // What R, T map: "camera-to-projector" (default: x_proj = R x_cam + T, as
  // cv::stereoCalibrate with the camera as the first view and the procam tools
  // write it), or "projector-to-camera" (x_cam = R x_proj + T).
  std::string rt_direction = "camera-to-projector";
  bool Check(std::string* why) const;
};

struct ProcamCalibration {
  // Intrinsics and distortion; width and height are not in the file and are
  // left 0 for the caller to set (camera: the images; projector: the sequence).
  CameraModel camera;
  CameraModel projector;
  Rigid3d camera_from_projector;  // x_cam = R x_proj + t, millimetres
  std::string rotation_key;       // the key R was read from ("rotation" or "roration")
  int camera_distortion_entries = 0;     // as stored: 4, 5 (or 8, 12, 14 with zero extra terms)
  int projector_distortion_entries = 0;
};

// Throws InputError naming the file and the key: file unreadable, key missing,
// wrong shape, K not upper triangular with K[2][2] = 1, R not a rotation,
// distortion of another model than Brown-Conrady k1 k2 p1 p2 k3 (OpenCV's
// rational, thin-prism and tilted 8, 12 and 14-entry models are refused unless
// their extra terms are all zero, which is the same lens).
ProcamCalibration LoadProcamCalibration(const std::string& path, const ProcamCalibrationOptions& options);

}  // namespace polescan
