// Depth-connected pieces of a range image: its valid pixels grouped by
// 4-neighbours whose depths (camera z) differ by at most
// max(min_step_mm, step_fraction * z) of the pixel grown from. Decode masks
// small pieces floating in front of the body; fuse asks other views to
// confirm small pieces.
//
//   std::vector<int> sizes;
//   const std::vector<int> piece = LabelDepthFragments(image, 4.0f, 0.0f, &sizes);  // -1: not valid
#pragma once

#include <vector>

#include "polescan/bundle/range_bundle.h"

namespace polescan {

// Per pixel its piece (numbered in the order of their first pixel), -1 for
// invalid pixels; `sizes` gets each piece's pixel count.
std::vector<int> LabelDepthFragments(const RangeImage& image, float min_step_mm, float step_fraction,
                                     std::vector<int>* sizes);

}  // namespace polescan
