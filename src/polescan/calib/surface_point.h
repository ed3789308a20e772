// The 3D point a range image measures at a sub-pixel image position: the
// depth of the valid pixels within a small disc is fitted by a quadratic
// in the pixel offsets (one pass dropping outliers), and the camera ray
// through the position meets it there. Averages the range noise of some
// hundred pixels; refuses positions whose disc is not covered on all sides
// (a silhouette, an occluder, a hole) or whose fit leaves a large residual.
#pragma once

#include <Eigen/Core>

#include "polescan/bundle/range_bundle.h"

namespace polescan {

struct SurfacePointOptions {
  int radius_px = 6;          // the disc
  int min_points = 40;        // valid pixels in it, after outlier removal
  int min_per_quadrant = 3;   // valid pixels in each quarter of the disc
  double max_rms_mm = 1.0;    // depth residual of the fit
  bool Check(std::string* why) const;
};

struct SurfacePoint {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  // camera frame, mm
  double rms_mm = 0;                                // depth residual of the fit
  int points = 0;                                   // pixels fitted
};

// False when the range image does not support a point there.
bool SurfacePointAt(const RangeImage& image, const Eigen::Vector2d& pixel, const SurfacePointOptions& options,
                    SurfacePoint* out);

}  // namespace polescan
