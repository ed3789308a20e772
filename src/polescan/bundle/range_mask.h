// What a range image says of each pixel (format/range-bundle.md): the mask
// bits (whether the pixel has a point, and if not the class of reason), one
// reason per cause, and which estimate gave the point. The decoder writes
// them (decode/space_code.h), the range bundle stores them, inspect and the
// stages after decoding read them: one definition for all.
#pragma once

#include <cstdint>

namespace polescan {

// Bits of a range image's mask. A pixel is either exactly kRangeValid (it has
// a point) or a non-empty combination of the classes of reason it has none.
enum RangeMask : std::uint8_t {
  kRangeValid = 1,            // a point: xyz_mm and projector_px finite
  kRangeLowContrast = 2,      // white - black below the threshold: shadow, background, dark skin
  kRangeSaturated = 4,        // a sample of the white frame at full scale
  kRangeImpossibleCode = 8,   // the decoded code lies outside the projector's coded range
  kRangeUnreliableBit = 16,   // no estimate the code's bits support (too few edges, weak bits, failed neighbours)
  kRangeInconsistent = 32,    // rejected by the estimates' tests, the neighbourhood or triangulation
  kRangeInterfered = 64,      // foreign light: another projector lights the point too
  kRangeReserved = 128,       // reserved: format 1.x writers never set it
};

// Which estimate of the projector coordinate a valid pixel has (the range
// bundle's `estimate`, from format 1.1), best first. 0 on invalid pixels.
// With two coded axes: the coarser of the two axes' estimates.
enum class RangeEstimate : std::uint8_t {
  kNone = 0,
  kFineFit = 1,     // sub-stripe: a line through the pattern edges within window_px of the pixel
  kWideFit = 2,     // sub-stripe: the same within wide_window_px (edges sparse near the pixel)
  kNoiseFit = 3,    // sub-stripe: weak edges too, weighted by their noise, within fallback_window_px
  kStripeCode = 4,  // whole stripe: the centre of the stripe the pixel's bits give
  kBlockCode = 5,   // whole stripes: the centre of the block of 2^k stripes that the pixel's certain bits give
                    // (its k finest bits too weak to tell their sign)
};
constexpr int kRangeEstimateCount = 6;

// Why a pixel has no point, one value per cause (the range bundle's
// `reason`, from format 1.1). On a valid pixel: why its estimate is not the
// first one (kFineFit), or kNone.
enum class RangeReason : std::uint8_t {
  kNone = 0,
  kLowContrast = 1,        // white - black below min_contrast
  kSaturated = 2,          // the white frame clips
  kImpossibleCode = 3,     // a stripe the projector cannot show
  kFewEdges = 4,           // too few pattern edges on both sides of the pixel along the scan line
  kFitInconsistent = 5,    // the edges' line fails its tests (residual, direction, plain decode, a confident bit)
  kWeakBits = 6,           // more of the finest bits too weak to tell their sign than a block code allows
  kFailedNeighbours = 7,   // most of the 8 neighbours have no sub-stripe estimate
  kInterfered = 8,         // foreign light
  kFloatingFragment = 9,   // a small piece of surface floating in front of the rest
  kTriangulation = 10,     // no intersection, outside the depth range, or the rays pass too far apart
  kForeignCode = 11,       // reads as a slot-mate's code at surface that slot-mate measured
  kSurfaceEdge = 12,       // a fallback at the edge of the lit surface (a neighbour without contrast): the
                           // pixel's footprint mixes surfaces, which only the fits' edges can tell apart
};
constexpr int kRangeReasonCount = 13;

// The mask bit that a reason sets on an invalid pixel.
constexpr RangeMask MaskBitOf(RangeReason reason) {
  switch (reason) {
    case RangeReason::kNone: return kRangeValid;
    case RangeReason::kLowContrast: return kRangeLowContrast;
    case RangeReason::kSaturated: return kRangeSaturated;
    case RangeReason::kImpossibleCode: return kRangeImpossibleCode;
    case RangeReason::kFewEdges:
    case RangeReason::kWeakBits:
    case RangeReason::kFailedNeighbours: return kRangeUnreliableBit;
    case RangeReason::kInterfered:
    case RangeReason::kForeignCode: return kRangeInterfered;
    case RangeReason::kFitInconsistent:
    case RangeReason::kSurfaceEdge:
    case RangeReason::kFloatingFragment:
    case RangeReason::kTriangulation: return kRangeInconsistent;
  }
  return kRangeInconsistent;
}

// snake_case names, as the summaries and `polescan-inspect --json` print them.
constexpr const char* NameOf(RangeReason reason) {
  constexpr const char* kNames[kRangeReasonCount] = {
      "none",         "low_contrast",      "saturated",   "impossible_code",   "few_edges",
      "fit_inconsistent", "weak_bits",     "failed_neighbours", "interfered", "floating_fragment",
      "triangulation", "foreign_code",  "surface_edge"};
  return int(reason) < kRangeReasonCount ? kNames[int(reason)] : "unknown";
}
constexpr const char* NameOf(RangeEstimate estimate) {
  constexpr const char* kNames[kRangeEstimateCount] = {"none",        "fine_fit",   "wide_fit",
                                                       "noise_fit",   "stripe_code", "block_code"};
  return int(estimate) < kRangeEstimateCount ? kNames[int(estimate)] : "unknown";
}

}  // namespace polescan
