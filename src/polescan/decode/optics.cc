#include "polescan/decode/optics.h"

#include <algorithm>
#include <cmath>

#include "polescan/util/error.h"
#include "polescan/util/statistics.h"

namespace polescan {

namespace {

constexpr int kBins = 13;  // runs of 1 .. 8192 camera pixels

// The p-quantile of `values` (reordered), 0 when empty.
double Quantile(std::vector<float>& values, double p) {
  if (values.empty()) return 0;
  const std::size_t k = PercentileRank(values.size(), p);  // the project's one percentile rank
  std::nth_element(values.begin(), values.begin() + std::ptrdiff_t(k), values.end());
  return values[k];
}

std::vector<SwingBin> Summarise(std::vector<std::vector<float>>& ratios) {
  std::vector<SwingBin> bins;
  for (int b = 0; b < kBins; ++b) {
    std::vector<float>& v = ratios[std::size_t(b)];
    if (v.empty()) continue;
    SwingBin bin;
    bin.min_px = std::ldexp(1.0, b);
    bin.samples = std::int64_t(v.size());
    bin.p10 = Quantile(v, 0.1);
    bin.median = Quantile(v, 0.5);
    bin.p90 = Quantile(v, 0.9);
    bins.push_back(bin);
  }
  return bins;
}

nlohmann::json BinsJson(const std::vector<SwingBin>& bins) {
  nlohmann::json out = nlohmann::json::array();
  for (const SwingBin& b : bins) {
    out.push_back({{"run_px_from", b.min_px}, {"run_px_to", 2 * b.min_px}, {"samples", b.samples},
                   {"median", b.median}, {"p10", b.p10}, {"p90", b.p90}});
  }
  return out;
}

}  // namespace

const SwingBin* FindBin(const std::vector<SwingBin>& bins, double px) {
  for (const SwingBin& b : bins) {
    if (px >= b.min_px && px < 2 * b.min_px) return &b;
  }
  return nullptr;
}

nlohmann::json OpticsStatistics::ToJson() const {
  return {{"pixels", pixels},
          {"swing_bright", BinsJson(bright)},
          {"swing_dark", BinsJson(dark)},
          {"contrast", {{"p5", contrast_p5}, {"p50", contrast_p50}, {"p95", contrast_p95}}},
          {"black_p50", black_p50},
          {"finest_stripe_px_p50", stripe_px_p50},
          {"noise", {{"read_dn2", noise.read_dn2}, {"gain_dn", noise.gain_dn}, {"samples", noise.samples},
                     {"sigma_at_10_percent", NoiseAt(0.1)}, {"sigma_at_50_percent", NoiseAt(0.5)}}},
          {"full_scale", full_scale}};
}

template <typename T>
OpticsStatistics MeasureOptics(const T* stack, int width, int height, const PatternSequence& sequence,
                               double full_scale, const std::vector<ScanGeometry>& scan, const SpaceCodeResult& decoded) {
  const int white = sequence.FindRole(FrameRole::kWhite), black = sequence.FindRole(FrameRole::kBlack);
  if (white < 0 || black < 0) throw InputError("optics statistics need white and black frames");
  if (decoded.width != width || decoded.height != height || decoded.estimate.size() != decoded.mask.size()) {
    throw InternalError("MeasureOptics: the decode does not match the stack");
  }
  const std::size_t plane = std::size_t(width) * std::size_t(height);
  auto sample = [&](int frame, std::size_t i) { return double(stack[std::size_t(frame) * plane + i]); };
  auto fit = [&](std::size_t i) {
    return decoded.mask[i] == kRangeValid && (decoded.estimate[i] == std::uint8_t(RangeEstimate::kFineFit) ||
                                              decoded.estimate[i] == std::uint8_t(RangeEstimate::kWideFit));
  };
  // The pixels measured (every second row and column): a fit on every axis,
  // and on each axis a fit either side along its scan line for the stripe
  // width there.
  struct Pixel {
    std::size_t i;
    double stripe_px[2];
  };
  std::vector<Pixel> pixels;
  std::vector<float> contrasts, blacks, stripes;
  for (int y = 1; y + 1 < height; y += 2) {
    for (int x = 1; x + 1 < width; x += 2) {
      const std::size_t i = std::size_t(y) * std::size_t(width) + std::size_t(x);
      if (!fit(i)) continue;
      Pixel p{i, {0, 0}};
      bool ok = true;
      for (std::size_t a = 0; a < sequence.axes.size() && ok; ++a) {
        const std::size_t step = scan[a].along_rows ? 1 : std::size_t(width);
        ok = fit(i - step) && fit(i + step);
        if (!ok) break;
        const double slope = 0.5 * std::abs(double(decoded.coordinate[a][i + step]) - double(decoded.coordinate[a][i - step]));
        ok = slope > 1e-3;
        p.stripe_px[a] = ok ? sequence.axes[a].stripe_width_px / slope : 0;
      }
      if (!ok) continue;
      pixels.push_back(p);
      contrasts.push_back(float((sample(white, i) - sample(black, i)) / full_scale));
      blacks.push_back(float(sample(black, i) / full_scale));
      for (std::size_t a = 0; a < sequence.axes.size(); ++a) stripes.push_back(float(p.stripe_px[a]));
    }
  }
  OpticsStatistics s;
  s.full_scale = full_scale;
  s.pixels = std::int64_t(pixels.size());
  s.noise = EstimateNoise(stack, width, height, sequence, scan, full_scale);
  if (pixels.empty()) return s;
  std::vector<float> sorted_contrast = contrasts;
  s.contrast_p5 = Quantile(sorted_contrast, 0.05);
  s.contrast_p50 = Quantile(sorted_contrast, 0.5);
  s.contrast_p95 = Quantile(sorted_contrast, 0.95);
  s.black_p50 = Quantile(blacks, 0.5);
  s.stripe_px_p50 = Quantile(stripes, 0.5);
  std::vector<std::vector<float>> bright(kBins), dark(kBins);
  for (std::size_t k = 0; k < pixels.size(); ++k) {
    const Pixel& p = pixels[k];
    const double c = double(contrasts[k]);
    const bool is_bright = c >= 0.5 * s.contrast_p95, is_dark = c < 0.25 * s.contrast_p95;
    if ((!is_bright && !is_dark) || !(c > 0)) continue;
    const double w = sample(white, p.i), b = sample(black, p.i);
    for (std::size_t a = 0; a < sequence.axes.size(); ++a) {
      const AxisCoding& axis = sequence.axes[a];
      for (int bit = 0; bit < axis.code_bits; ++bit) {
        const double run_px = std::ldexp(p.stripe_px[a], bit + 1);
        const int bin = int(std::floor(std::log2(run_px)));
        if (bin < 0 || bin >= kBins) continue;
        const int plain = sequence.FindCodeFrame(axis.axis, bit, false);
        const int inverse = sequence.FindCodeFrame(axis.axis, bit, true);
        const double swing = inverse >= 0 ? std::abs(sample(plain, p.i) - sample(inverse, p.i))
                                          : std::abs(2 * sample(plain, p.i) - w - b);
        (is_bright ? bright : dark)[std::size_t(bin)].push_back(float(swing / (w - b)));
      }
    }
  }
  s.bright = Summarise(bright);
  s.dark = Summarise(dark);
  return s;
}

template OpticsStatistics MeasureOptics<std::uint8_t>(const std::uint8_t*, int, int, const PatternSequence&, double,
                                                      const std::vector<ScanGeometry>&, const SpaceCodeResult&);
template OpticsStatistics MeasureOptics<std::uint16_t>(const std::uint16_t*, int, int, const PatternSequence&, double,
                                                       const std::vector<ScanGeometry>&, const SpaceCodeResult&);

}  // namespace polescan
