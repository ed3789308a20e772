// Finding and identifying the cylinder target's corners in a rangefinder's
// texture, without clicking and without a pose:
//
// 1. ArUco markers (OpenCV) name their white squares. Each marker's four
//    corners give a local homography from chart coordinates to the image
//    (the cylinder is nearly flat over one square), which predicts the
//    square's four chart corners; cv::cornerSubPix refines each in a window
//    kept clear of the markers. A corner predicted by two markers (its two
//    white squares) must refine to the same place from both, and every
//    corner must show the chart's black-white-black-white quadrants.
// 2. With a pose (from the corners of step 1, see rig_calibration.h), every
//    corner facing the camera is predicted by projection and refined the
//    same way: corners of squares whose markers were missed are found too.
//
// Marker ids that are not on the chart, corners whose predictions disagree
// and corners without the chart's quadrant pattern are rejected, not
// averaged in; the counts say how many.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "polescan/bundle/range_bundle.h"
#include "polescan/calib/chart.h"
#include "polescan/calib/cylinder_target.h"
#include "polescan/geometry/camera_model.h"
#include "polescan/geometry/rigid3.h"

namespace polescan {

struct CornerDetectionOptions {
  // cornerSubPix half window, pixels: at most this, and at most
  // window_margin_fraction of the white margin between the corner and the
  // nearest marker as seen in the image; corners where that leaves less than
  // min_window_px are not measured (too oblique or too far).
  int max_window_px = 6;
  int min_window_px = 2;
  double window_margin_fraction = 0.7;
  // A refined corner may move at most this far from its prediction, pixels.
  double max_shift_px = 2.0;
  // The two markers of a corner must refine it within this of each other.
  double max_disagreement_px = 0.3;
  // Quadrant test: the white quadrants' mean must exceed the black ones' by
  // this fraction of the image's full scale.
  double min_quadrant_contrast = 0.08;
  // Step 2: only corners whose surface normal is within this of the viewing
  // direction, degrees.
  double max_view_angle_deg = 75;
  bool Check(std::string* why) const;
};

struct CornerObservation {
  int id = -1;               // CylinderTarget corner id
  Eigen::Vector2d pixel;     // refined, pixel-centre convention
  int markers = 0;           // detected markers that predicted it (0: predicted by the pose)
};

struct CornerDetection {
  std::vector<CornerObservation> corners;  // sorted by id, one per id
  int markers_found = 0;          // markers with an id on the chart
  int markers_rejected = 0;       // decoded ids the chart does not have, or seen twice
  int rejected_disagreement = 0;  // corners whose two markers disagreed
  int rejected_pattern = 0;       // corners without the chart's quadrants, or refinement that ran off
};

// Step 1: from markers alone, on any chart (the cylinder's: target.chart()).
CornerDetection DetectCornersFromMarkers(const RangeImage& image, const ChartSpec& chart,
                                         const CornerDetectionOptions& options);

// Step 2: every corner the camera at `target_from_camera` should see
// (in front of it, facing it, inside the image), predicted by projection
// through the rangefinder's camera model and refined.
CornerDetection DetectCornersFromPose(const RangeImage& image, const CylinderTarget& target,
                                      const Rigid3d& target_from_camera, const CornerDetectionOptions& options);

}  // namespace polescan
