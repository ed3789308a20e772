// The statistics of a capture that decide how well it decodes, measured the
// same way on real and simulated captures (docs/simulator.md compares them):
// how far each code bit swings relative to white - black as a function of
// the bit's run length in camera pixels (the optics' transfer of the
// pattern: lens blur, projector defocus, glare, subsurface scattering), the
// white - black contrast and black level, and the sensor's noise.
//
//   const SpaceCodeResult decoded = DecodeSpaceCode(stack, w, h, sequence, full_scale, scan);
//   const OpticsStatistics s = MeasureOptics(stack, w, h, sequence, full_scale, decoded);
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "polescan/decode/space_code.h"

namespace polescan {

// One bin of run lengths: bits whose runs (2^(bit+1) stripes) span
// [min_px, 2 min_px) camera pixels at the pixel.
struct SwingBin {
  double min_px = 0;
  std::int64_t samples = 0;
  double median = 0, p10 = 0, p90 = 0;  // |pattern - inverse| / (white - black), or 2 |pattern - midpoint| / (white - black)
};

struct OpticsStatistics {
  std::int64_t pixels = 0;  // pixels measured: a sub-stripe fit on every axis, and a stripe width from both neighbours
  // Per brightness class of the pixels (bright: white - black at least half
  // the 95th percentile; dark: below a quarter of it), per run-length bin
  // (1, 2, 4, ... camera pixels).
  std::vector<SwingBin> bright, dark;
  double contrast_p5 = 0, contrast_p50 = 0, contrast_p95 = 0;  // (white - black) / full scale over the pixels
  double black_p50 = 0;                                         // black / full scale
  double stripe_px_p50 = 0;  // the finest stripe's width in camera pixels (median over the pixels and axes)
  NoiseModel noise;          // samples^2 (EstimateNoise)
  double full_scale = 0;
  // Noise sigma of one sample at a level of `fraction` of full scale, as a fraction of full scale.
  double NoiseAt(double fraction) const { return noise.Sigma(fraction * full_scale) / full_scale; }
  nlohmann::json ToJson() const;
};

// `decoded` is the stack's default decode (for each pixel's stripe width,
// from its neighbours' sub-stripe coordinates along the scan line).
template <typename T>
OpticsStatistics MeasureOptics(const T* stack, int width, int height, const PatternSequence& sequence,
                               double full_scale, const std::vector<ScanGeometry>& scan, const SpaceCodeResult& decoded);

// The bin of `bins` whose run lengths hold `px`, or nullptr.
const SwingBin* FindBin(const std::vector<SwingBin>& bins, double px);

}  // namespace polescan
