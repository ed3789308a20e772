#include "polescan/decode/whole_stripe.h"

#include <cmath>
#include <limits>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "polescan/util/error.h"

namespace polescan {

bool WholeStripeOptions::Check(std::string* why) const {
  if (!(min_contrast >= 0 && min_contrast < 1)) {
    if (why) *why = "min_contrast must be in [0, 1)";
    return false;
  }
  return true;
}

long StripeOfCoordinate(const AxisCoding& axis, double coordinate) {
  return long(std::floor((coordinate + 0.5 - axis.offset_px) / axis.stripe_width_px));
}

double StripeCentre(const AxisCoding& axis, long stripe) {
  return axis.offset_px + (double(stripe) + 0.5) * axis.stripe_width_px - 0.5;
}

WholeStripeResult DecodeWholeStripe(const std::vector<std::uint16_t>& stack, int width, int height,
                                    const PatternSequence& sequence, double full_scale,
                                    const WholeStripeOptions& options) {
  std::string why;
  if (!options.Check(&why)) throw InputError("whole-stripe decode: " + why);
  const std::size_t n = std::size_t(width) * std::size_t(height);
  if (stack.size() != n * std::size_t(sequence.num_frames())) {
    throw InputError("whole-stripe decode: the stack has " + std::to_string(stack.size() / std::max<std::size_t>(n, 1)) +
                     " frames, the sequence " + std::to_string(sequence.num_frames()));
  }
  const int white = sequence.FindRole(FrameRole::kWhite), black = sequence.FindRole(FrameRole::kBlack);
  WholeStripeResult result;
  result.width = width;
  result.height = height;
  result.coordinate.assign(sequence.axes.size(), std::vector<float>(n, std::numeric_limits<float>::quiet_NaN()));
  result.valid.assign(n, 0);
  const double min_contrast = options.min_contrast * full_scale;
  auto frame = [&](int f, std::size_t pixel) { return double(stack[std::size_t(f) * n + pixel]); };
  // Frame indices of every bit, looked up once.
  std::vector<std::vector<int>> plain_frames(sequence.axes.size()), inverse_frames(sequence.axes.size());
  std::vector<bool> gray_axis(sequence.axes.size());
  for (std::size_t a = 0; a < sequence.axes.size(); ++a) {
    const AxisCoding& axis = sequence.axes[a];
    for (int bit = 0; bit < axis.code_bits; ++bit) {
      plain_frames[a].push_back(sequence.FindCodeFrame(axis.axis, bit, false));
      inverse_frames[a].push_back(sequence.FindCodeFrame(axis.axis, bit, true));
    }
    gray_axis[a] = sequence.frames[std::size_t(plain_frames[a][0])].role == FrameRole::kGrayCode;
  }
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const tbb::blocked_range<std::size_t>& range) {
    for (std::size_t i = range.begin(); i != range.end(); ++i) {
      double midpoint = 0;
      if (white >= 0 && black >= 0) {
        if (frame(white, i) - frame(black, i) < min_contrast) continue;
        midpoint = 0.5 * (frame(white, i) + frame(black, i));
      }
      for (std::size_t a = 0; a < sequence.axes.size(); ++a) {
        const AxisCoding& axis = sequence.axes[a];
        long code = 0;
        for (int bit = 0; bit < axis.code_bits; ++bit) {
          const int inverse = inverse_frames[a][std::size_t(bit)];
          const double reference = inverse >= 0 ? frame(inverse, i) : midpoint;
          if (frame(plain_frames[a][std::size_t(bit)], i) > reference) code |= 1L << bit;
        }
        long stripe = code;
        if (gray_axis[a]) {
          for (int shift = 1; shift < axis.code_bits; shift <<= 1) stripe ^= stripe >> shift;
        }
        const double centre = StripeCentre(axis, stripe);
        result.coordinate[a][i] = float(centre);
      }
      result.valid[i] = 1;
    }
  });
  for (std::uint8_t v : result.valid) result.valid_pixels += v;
  return result;
}

}  // namespace polescan
