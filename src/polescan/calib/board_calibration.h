// Camera and projector intrinsics, and camera_from_projector, from decoded
// captures of a planar chessboard (Moreno and Taubin's procam calibration,
// 3DIMPVT 2012): the board's corners are found in each capture's texture; a
// corner's projector coordinates come from a homography fitted, in a window
// around the corner, to the decoded projector coordinates of the camera
// pixels there (a plane maps camera to projector pixels by a homography, up to
// the lenses' distortion, which is small over a window); then OpenCV
// calibrates the camera, the projector (as an inverse camera) and the pair.
//
//   std::vector<BoardView> views;
//   for (const RangeImage& image : decoded_board_poses) views.push_back(MeasureBoard(image, board, options));
//   const BoardProcamCalibration c = CalibrateProcam(views, board, camera_size, projector_size, options);
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "polescan/bundle/range_bundle.h"
#include "polescan/calib/chart.h"
#include "polescan/calib/target_corners.h"
#include "polescan/geometry/camera_model.h"
#include "polescan/geometry/rigid3.h"

namespace polescan {

struct ChessboardSpec {
  int inner_columns = 9;   // inner corners along a row
  int inner_rows = 7;      // inner corners along a column
  double square_mm = 75;   // side of a square
  bool Check(std::string* why) const;
  // Corner k (row-major, as OpenCV orders them) on the board plane z = 0, mm.
  Eigen::Vector3d Corner(int k) const;
};

struct BoardCalibrationOptions {
  // Half size, camera pixels, of the window around a corner whose decoded
  // pixels fit the local homography.
  int window_px = 30;
  // At least this many decoded pixels in the window (the black squares
  // around a corner may be too dark to decode).
  int min_window_pixels = 200;
  // A corner whose local homography leaves a larger RMS residual, projector
  // pixels, is dropped (a depth edge or bad codes in its window).
  double max_window_residual_px = 0.5;
  // Distortion terms estimated: k1 k2 p1 p2 always, k3 when true.
  bool estimate_k3 = false;
  // A view counts when it shows at least this many corners (in the camera; usable in the projector).
  int min_view_corners = 8;
  bool Check(std::string* why) const;
};

// A planar ChArUco board (the simulator's --board; chart.h's conventions,
// s along the board's x, t along its y, the chart in its z = 0 plane).
struct CharucoBoardSpec {
  std::string target_id;
  int columns = 8, rows = 6;    // squares
  double square_mm = 60;
  double marker_fraction = 0.7;
  bool Check(std::string* why) const;
  ChartSpec chart() const;
  Eigen::Vector3d CornerPoint(int id) const;  // board frame, mm
};

// Reads a target description of kind "board" (format/calibration.md).
CharucoBoardSpec LoadBoardTarget(const std::string& path);

// One pose of the board: the corners found, each in the camera (sub-pixel),
// on the board (mm) and in the projector (local homographies); `usable[k]`
// when corner k has a projector position too.
struct BoardView {
  std::string id;
  bool found = false;  // the board was found in the texture
  std::vector<Eigen::Vector2d> camera_px, projector_px;
  std::vector<Eigen::Vector3d> object_mm;
  std::vector<bool> usable;
  std::vector<double> window_residual_px;  // per corner, NaN when not fitted
  int usable_count() const;
};

// Finds the chessboard in `image`'s texture and measures its corners. The
// range image must code both projector axes (u and v).
BoardView MeasureBoard(const RangeImage& image, const ChessboardSpec& board, const BoardCalibrationOptions& options);

// The same for a ChArUco board, its corners found by their markers
// (target_corners.h; a partly visible board gives the corners it shows).
// With a single coded axis (a laser slit scanner) no corner is usable in the
// projector: only the camera can be calibrated from it.
BoardView MeasureCharucoBoard(const RangeImage& image, const CharucoBoardSpec& board,
                              const BoardCalibrationOptions& options, const CornerDetectionOptions& corners = {});

struct BoardProcamCalibration {
  bool has_projector = false;   // false: too few corners decoded in the projector (or one coded axis)
  CameraModel camera, projector;
  Rigid3d camera_from_projector;
  double camera_rms_px = 0;     // reprojection RMS of the camera calibration
  double projector_rms_px = 0;  // of the projector calibration
  double stereo_rms_px = 0;     // of the joint (stereo) refinement with intrinsics fixed
  int views = 0, corners = 0;   // used for the camera
  int projector_corners = 0;    // used for the projector
};

// Needs at least 3 views with at least min_view_corners corners found in
// the camera (InputError naming the views otherwise); calibrates the
// projector and camera_from_projector too when at least 3 of them have that
// many usable in the projector.
BoardProcamCalibration CalibrateProcam(const std::vector<BoardView>& views, const Eigen::Vector2i& camera_size,
                                       const Eigen::Vector2i& projector_size, const BoardCalibrationOptions& options);

}  // namespace polescan
