// A range image's texture as the 8-bit grey image OpenCV's detectors want
// (the mean of its channels, scaled from its bit depth). Internal to calib.
#pragma once

#include <opencv2/core.hpp>

#include "polescan/bundle/range_bundle.h"

namespace polescan {

cv::Mat GreyTexture(const RangeImage& image);

}  // namespace polescan
