// Plain whole-stripe space-encoding decoding: the baseline every open Gray-code
// decoder implements (OpenCV structured_light, SLStudio, 3DUNDERWORLD). Each
// bit is the pattern compared with its inverse (or, without inverses, with the
// midpoint of the white and black frames); Gray code is turned into the
// stripe index, and the stripe's centre is the projector coordinate. Pixels
// whose white-black contrast is too low (shadow, background) are invalid.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "polescan/rig/sequence.h"

namespace polescan {

struct WholeStripeOptions {
  // Minimum white - black contrast, as a fraction of full scale (8 DN at 8 bits).
  double min_contrast = 0.03;
  bool Check(std::string* why) const;
};

struct WholeStripeResult {
  int width = 0, height = 0;
  // Per pixel, per coded axis (axes in the sequence's order): the decoded
  // projector coordinate of the stripe centre (pixel-centre convention), NaN
  // where invalid.
  std::vector<std::vector<float>> coordinate;
  std::vector<std::uint8_t> valid;  // 1 where every axis decoded
  std::int64_t valid_pixels = 0;
};

// `stack` holds frames x height x width samples in the sequence's frame order;
// `full_scale` is the largest sample value (255 for 8-bit stacks).
WholeStripeResult DecodeWholeStripe(const std::vector<std::uint16_t>& stack, int width, int height,
                                    const PatternSequence& sequence, double full_scale,
                                    const WholeStripeOptions& options = {});

// The stripe index of a projector coordinate on an axis (pixel-centre convention).
long StripeOfCoordinate(const AxisCoding& axis, double coordinate);
// The projector coordinate of a stripe's centre.
double StripeCentre(const AxisCoding& axis, long stripe);

}  // namespace polescan
