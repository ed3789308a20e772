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
  bool Check(std::string* why) const;
};

// One pose of the board: its corners in the camera (sub-pixel) and in the
// projector (local homographies); `usable[k]` when corner k has both.
struct BoardView {
  std::string id;
  bool found = false;  // the chessboard was found in the texture
  std::vector<Eigen::Vector2d> camera_px, projector_px;
  std::vector<bool> usable;
  std::vector<double> window_residual_px;  // per corner, NaN when not fitted
  int usable_count() const;
};

// Finds the board in `image`'s texture and measures its corners. The range
// image must code both projector axes (u and v).
BoardView MeasureBoard(const RangeImage& image, const ChessboardSpec& board, const BoardCalibrationOptions& options);

struct BoardProcamCalibration {
  CameraModel camera, projector;
  Rigid3d camera_from_projector;
  double camera_rms_px = 0;     // reprojection RMS of the camera calibration
  double projector_rms_px = 0;  // of the projector calibration
  double stereo_rms_px = 0;     // of the joint (stereo) refinement with intrinsics fixed
  int views = 0, corners = 0;   // used
};

// Needs at least 3 views with all corners usable in the camera and enough in
// the projector; throws InputError otherwise, naming the views.
BoardProcamCalibration CalibrateProcam(const std::vector<BoardView>& views, const ChessboardSpec& board,
                                  const Eigen::Vector2i& camera_size, const Eigen::Vector2i& projector_size,
                                  const BoardCalibrationOptions& options);

}  // namespace polescan
