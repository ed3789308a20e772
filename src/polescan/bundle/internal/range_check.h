// Internal to the bundle module: the range bundle's rules (format/range-bundle.md),
// one set of checks for the writer, the reader and the validator. The writer
// runs them on the bundle before it writes anything, the reader stops at the
// first violation (strict sink), the validator collects them all.
#pragma once

#include <cstdint>

#include "polescan/bundle/internal/metadata_check.h"
#include "polescan/bundle/range_bundle.h"

namespace polescan {

// Mask bits, the summary attribute counting each, and its counter.
struct MaskBitInfo {
  std::uint8_t bit;
  const char* attribute;
  std::int64_t RangeMaskCounts::*count;
};
inline constexpr MaskBitInfo kMaskBits[] = {
    {kRangeValid, "valid_pixels", &RangeMaskCounts::valid},
    {kRangeLowContrast, "low_contrast_pixels", &RangeMaskCounts::low_contrast},
    {kRangeSaturated, "saturated_pixels", &RangeMaskCounts::saturated},
    {kRangeImpossibleCode, "impossible_code_pixels", &RangeMaskCounts::impossible_code},
    {kRangeUnreliableBit, "unreliable_bit_pixels", &RangeMaskCounts::unreliable_bit},
    {kRangeInconsistent, "inconsistent_pixels", &RangeMaskCounts::inconsistent},
    {kRangeInterfered, "interfered_pixels", &RangeMaskCounts::interfered},
};

// Header fields, models and sizes: everything but the pixel values.
void CheckRangeHeader(const RangeBundle& bundle, ViolationSink& sink);

// The pixel arrays: sizes, the mask's rules, and the other arrays against it.
// `minor` is the file's minor version: bit 128 is reserved in 1.0 and 1.1.
void CheckRangePixels(const RangeImage& image, int minor, ViolationSink& sink);

}  // namespace polescan
