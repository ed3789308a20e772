// Test helpers for the real captures of kamino410/procam-calibration, which
// live outside the project (../shared/data/procam-kamino410) and are never
// copied into it: where they are, how to import one pose, and where its
// chessboard lies.
#pragma once

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "polescan/bundle/capture_bundle.h"
#include "polescan/calib/board_calibration.h"
#include "polescan/decode/space_code.h"
#include "polescan/import/import.h"
#include "polescan/util/image.h"

namespace polescan::kamino410 {

// The data folder, or "" when it is absent (tests then skip).
inline std::string FindData() {
  namespace fs = std::filesystem;
  for (const fs::path& candidate : {fs::path(POLESCAN_SOURCE_DIR) / ".." / "shared" / "data" / "procam-kamino410",
                                    fs::path("/work/shared/data/procam-kamino410")}) {
    if (fs::is_directory(candidate / "capture_0") && fs::is_regular_file(candidate / "calibration_result.xml")) {
      return candidate.lexically_normal().string();
    }
  }
  return "";
}

// Import options for pose `pose` (0..4) into `work`/board<pose>.h5, with the
// shipped calibration and OpenCV's Gray-code order for the 1024 x 768 projector.
inline ImportOptions ImportPose(const std::string& data, const std::filesystem::path& work, int pose) {
  std::ofstream(work / "opencv.json") << R"({"preset": "opencv-graycode", "projector_width": 1024, "projector_height": 768})";
  ImportOptions options;
  options.image_dir = data + "/capture_" + std::to_string(pose);
  options.sequence_path = (work / "opencv.json").string();
  options.calibration_path = data + "/calibration_result.xml";
  options.out_path = (work / ("board" + std::to_string(pose) + ".h5")).string();
  options.kind = CaptureKind::kCalibrationTarget;
  options.created_utc = "2019-01-01T00:00:00Z";
  return options;
}

// OpenCV's patterns on this projector: columns code u (along camera rows),
// rows code v (along camera columns), both growing.
inline std::vector<ScanGeometry> ScanGeometries() { return {{true, 1, 1024}, {false, 1, 768}}; }

// The 9 x 7 inner corners of the chessboard in the white frame (sub-pixel), and
// the mask (1 inside their convex hull) of the board's pixels. False when not found.
inline bool FindBoard(const ImageU8& white_frame, std::vector<cv::Point2f>* corners, cv::Mat* board) {
  const cv::Mat white(white_frame.height, white_frame.width, CV_8UC1, const_cast<std::uint8_t*>(white_frame.data.data()));
  const cv::Size pattern(9, 7);
  if (!cv::findChessboardCorners(white, pattern, *corners, cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE)) {
    return false;
  }
  cv::cornerSubPix(white, *corners, cv::Size(5, 5), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 30, 0.01));
  std::vector<cv::Point> hull_in, hull;
  for (const cv::Point2f& p : *corners) hull_in.emplace_back(int(std::lround(p.x)), int(std::lround(p.y)));
  cv::convexHull(hull_in, hull);
  *board = cv::Mat(white_frame.height, white_frame.width, CV_8UC1, cv::Scalar(0));
  cv::fillConvexPoly(*board, hull, cv::Scalar(1));
  return true;
}

// A range image holding what board calibration reads: the decoded
// projector coordinates, the mask and estimates, and the texture.
inline RangeImage BoardImage(const CaptureReader& reader, const SpaceCodeResult& decoded) {
  const RangefinderCapture& rf = reader.rangefinder(0);
  RangeImage image;
  image.id = "pose";
  image.width = rf.camera.width;
  image.height = rf.camera.height;
  image.coded_axes = {rf.sequence.axes[0].axis, rf.sequence.axes[1].axis};
  image.bit_depth = rf.bit_depth;
  image.texture_channels = rf.texture_channels;
  image.projector_px = decoded.coordinate;
  image.mask = decoded.mask;
  image.estimate = decoded.estimate;
  image.texture = reader.ReadTexture<std::uint16_t>(0);
  return image;
}

}  // namespace polescan::kamino410
