#include "polescan/decode/space_code.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "polescan/decode/internal/space_code_kernel.h"
#include "polescan/util/error.h"

namespace polescan {

bool SpaceCodeOptions::Check(std::string* why) const {
  auto fail = [&](const char* text) {
    if (why) *why = text;
    return false;
  };
  if (!(min_contrast >= 0 && min_contrast < 1)) return fail("min_contrast must be in [0, 1)");
  if (!(bit_confidence > 0 && bit_confidence <= 1)) return fail("bit_confidence must be in (0, 1]");
  if (!(edge_min_step >= 0 && edge_min_step < 2)) return fail("edge_min_step must be in [0, 2)");
  if (window_px < 1 || window_px > 8) return fail("window_px must be in 1..8");
  if (wide_window_px != 0 && (wide_window_px <= window_px || wide_window_px > 8)) {
    return fail("wide_window_px must be 0 or in window_px+1..8");
  }
  if (!(max_residual_stripes > 0)) return fail("max_residual_stripes must be > 0");
  if (!(max_coarse_disagreement_stripes > 0)) return fail("max_coarse_disagreement_stripes must be > 0");
  if (!(interference_ratio >= 0 && interference_ratio <= 1)) return fail("interference_ratio must be in [0, 1]");
  if (!(interference_grow_ratio >= 0 && interference_grow_ratio <= 1)) return fail("interference_grow_ratio must be in [0, 1]");
  if (!(interference_coarse_ratio >= 0 && interference_coarse_ratio <= 1)) {
    return fail("interference_coarse_ratio must be in [0, 1]");
  }
  if (!(interference_reference_max_run_stripes > 2 * interference_margin_stripes)) {
    return fail("interference_reference_max_run_stripes must exceed twice interference_margin_stripes");
  }
  if (failed_neighbours < 0 || failed_neighbours > 8) return fail("failed_neighbours must be in 0..8");
  if (!(interference_margin_stripes >= 1 && interference_margin_stripes <= 1000)) {
    return fail("interference_margin_stripes must be in [1, 1000]");
  }
  if (!(interference_noise_sigmas >= 0 && interference_noise_sigmas <= 100)) {
    return fail("interference_noise_sigmas must be in [0, 100]");
  }
  if (fallback_window_px < window_px || fallback_window_px > 8) return fail("fallback_window_px must be in window_px..8");
  if (!(weak_edge_sigmas >= 0 && weak_edge_sigmas <= 100)) return fail("weak_edge_sigmas must be in [0, 100]");
  if (!(noise_fit_floor_px > 0 && noise_fit_floor_px <= 10)) return fail("noise_fit_floor_px must be in (0, 10]");
  if (!(noise_fit_max_chi2 > 0)) return fail("noise_fit_max_chi2 must be > 0");
  if (!(noise_fit_max_sigma_stripes > 0)) return fail("noise_fit_max_sigma_stripes must be > 0");
  if (!(certain_bit_sigmas >= 0 && certain_bit_sigmas <= 100)) return fail("certain_bit_sigmas must be in [0, 100]");
  if (max_block_bits < 0 || max_block_bits > 8) return fail("max_block_bits must be in 0..8");
  if (!(systematic_fraction >= 0 && systematic_fraction < 1)) return fail("systematic_fraction must be in [0, 1)");
  if (stripe_average_px < 0 || stripe_average_px > 8) return fail("stripe_average_px must be in 0..8");
  return true;
}

// How far the coarsest bits (runs over interference_reference_max_run_stripes)
// swing against white - black under the own projector alone: the median,
// over pixels where the view's coarsest bit swings at least half of white -
// black (far from its edge), of the pixel's largest such swing over white -
// black. Without glare it is about 1; the lens's veiling glare takes a share
// of every pattern's contrast (on the kamino410 captures 0.93-0.96). 1
// without white and black frames, or without such bits.
template <typename T>
double EstimateCoarseSwing(const T* stack, int width, int height, const PatternSequence& sequence,
                           const SpaceCodeOptions& options, double full_scale) {
  const int white = sequence.FindRole(FrameRole::kWhite), black = sequence.FindRole(FrameRole::kBlack);
  if (white < 0 || black < 0) return 1.0;
  const std::size_t plane = std::size_t(width) * std::size_t(height);
  std::vector<float> ratios;
  for (const AxisCoding& axis : sequence.axes) {
    std::vector<std::pair<int, int>> bits;  // plain and inverse frame of each coarsest bit
    for (int bit = 0; bit < axis.code_bits; ++bit) {
      if (double(2L << bit) > options.interference_reference_max_run_stripes) {
        bits.push_back({sequence.FindCodeFrame(axis.axis, bit, false), sequence.FindCodeFrame(axis.axis, bit, true)});
      }
    }
    if (bits.empty()) continue;
    for (int y = 4; y < height; y += 8) {
      for (int x = 4; x < width; x += 8) {
        const std::size_t i = std::size_t(y) * std::size_t(width) + std::size_t(x);
        const double w = double(stack[std::size_t(white) * plane + i]), b = double(stack[std::size_t(black) * plane + i]);
        const double c = w - b;
        if (!(c >= std::max(8.0, 4 * options.min_contrast * full_scale))) continue;
        double largest = 0;
        for (const auto& [plain, inverse] : bits) {
          const double p = double(stack[std::size_t(plain) * plane + i]);
          const double d = inverse >= 0 ? std::abs(p - double(stack[std::size_t(inverse) * plane + i])) : std::abs(2 * p - w - b);
          largest = std::max(largest, d);
        }
        if (largest >= 0.5 * c) ratios.push_back(float(largest / c));
      }
    }
  }
  if (ratios.size() < 100) return 1.0;
  std::nth_element(ratios.begin(), ratios.begin() + std::ptrdiff_t(ratios.size() / 2), ratios.end());
  return std::min(1.0, double(ratios[ratios.size() / 2]));
}

double NoiseModel::Sigma(double level) const { return std::sqrt(read_dn2 + gain_dn * std::max(0.0, level)); }

namespace {

// One noise sample: the level L and a second difference's square over 6,
// whose expectation is the variance 2 a + g L of the difference it was taken
// of (pattern - inverse at L = pattern + inverse; pattern - white or pattern
// - black at L = their sum).
struct NoiseSample {
  float level, square;
};

// The noise sample of one bit at pixel i, from i and its neighbours either
// side `step` away along the stripes, where all three swing fully the same
// way (pattern - inverse), or are all lit or all dark (pattern - white,
// pattern - black, without inverses). False where they do not.
template <typename T>
bool NoiseSampleAt(const T* p, const T* q, const T* wf, const T* bf, std::size_t i, std::ptrdiff_t step,
                   NoiseSample* sample) {
  float value[3], level = 0;
  bool ok = true;
  if (q) {
    for (int k = 0; k < 3 && ok; ++k) {
      const std::size_t j = std::size_t(std::ptrdiff_t(i) + (k - 1) * step);
      const float pv = float(p[j]), qv = float(q[j]);
      const float d = pv - qv;
      const float swing = wf ? float(wf[j]) - float(bf[j]) : pv + qv;
      ok = swing >= 4.0f && (d >= 0.5f * swing || -d >= 0.5f * swing) && (k == 0 || (d > 0) == (value[0] > 0));
      value[k] = d;
      level += pv + qv;
    }
  } else {
    int lit = 0, dark = 0;
    for (int k = 0; k < 3; ++k) {
      const std::size_t j = std::size_t(std::ptrdiff_t(i) + (k - 1) * step);
      const float contrast = float(wf[j]) - float(bf[j]), above = float(p[j]) - float(bf[j]);
      lit += contrast >= 4.0f && above >= 0.8f * contrast;
      dark += contrast >= 4.0f && above <= 0.2f * contrast;
    }
    ok = lit == 3 || dark == 3;
    for (int k = 0; k < 3 && ok; ++k) {
      const std::size_t j = std::size_t(std::ptrdiff_t(i) + (k - 1) * step);
      const float reference = float(lit == 3 ? wf[j] : bf[j]);
      value[k] = float(p[j]) - reference;
      level += float(p[j]) + reference;
    }
  }
  if (!ok) return false;
  const float second = value[0] - 2.0f * value[1] + value[2];
  *sample = {level / 3.0f, second * second / 6.0f};
  return true;
}

// The noise samples of the stack: along the stripes of the four coarsest
// bits of each axis (the fewest edges), every 2nd column of every
// row_step-th row, in blocks of rows (in parallel, gathered in order):
// every 8th row, or fewer where that would give more than kMaxPositions
// samples to test (a few thousand per level bin are all the medians need; a
// 1.3 MP stack with two axes would otherwise spend a third of its fits'
// time here).
template <typename T>
std::vector<NoiseSample> NoiseSamples(const T* stack, int width, int height, const PatternSequence& sequence,
                                      const std::vector<ScanGeometry>& scan) {
  const int white = sequence.FindRole(FrameRole::kWhite), black = sequence.FindRole(FrameRole::kBlack);
  const std::size_t plane = std::size_t(width) * std::size_t(height);
  auto frame = [&](int index) { return stack + std::size_t(index) * plane; };
  constexpr std::int64_t kMaxPositions = 131072;
  std::int64_t bits_tested = 0;
  for (const AxisCoding& coding : sequence.axes) bits_tested += std::min(4, coding.code_bits);
  const std::int64_t positions = std::int64_t(std::max(0, height - 2) / 8 + 1) * (width / 2) * bits_tested;
  const int row_step = 8 * std::max(1, int((positions + kMaxPositions - 1) / kMaxPositions));
  const int blocks = (height + 63) / 64;
  std::vector<std::vector<NoiseSample>> found(static_cast<std::size_t>(blocks));
  tbb::parallel_for(0, blocks, [&](int block) {
    std::vector<NoiseSample>& out = found[std::size_t(block)];
    for (std::size_t a = 0; a < sequence.axes.size(); ++a) {
      const AxisCoding& coding = sequence.axes[a];
      // Along the stripes: across the axis's scan direction.
      const bool vertical = scan[a].along_rows;
      const std::ptrdiff_t step = vertical ? std::ptrdiff_t(width) : 1;
      for (int bit = std::max(0, coding.code_bits - 4); bit < coding.code_bits; ++bit) {
        const int plain = sequence.FindCodeFrame(coding.axis, bit, false);
        const int inverse = sequence.FindCodeFrame(coding.axis, bit, true);
        if (inverse < 0 && (white < 0 || black < 0)) continue;
        const T* p = frame(plain);
        const T* q = inverse >= 0 ? frame(inverse) : nullptr;
        const T* wf = white >= 0 ? frame(white) : nullptr;
        const T* bf = black >= 0 ? frame(black) : nullptr;
        for (int y = std::max(1, block * 64); y < std::min(height - 1, (block + 1) * 64); ++y) {
          if (y % row_step != 0) continue;
          for (int x = 1; x + 1 < width; x += 2) {
            const std::size_t i = std::size_t(y) * std::size_t(width) + std::size_t(x);
            NoiseSample sample;
            if (NoiseSampleAt(p, q, wf, bf, i, step, &sample)) out.push_back(sample);
          }
        }
      }
    }
  });
  std::vector<NoiseSample> samples;
  for (const std::vector<NoiseSample>& block : found) samples.insert(samples.end(), block.begin(), block.end());
  return samples;
}

// The noise model through the samples: the median per level bin (robust to
// the albedo's edges and the stripes' tilt), as a variance (the median of a
// chi^2 of one degree is 0.4549 of its mean), then var = 2 a + g L through
// the bins by weighted least squares.
NoiseModel FitNoiseModel(const std::vector<NoiseSample>& samples, double full_scale) {
  NoiseModel model;
  model.read_dn2 = 1.0 / 12.0;
  model.samples = std::int64_t(samples.size());
  constexpr int kBins = 32;
  std::vector<std::vector<float>> bins(kBins);
  const double top = 2.0 * full_scale;
  for (const NoiseSample& sample : samples) {
    const int bin = std::min(kBins - 1, std::max(0, int(double(sample.level) / top * kBins)));
    bins[std::size_t(bin)].push_back(sample.square);
  }
  double sw = 0, sl = 0, sv = 0, sll = 0, slv = 0;
  int used = 0;
  for (int bin = 0; bin < kBins; ++bin) {
    std::vector<float>& values = bins[std::size_t(bin)];
    if (values.size() < 50) continue;
    // A bin holding more than kMaxBin samples (a scene of one brightness)
    // takes its median over every stride-th of them.
    constexpr std::size_t kMaxBin = 32768;
    std::vector<float> subset;
    std::vector<float>* median_of = &values;
    if (values.size() > kMaxBin) {
      const std::size_t stride = (values.size() + kMaxBin - 1) / kMaxBin;
      for (std::size_t k = 0; k < values.size(); k += stride) subset.push_back(values[k]);
      median_of = &subset;
    }
    std::vector<float>& m = *median_of;
    std::nth_element(m.begin(), m.begin() + std::ptrdiff_t(m.size() / 2), m.end());
    const double variance = double(m[m.size() / 2]) / 0.4549;
    const double level = (bin + 0.5) * top / kBins;
    const double weight = double(values.size()) / std::max(1e-3, variance * variance);
    sw += weight;
    sl += weight * level;
    sv += weight * variance;
    sll += weight * level * level;
    slv += weight * level * variance;
    ++used;
  }
  if (used == 0) return model;
  double g = 0, a2 = sv / sw;
  const double det = sw * sll - sl * sl;
  if (used >= 2 && det > 1e-12 * sw * sw) {
    g = (sw * slv - sl * sv) / det;
    a2 = (sv - g * sl) / sw;
    if (g < 0) {
      g = 0;
      a2 = sv / sw;
    }
  }
  model.gain_dn = g;
  model.read_dn2 = std::max(1.0 / 12.0, a2 / 2.0);
  return model;
}

}  // namespace

template <typename T>
NoiseModel EstimateNoise(const T* stack, int width, int height, const PatternSequence& sequence,
                         const std::vector<ScanGeometry>& scan, double full_scale) {
  return FitNoiseModel(NoiseSamples(stack, width, height, sequence, scan), full_scale);
}

ScanGeometry ScanGeometryFor(const CameraModel& camera, const CameraModel& projector,
                             const Rigid3d& camera_from_projector, PatternAxis axis, double distance_mm) {
  const Rigid3d projector_from_camera = camera_from_projector.Inverse();
  const bool u = axis == PatternAxis::kU;
  auto coordinate = [&](const Eigen::Vector2d& pixel) {
    const Eigen::Vector3d ray = camera.PixelToRay(pixel);
    const Eigen::Vector3d point = projector_from_camera * (ray * (distance_mm / ray.z()));
    const Eigen::Vector2d p = projector.Project(point);
    return u ? p.x() : p.y();
  };
  const Eigen::Vector2d centre(camera.cx, camera.cy);
  const double c0 = coordinate(centre);
  const double dx = coordinate(centre + Eigen::Vector2d(1, 0)) - c0;
  const double dy = coordinate(centre + Eigen::Vector2d(0, 1)) - c0;
  ScanGeometry g;
  g.along_rows = std::abs(dx) >= std::abs(dy);
  g.sign = (g.along_rows ? dx : dy) >= 0 ? 1 : -1;
  g.projector_size = u ? projector.width : projector.height;
  return g;
}

namespace {

using space_code_detail::KernelAxis;
using space_code_detail::KernelOutput;
using space_code_detail::KernelPlan;
using space_code_detail::kMaxAxes;
using space_code_detail::kMaxBits;
using space_code_detail::kTileRows;
using space_code_detail::TileScratch;

template <typename T>
using TileFunction = void (*)(const KernelPlan&, const SpaceCodeOptions&, const T*, int, const TileScratch&,
                              const KernelOutput&, std::int64_t*);

struct InstructionSet {
  const char* name;
  bool (*runs_here)();
  TileFunction<std::uint8_t> u8;
  TileFunction<std::uint16_t> u16;
  TileFunction<std::uint8_t> Get(std::uint8_t*) const { return u8; }
  TileFunction<std::uint16_t> Get(std::uint16_t*) const { return u16; }
};

// Best first. The wider sets exist only in x86-64 builds (CMake defines
// POLESCAN_DECODE_X86_KERNELS when it compiles them).
const std::vector<InstructionSet>& InstructionSets() {
  static const std::vector<InstructionSet> sets = [] {
    std::vector<InstructionSet> s;
#ifdef POLESCAN_DECODE_X86_KERNELS
    s.push_back({"avx512", [] { return bool(__builtin_cpu_supports("x86-64-v4")); },
                 &space_code_detail::avx512::DecodeTile<std::uint8_t>, &space_code_detail::avx512::DecodeTile<std::uint16_t>});
    s.push_back({"avx2", [] { return bool(__builtin_cpu_supports("x86-64-v3")); },
                 &space_code_detail::avx2::DecodeTile<std::uint8_t>, &space_code_detail::avx2::DecodeTile<std::uint16_t>});
#endif
    s.push_back({"generic", [] { return true; }, &space_code_detail::generic::DecodeTile<std::uint8_t>,
                 &space_code_detail::generic::DecodeTile<std::uint16_t>});
    return s;
  }();
  return sets;
}

// One thread's buffers behind a TileScratch, sized for the largest tile.
struct ThreadBuffers {
  std::vector<std::uint16_t> code[kMaxAxes], confident[kMaxAxes], strong[kMaxAxes];
  std::vector<float> edge_t[kMaxAxes], edge_c[kMaxAxes], edge_var[kMaxAxes];
  std::vector<std::uint16_t> edge_bit[kMaxAxes];
  std::vector<std::uint8_t> axis_mask[kMaxAxes], axis_estimate[kMaxAxes], axis_reason[kMaxAxes];
  std::vector<std::int32_t> contrast, level;
  std::vector<std::uint8_t> mask;
  std::vector<std::int32_t> row_threshold, row_strong, row_coarse, row_d0, row_d1;
  std::vector<std::int16_t> row_threshold16, row_strong16, row_coarse16, row_d016, row_d116;
  std::vector<float> row_reference, row_alpha, row_mean_square;
  std::vector<std::int32_t> row_fit_flags;
  std::vector<std::uint8_t> row_bytes;
  TileScratch scratch;

  // Grows the buffers to the sizes asked (never shrinks them: a thread keeps
  // them from call to call, so that decoding view after view allocates and
  // first-touches nothing) and points the scratch at them. The kernel writes
  // every element it reads, so nothing needs clearing.
  void Prepare(int num_axes, std::size_t padded, std::size_t out_pixels, std::size_t row) {
    auto grow = [](auto& v, std::size_t size) {
      if (v.size() < size) v.resize(size);
      return v.data();
    };
    for (int a = 0; a < num_axes; ++a) {
      scratch.code[a] = grow(code[a], padded);
      scratch.confident[a] = grow(confident[a], padded);
      scratch.strong[a] = grow(strong[a], padded);
      scratch.edge_t[a] = grow(edge_t[a], padded);
      scratch.edge_c[a] = grow(edge_c[a], padded);
      scratch.edge_bit[a] = grow(edge_bit[a], padded);
      scratch.edge_var[a] = grow(edge_var[a], padded);
      scratch.axis_mask[a] = grow(axis_mask[a], out_pixels);
      scratch.axis_estimate[a] = grow(axis_estimate[a], out_pixels);
      scratch.axis_reason[a] = grow(axis_reason[a], out_pixels);
    }
    scratch.contrast = grow(contrast, padded);
    scratch.level = grow(level, padded);
    scratch.mask = grow(mask, padded);
    scratch.row_threshold = grow(row_threshold, row);
    scratch.row_strong = grow(row_strong, row);
    scratch.row_coarse = grow(row_coarse, row);
    scratch.row_d0 = grow(row_d0, row);
    scratch.row_d1 = grow(row_d1, row);
    scratch.row_threshold16 = grow(row_threshold16, row);
    scratch.row_strong16 = grow(row_strong16, row);
    scratch.row_coarse16 = grow(row_coarse16, row);
    scratch.row_d016 = grow(row_d016, row);
    scratch.row_d116 = grow(row_d116, row);
    scratch.row_reference = grow(row_reference, row);
    scratch.row_alpha = grow(row_alpha, row);
    scratch.row_mean_square = grow(row_mean_square, row);
    scratch.row_fit_flags = grow(row_fit_flags, row);
    scratch.row_bytes = grow(row_bytes, std::size_t(space_code_detail::kBytePlanes) * row);
  }
};

#include "polescan/decode/internal/space_code_pixel.inl"

// Masks valid pixel i for `reason` after the tiles (the result's arrays and counts).
void MaskAfterTiles(SpaceCodeResult* result, std::size_t i, RangeReason reason) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const RangeMask bit = MaskBitOf(reason);
  result->mask[i] = bit;
  result->estimate[i] = std::uint8_t(RangeEstimate::kNone);
  result->reason[i] = std::uint8_t(reason);
  for (std::vector<float>& axis : result->coordinate) axis[i] = nan;
  for (std::vector<float>& axis : result->residual_px) axis[i] = nan;
  --result->reason_count[0];
  ++result->reason_count[__builtin_ctz(unsigned(bit))];
}

// Calls f(i) for each pixel i in [begin, end) whose mask has any of `bits`,
// in order, skipping eight pixels at a time where none has.
template <typename F>
void ForEachMasked(const std::uint8_t* mask, std::size_t begin, std::size_t end, std::uint8_t bits, F&& f) {
  const std::uint64_t word_bits = std::uint64_t(bits) * 0x0101010101010101ull;
  std::size_t i = begin;
  for (; i + 8 <= end; i += 8) {
    std::uint64_t word;
    std::memcpy(&word, mask + i, 8);
    if (!(word & word_bits)) continue;
    for (std::size_t j = i; j < i + 8; ++j) {
      if (mask[j] & bits) f(j);
    }
  }
  for (; i < end; ++i) {
    if (mask[i] & bits) f(i);
  }
}

// One pixel's samples through the stack, for the scalar tests after the tiles.
template <typename T>
struct PixelSamples {
  const T* stack;
  const KernelPlan& plan;
  std::size_t i;
  std::int32_t operator()(int frame) const {
    return std::int32_t(stack[std::size_t(frame) * std::size_t(plan.width) * std::size_t(plan.height) + i]);
  }
  // White + black (or, without them, pattern + inverse of axis 0's bit 0),
  // the noise model's level, as the kernel's.
  std::int32_t Level() const {
    if (plan.has_white_black) return (*this)(plan.white) + (*this)(plan.black);
    return (*this)(plan.axes[0].plain[0]) + (*this)(plan.axes[0].inverse[0]);
  }
  // Pattern minus inverse, doubled (or 2 pattern - white - black without one).
  std::int32_t Difference2(const KernelAxis& axis, int bit) const {
    const std::int32_t p = (*this)(axis.plain[bit]);
    return axis.inverse[bit] >= 0 ? 2 * (p - (*this)(axis.inverse[bit])) : 2 * p - (*this)(plan.white) - (*this)(plan.black);
  }
};

// Calls f(j) for each 8-neighbour j of pixel i inside the image.
template <typename F>
void ForEachNeighbour(std::size_t i, int width, int height, F&& f) {
  const int y = int(i / std::size_t(width)), x = int(i % std::size_t(width));
  for (int dy = -1; dy <= 1; ++dy) {
    for (int dx = -1; dx <= 1; ++dx) {
      const int ny = y + dy, nx = x + dx;
      if ((dy != 0 || dx != 0) && ny >= 0 && ny < height && nx >= 0 && nx < width) {
        f(std::size_t(ny) * std::size_t(width) + std::size_t(nx));
      }
    }
  }
}

// The interference test of the kernel, again for one pixel i, with the given
// bounds (x 256) and, per axis, the projector coordinate that says which bits
// are far from their edges: whether some such bit swings short.
template <typename T>
bool SwingsShort(const T* stack, const KernelPlan& plan, const SpaceCodeOptions& options, std::size_t i,
                 const double* coordinates, std::int32_t medium_256, std::int32_t coarse_256) {
  const PixelSamples<T> sample{stack, plan, i};
  // Doubled swings (2 |p - q|, or |2 p - white - black|), as the kernel's.
  auto swing2 = [&](const KernelAxis& axis, int bit) {
    const std::int32_t d2 = sample.Difference2(axis, bit);
    return d2 < 0 ? -d2 : d2;
  };
  std::int32_t contrast = 0;
  if (plan.has_white_black) {
    contrast = sample(plan.white) - sample(plan.black);
  } else {
    for (int a = 0; a < plan.num_axes; ++a) {
      for (int bit = 0; bit < plan.axes[a].coding.code_bits; ++bit) contrast = std::max(contrast, swing2(plan.axes[a], bit) / 2);
    }
  }
  for (int a = 0; a < plan.num_axes; ++a) {
    const KernelAxis& axis = plan.axes[a];
    // The kernel's noise margin (SpaceCodeOptions::interference_noise_sigmas), the same float expression.
    const float variance = axis.noise_c0 + axis.noise_c1 * float(sample.Level());
    const std::int32_t noise_margin =
        std::int32_t(plan.interference_sigmas * __builtin_sqrtf(variance > 0.0f ? variance : 0.0f) + 0.5f);
    const std::int32_t coarse_margin = (axis.all_inverses ? 1 : 2) * noise_margin;
    const std::int32_t coarse_bound =
        coarse_256 > 0 ? std::max(0, ((coarse_256 * contrast + 255) >> 8) - coarse_margin) : 0;
    const double shifted = (coordinates[a] + 0.5 - axis.coding.offset_px) / axis.coding.stripe_width_px + 65536.0;
    auto word = [&](double v) {
      const std::int32_t stripe = std::int32_t(v) - 65536;
      return axis.gray ? stripe ^ (stripe >> 1) : stripe;
    };
    const double margin = options.interference_margin_stripes;
    const std::int32_t middle = word(shifted);
    const std::int32_t far = ~((word(shifted - margin) ^ middle) | (word(shifted + margin) ^ middle)) & axis.coarse_bits;
    std::int32_t reference2 = 0;
    for (int bit = 0; bit < axis.coding.code_bits; ++bit) {
      if ((axis.reference_bits >> bit) & 1) reference2 = std::max(reference2, swing2(axis, bit));
    }
    for (int bit = 0; bit < axis.coding.code_bits; ++bit) {
      if (!((far >> bit) & 1)) continue;
      // (As the kernel's: a doubled swing against twice a bound in |d|
      // units, or, for the coarsest bits, a fraction of the contrast, which
      // a full swing without an inverse reaches undoubled.)
      const bool medium = (axis.reference_bits >> bit) & 1;
      const std::int32_t medium_bound = std::max(0, ((medium_256 * (reference2 / 2) + 255) >> 8) - noise_margin);
      const std::int32_t bound2 = medium                      ? 2 * medium_bound
                                  : axis.inverse[bit] >= 0 ? 2 * coarse_bound
                                                              : coarse_bound;
      if (swing2(axis, bit) < bound2) return true;
    }
  }
  return false;
}

// A pixel's plain decode per axis (stripe centres, from the signs of its
// bits), for pixels the fit gave no coordinate.
template <typename T>
void PlainCoordinates(const T* stack, const KernelPlan& plan, std::size_t i, double* coordinates) {
  const PixelSamples<T> sample{stack, plan, i};
  for (int a = 0; a < plan.num_axes; ++a) {
    const KernelAxis& axis = plan.axes[a];
    std::uint32_t code = 0;
    for (int bit = 0; bit < axis.coding.code_bits; ++bit) code |= std::uint32_t(sample.Difference2(axis, bit) > 0) << bit;
    if (axis.gray) {
      for (int shift = 1; shift < 16; shift *= 2) code ^= code >> shift;
    }
    coordinates[a] = axis.coding.offset_px + (double(code) + 0.5) * axis.coding.stripe_width_px - 0.5;
  }
}

// SpaceCodeOptions::interference_grow_ratio. The seeds: the pixels the
// kernel marked interfered, and those it masked for another reason of the
// fit (unreliable, inconsistent) that the kernel's test, at their plain
// decode, finds interfered too. From them the mark spreads through valid
// 8-neighbours whose bits swing short of the looser bound, to the end of
// them (the set reached does not depend on the order of the search).
template <typename T>
void GrowInterference(const T* stack, const KernelPlan& plan, const SpaceCodeOptions& options,
                      SpaceCodeResult* result) {
  const int width = result->width, height = result->height;
  const std::int32_t grow_256 = std::int32_t(std::lround(options.interference_grow_ratio * 256));
  const std::int32_t coarse_grow_256 = std::int32_t(std::lround(options.interference_grow_ratio * plan.coarse_swing * 256));
  // The seeds, found per block of rows in parallel (testing one reads every
  // frame at the pixel), in pixel order.
  constexpr int kBlockRows = 32;
  const int blocks = (height + kBlockRows - 1) / kBlockRows;
  std::vector<std::vector<std::size_t>> seeds(static_cast<std::size_t>(blocks));
  const std::uint8_t* mask = result->mask.data();
  tbb::parallel_for(0, blocks, [&](int block) {
    const std::size_t begin = std::size_t(block) * kBlockRows * std::size_t(width);
    const std::size_t end = std::min(result->mask.size(), begin + std::size_t(kBlockRows) * std::size_t(width));
    double coordinates[kMaxAxes];
    const std::uint8_t* estimate = result->estimate.data();
    for (std::size_t i = begin; i < end; ++i) {
      if (mask[i] & kRangeInterfered) {
        seeds[std::size_t(block)].push_back(i);
        continue;
      }
      const bool fallback_valid = mask[i] == kRangeValid && estimate[i] >= std::uint8_t(RangeEstimate::kNoiseFit);
      if (!fallback_valid && !(mask[i] & (kRangeUnreliableBit | kRangeInconsistent))) continue;
      // A seed of another reason matters only next to a valid pixel.
      bool next_to_valid = false;
      ForEachNeighbour(i, width, height, [&](std::size_t j) { next_to_valid |= mask[j] == kRangeValid; });
      if (!next_to_valid) continue;
      if (fallback_valid) {
        for (int a = 0; a < plan.num_axes; ++a) coordinates[a] = result->coordinate[std::size_t(a)][i];
      } else {
        PlainCoordinates(stack, plan, i, coordinates);
      }
      if (SwingsShort(stack, plan, options, i, coordinates, plan.ratio_256, plan.coarse_ratio_256)) {
        seeds[std::size_t(block)].push_back(i);
      }
    }
  });
  std::vector<std::size_t> open;
  for (const std::vector<std::size_t>& found : seeds) open.insert(open.end(), found.begin(), found.end());
  // A fallback's valid pixel found interfered is masked too.
  for (std::size_t i : open) {
    if (result->mask[i] == kRangeValid) MaskAfterTiles(result, i, RangeReason::kInterfered);
  }
  double coordinates[kMaxAxes];
  while (!open.empty()) {
    const std::size_t i = open.back();
    open.pop_back();
    ForEachNeighbour(i, width, height, [&](std::size_t j) {
      if (result->mask[j] != kRangeValid) return;
      for (int a = 0; a < plan.num_axes; ++a) coordinates[a] = result->coordinate[std::size_t(a)][j];
      if (!SwingsShort(stack, plan, options, j, coordinates, grow_256, coarse_grow_256)) return;
      MaskAfterTiles(result, j, RangeReason::kInterfered);
      open.push_back(j);
    });
  }
}

// SpaceCodeOptions::interference_ratio, last: a valid pixel with an
// interfered pixel within window_px along an axis's scan line fitted edges of
// foreign-lit pixels, and is marked interfered too (found from the marks as
// they stand, then marked).
void SpreadInterferenceAlongScan(const KernelPlan& plan, int window, SpaceCodeResult* result) {
  const int width = result->width, height = result->height;
  std::vector<std::size_t> interfered;
  ForEachMasked(result->mask.data(), 0, result->mask.size(), kRangeInterfered,
                [&](std::size_t i) { interfered.push_back(i); });
  for (int a = 0; a < plan.num_axes; ++a) {
    const bool along_rows = plan.axes[a].scan.along_rows;
    for (std::size_t i : interfered) {
      const int y = int(i / std::size_t(width)), x = int(i % std::size_t(width));
      for (int k = -window; k <= window; ++k) {
        const int ny = along_rows ? y : y + k, nx = along_rows ? x + k : x;
        if (ny < 0 || ny >= height || nx < 0 || nx >= width) continue;
        const std::size_t j = std::size_t(ny) * std::size_t(width) + std::size_t(nx);
        if (result->mask[j] != kRangeValid) continue;
        MaskAfterTiles(result, j, RangeReason::kInterfered);
      }
    }
  }
}

// One row of MaskAmongFailures: flag[x] = 1 where the row's pixel is valid
// and at least `limit` of its 8 neighbours failed (bits 4..6). `sum` holds
// width + 2 bytes. (A function of plain arguments: byte stores may alias
// whatever a closure reaches, which would keep the loops scalar.)
void FlagAmongFailures(const std::uint8_t* __restrict above, const std::uint8_t* __restrict row,
                       const std::uint8_t* __restrict below, int width, std::uint8_t limit,
                       std::uint8_t* __restrict sum, std::uint8_t* __restrict flag) {
  static_assert((kRangeUnreliableBit | kRangeInconsistent | kRangeInterfered) == 0x70, "failure bits are 4..6");
  auto failed = [](std::uint8_t m) { return std::uint8_t(((m >> 4) | (m >> 5) | (m >> 6)) & 1); };
  // Failed pixels of the three rows per column, then over three columns
  // (the pixel itself, being valid, adds nothing).
  sum[0] = 0;
  sum[width + 1] = 0;
  for (int x = 0; x < width; ++x) sum[x + 1] = std::uint8_t(failed(above[x]) + failed(row[x]) + failed(below[x]));
  for (int x = 0; x < width; ++x) {
    flag[x] = std::uint8_t((row[x] == kRangeValid) & (std::uint8_t(sum[x] + sum[x + 1] + sum[x + 2]) >= limit));
  }
}

// A pixel's code word on one axis (the signs of its bits), as the kernel's.
template <typename T>
std::uint32_t PlainWord(const PixelSamples<T>& sample, const KernelAxis& axis) {
  std::uint32_t word = 0;
  for (int bit = 0; bit < axis.coding.code_bits; ++bit) word |= std::uint32_t(sample.Difference2(axis, bit) > 0) << bit;
  return word;
}

// The bits a pixel decodes with confidence on one axis (|d| at least
// bit_confidence of the contrast), as the kernel's.
template <typename T>
std::uint32_t ConfidentBits(const PixelSamples<T>& sample, const KernelPlan& plan, const KernelAxis& axis) {
  std::int32_t contrast = 0;
  if (plan.has_white_black) {
    contrast = sample(plan.white) - sample(plan.black);
  } else {
    for (int a = 0; a < plan.num_axes; ++a) {
      for (int bit = 0; bit < plan.axes[a].coding.code_bits; ++bit) {
        const std::int32_t d2 = sample.Difference2(plan.axes[a], bit);
        contrast = std::max(contrast, (d2 < 0 ? -d2 : d2) / 2);
      }
    }
  }
  const std::int32_t threshold = (plan.confidence_256 * contrast + 255) >> 8;
  std::uint32_t trusted = 0;
  for (int bit = 0; bit < axis.coding.code_bits; ++bit) {
    const std::int32_t d2 = sample.Difference2(axis, bit);
    const std::int32_t magnitude2 = d2 < 0 ? -d2 : d2;  // 2 |p - q|, or |2 p - white - black|
    if (magnitude2 >= 2 * threshold) trusted |= 1u << bit;
  }
  return trusted;
}

// Changes pixel i's mask after the tiles, keeping the result's counts per
// mask bit.
void SetMask(SpaceCodeResult* result, std::size_t i, std::uint8_t mask) {
  for (int bit = 0; bit < 7; ++bit) {
    result->reason_count[bit] += ((mask >> bit) & 1) - ((result->mask[i] >> bit) & 1);
  }
  result->mask[i] = mask;
}

// SpaceCodeOptions::failed_neighbours: finds the pixels from the masks and
// estimates as the tiles left them (a pixel with a fallback's estimate
// counts as failed), then takes their fits away: with fallbacks they are
// left to the codes (CodeFallback), without they are masked (so no pixel's
// verdict depends on another's).
void DemoteAmongFailures(int failed_neighbours, bool fallback, SpaceCodeResult* result) {
  const int width = result->width, height = result->height;
  // The sub-stripe verdicts: a valid pixel with a fallback's estimate as unreliable.
  const std::size_t n = result->mask.size();
  const std::unique_ptr<std::uint8_t[]> fits(new std::uint8_t[n]);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1 << 16), [&](const tbb::blocked_range<std::size_t>& range) {
    std::uint8_t* __restrict f = fits.get();
    const std::uint8_t* __restrict m = result->mask.data();
    const std::uint8_t* __restrict e = result->estimate.data();
    for (std::size_t i = range.begin(); i < range.end(); ++i) {
      const bool demote = m[i] == kRangeValid && e[i] >= std::uint8_t(RangeEstimate::kNoiseFit);
      f[i] = demote ? std::uint8_t(kRangeUnreliableBit) : m[i];
    }
  });
  const std::uint8_t* mask = fits.get();
  constexpr int kBlockRows = 64;
  const int blocks = (height + kBlockRows - 1) / kBlockRows;
  std::vector<std::vector<std::size_t>> found(static_cast<std::size_t>(blocks));
  tbb::parallel_for(0, blocks, [&](int block) {
    // (Rows beyond the image: zeros, which have no failure bit.)
    std::vector<std::uint8_t> sum(std::size_t(width) + 2), flag(std::size_t(width), 0), outside(std::size_t(width), 0);
    for (int y = block * kBlockRows; y < std::min(height, (block + 1) * kBlockRows); ++y) {
      const std::uint8_t* row = mask + std::size_t(y) * std::size_t(width);
      FlagAmongFailures(y > 0 ? row - width : outside.data(), row, y + 1 < height ? row + width : outside.data(), width,
                        std::uint8_t(failed_neighbours), sum.data(), flag.data());
      const std::size_t row_start = std::size_t(y) * std::size_t(width);
      ForEachMasked(flag.data(), 0, std::size_t(width), 1,
                    [&](std::size_t x) { found[std::size_t(block)].push_back(row_start + x); });
    }
  });
  for (const std::vector<std::size_t>& pixels : found) {
    for (std::size_t i : pixels) {
      MaskAfterTiles(result, i, RangeReason::kFailedNeighbours);
      if (fallback) {
        for (std::vector<std::uint8_t>& axis : result->axis_estimate) axis[i] = 0;
      }
    }
  }
}

// What the fits next to a pixel along one axis's scan line predict for its
// coordinate (CodeFallback): with fits within 8 pixels on both sides, the
// line through the nearest on either side; on one side only, the line
// through the nearest two there, with `slack` for the extrapolation. False
// without such fits, or where they are too far apart in code for one
// surface (a depth edge between them).
bool PredictFromFits(const SpaceCodeResult& result, const KernelAxis& axis, int a, int x, int y, double* predicted,
                     double* slack) {
  const int width = result.width, height = result.height;
  constexpr int kReach = 8;
  constexpr double kMaxStripesPerPixel = 8;
  const double w = axis.coding.stripe_width_px;
  const std::vector<float>& c = result.coordinate[std::size_t(a)];
  int found[2] = {0, 0}, distance[2][2] = {};
  double coordinate[2][2] = {};
  for (int side = 0; side < 2; ++side) {
    const int sign = side == 0 ? -1 : 1;
    for (int k = 1; k <= kReach && found[side] < 2; ++k) {
      const int nx = axis.scan.along_rows ? x + sign * k : x, ny = axis.scan.along_rows ? y : y + sign * k;
      if (nx < 0 || ny < 0 || nx >= width || ny >= height) break;
      const std::size_t j = std::size_t(ny) * std::size_t(width) + std::size_t(nx);
      if (result.mask[j] != kRangeValid || result.estimate[j] > std::uint8_t(RangeEstimate::kNoiseFit)) continue;
      distance[side][found[side]] = k;
      coordinate[side][found[side]] = c[j];
      ++found[side];
    }
  }
  if (found[0] > 0 && found[1] > 0) {
    const double span = double(distance[0][0] + distance[1][0]);
    if (std::abs(coordinate[1][0] - coordinate[0][0]) > span * kMaxStripesPerPixel * w) return false;
    *predicted = coordinate[0][0] + (coordinate[1][0] - coordinate[0][0]) * double(distance[0][0]) / span;
    *slack = 0;
    return true;
  }
  const int side = found[0] > 1 ? 0 : (found[1] > 1 ? 1 : -1);
  if (side < 0) return false;
  const double slope = (coordinate[side][0] - coordinate[side][1]) / double(distance[side][1] - distance[side][0]);
  if (std::abs(slope) > kMaxStripesPerPixel * w) return false;
  *predicted = coordinate[side][0] + slope * double(distance[side][0]);
  *slack = 0.5 * std::abs(slope) * double(distance[side][0]);
  return true;
}

// SpaceCodeOptions::fallback, step 2, the codes: for each pixel whose fits
// failed (or were taken away by failed_neighbours), each axis without a fit
// gets the centre of the block its bits give, read from the pixel alone or
// summed along the stripes (ReadPixelCode's two readings), with at most
// max_block_bits uncertain and every confident bit of the pixel's agreeing.
// Where fits next to it predict the coordinate (PredictFromFits), the
// reading nearer the prediction, accepted only within its block and a
// stripe of it: at a grazing rim or a silhouette the footprint mixes codes
// that the fits inward show to be wrong; elsewhere the reading with fewer
// uncertain bits. Not at the edge of the lit surface (InsideLitSurface),
// not where a swing falls short of the interference test's bound (with
// slot-mates its stricter one), and only with support from a neighbour
// (SupportCodes). Every decision is taken from the fits as they stand
// (DecideCode), then applied (ApplyCodeDecisions).

// One pixel's decision in the code fallback.
struct CodeDecision {
  std::size_t pixel;
  RangeReason failure;  // kNone: every axis has its coordinate
  RangeEstimate estimate;
  double coordinates[kMaxAxes];
  RangeEstimate axis_estimate[kMaxAxes];
  // Per code axis, the readings not chosen (the support test may take one
  // of them): coordinate and estimate, count.
  double other[kMaxAxes][3];
  RangeEstimate other_estimate[kMaxAxes][3];
  int others[kMaxAxes];
};

// Whether the code fallback decides pixel i: it failed only for few edges or
// an inconsistent fit (with two axes one may be either), or was taken away
// by failed_neighbours.
bool TakesCodeFallback(const std::uint8_t* mask, const std::uint8_t* reasons, std::size_t i) {
  const std::uint8_t m = mask[i];
  const RangeReason why = RangeReason(reasons[i]);
  return m != 0 && (m & ~(kRangeUnreliableBit | kRangeInconsistent)) == 0 &&
         (why == RangeReason::kFewEdges || why == RangeReason::kFitInconsistent ||
          why == RangeReason::kFailedNeighbours);
}

// Whether pixel (x, y) lies at the edge of the lit surface (InsideLitSurface
// over its 3 x 3 neighbourhood; beyond the image counts as low contrast),
// where a code cannot tell the surfaces apart.
bool AtLitSurfaceEdge(const SpaceCodeResult& result, const KernelPlan& plan, int x, int y) {
  const int width = result.width, height = result.height;
  std::uint8_t masks[9];
  std::int32_t contrasts[9];
  for (int dy = -1; dy <= 1; ++dy) {
    for (int dx = -1; dx <= 1; ++dx) {
      const int nx = x + dx, ny = y + dy, k = 3 * (dy + 1) + dx + 1;
      const bool in = nx >= 0 && ny >= 0 && nx < width && ny < height;
      const std::size_t j = std::size_t(ny) * std::size_t(width) + std::size_t(nx);
      masks[k] = in ? std::uint8_t(result.mask[j] & (kRangeLowContrast | kRangeSaturated))
                    : std::uint8_t(kRangeLowContrast);
      contrasts[k] = in ? std::int32_t(std::lround(double(result.contrast[j]) * plan.full_scale)) : 0;
    }
  }
  return !InsideLitSurface(masks + 4, contrasts + 4, 3);
}

// Whether foreign light was found within 2 pixels of (x, y): it fades out
// over some pixels, and codes cannot tell.
bool NearForeignLight(const SpaceCodeResult& result, int x, int y) {
  const int width = result.width, height = result.height;
  for (int dy = -2; dy <= 2; ++dy) {
    for (int dx = -2; dx <= 2; ++dx) {
      const int nx = x + dx, ny = y + dy;
      if (nx < 0 || ny < 0 || nx >= width || ny >= height) continue;
      if ((result.mask[std::size_t(ny) * std::size_t(width) + std::size_t(nx)] & kRangeInterfered) != 0) return true;
    }
  }
  return false;
}

// The code of axis a for a pixel without a fit on it: the best of its
// readings (see above), in decision->coordinates[a] and axis_estimate[a],
// with the others the support test may fall back on. Returns why it has
// none, else kNone.
template <typename T>
RangeReason DecideAxisCode(const T* stack, const KernelPlan& plan, const SpaceCodeOptions& options,
                           const SpaceCodeResult& result, const PixelSamples<T>& sample, int a, int x, int y,
                           CodeDecision* decision) {
  const int width = result.width, height = result.height;
  const KernelAxis& axis = plan.axes[a];
  const FallbackAxis fallback = FallbackAxisOf(plan, axis);
  const std::uint32_t own_word = PlainWord(sample, axis), trusted = ConfidentBits(sample, plan, axis);
  AveragedCode readings[3];
  int count = 0;
  readings[count++] = ReadAveragedCode(fallback, stack, width, height, x, y, 0, plan.white, plan.black, plan.min_contrast,
                                       int(plan.full_scale), plan.reject_saturated);
  if (plan.stripe_average > 0 && readings[0].uncertain > 0) {
    readings[count++] = ReadAveragedCode(fallback, stack, width, height, x, y, plan.stripe_average, plan.white, plan.black,
                                         plan.min_contrast, int(plan.full_scale), plan.reject_saturated);
  }
  double predicted = 0, slack = 0;
  const bool prediction = PredictFromFits(result, axis, a, x, y, &predicted, &slack);
  // With slot-mates, only a code the fits around it vouch for: their light
  // can hold codes that every other test passes.
  if (options.foreign_projectors && !prediction) return RangeReason::kFitInconsistent;
  int best = -1;
  double best_score = 0;
  bool any_weak_only = true;
  for (int r = 0; r < count; ++r) {
    const AveragedCode& reading = readings[r];
    if (reading.uncertain > plan.max_block_bits) continue;
    any_weak_only = false;
    if (!AgreesAboveBlock(reading.word, reading.uncertain, own_word, trusted)) continue;
    const double centre = BlockCentre(fallback, reading.word, reading.uncertain);
    const double score = prediction ? std::abs(centre - predicted) : double(reading.uncertain);
    if (best < 0 || score < best_score) {
      best = r;
      best_score = score;
    }
  }
  // With fits around it, the pixel's plain code (every bit by its sign, the
  // whole-stripe decode's) is a third reading: the fits vouch for it where
  // it lies within a stripe of their prediction.
  if (prediction) {
    const AveragedCode plain{own_word, 0};
    const double centre = BlockCentre(fallback, own_word, 0);
    if ((best < 0 || std::abs(centre - predicted) < best_score) &&
        std::abs(centre - predicted) <= 1.5 * axis.coding.stripe_width_px + slack) {
      readings[count] = plain;
      best = count++;
      best_score = std::abs(centre - predicted);
    }
  }
  if (best < 0) return any_weak_only ? RangeReason::kWeakBits : RangeReason::kFitInconsistent;
  const AveragedCode& reading = readings[best];
  const double centre = BlockCentre(fallback, reading.word, reading.uncertain);
  const double half = reading.uncertain == 0 ? 0.5 : double(1u << (reading.uncertain - 1));
  if (prediction && std::abs(centre - predicted) > (half + 1.5) * axis.coding.stripe_width_px + slack) {
    return RangeReason::kFitInconsistent;
  }
  decision->coordinates[a] = centre;
  decision->axis_estimate[a] = reading.uncertain == 0 ? RangeEstimate::kStripeCode : RangeEstimate::kBlockCode;
  // The others, and the plain code where it is not among them, for the support test.
  bool plain_listed = false;
  int& others = decision->others[a];
  for (int r = 0; r < count; ++r) {
    plain_listed |= readings[r].uncertain == 0 && readings[r].word == own_word;
    if (r == best || readings[r].uncertain > plan.max_block_bits ||
        !AgreesAboveBlock(readings[r].word, readings[r].uncertain, own_word, trusted)) {
      continue;
    }
    decision->other[a][others] = BlockCentre(fallback, readings[r].word, readings[r].uncertain);
    decision->other_estimate[a][others++] =
        readings[r].uncertain == 0 ? RangeEstimate::kStripeCode : RangeEstimate::kBlockCode;
  }
  if (!plain_listed && others < 3) {
    decision->other[a][others] = BlockCentre(fallback, own_word, 0);
    decision->other_estimate[a][others++] = RangeEstimate::kStripeCode;
  }
  return RangeReason::kNone;
}

// The code fallback's decision for pixel i, from the fits as they stand:
// each axis keeps its fit or gets a code (DecideAxisCode), and the codes
// pass the interference test the fits pass; with slot-mates at the stricter
// bound grow_256 (interference_grow_ratio x 256): a pixel whose fits
// failed near foreign light most likely has some.
template <typename T>
CodeDecision DecideCode(const T* stack, const KernelPlan& plan, const SpaceCodeOptions& options,
                        const SpaceCodeResult& result, std::size_t i, std::int32_t grow_256) {
  const int width = result.width;
  const int x = int(i % std::size_t(width)), y = int(i / std::size_t(width));
  CodeDecision decision{i, RangeReason::kNone, RangeEstimate::kStripeCode, {}, {}, {}, {}, {}};
  if (AtLitSurfaceEdge(result, plan, x, y)) {
    decision.failure = RangeReason::kSurfaceEdge;
    return decision;
  }
  if (options.foreign_projectors && NearForeignLight(result, x, y)) {
    decision.failure = RangeReason::kInterfered;
    return decision;
  }
  const PixelSamples<T> sample{stack, plan, i};
  for (int a = 0; a < plan.num_axes && decision.failure == RangeReason::kNone; ++a) {
    const std::size_t axis_index = std::size_t(a);
    if (result.axis_estimate[axis_index][i] != 0) {
      decision.coordinates[a] = result.coordinate[axis_index][i];
      decision.estimate = std::max(decision.estimate, RangeEstimate(result.axis_estimate[axis_index][i]));
      continue;
    }
    decision.failure = DecideAxisCode(stack, plan, options, result, sample, a, x, y, &decision);
    if (decision.failure == RangeReason::kNone) decision.estimate = std::max(decision.estimate, decision.axis_estimate[a]);
  }
  if (decision.failure == RangeReason::kNone && options.interference_ratio > 0) {
    const bool slot_mates = grow_256 > 0;
    const std::int32_t coarse_grow_256 = std::int32_t(std::lround(double(grow_256) * plan.coarse_swing));
    if (SwingsShort(stack, plan, options, i, decision.coordinates, slot_mates ? grow_256 : plan.ratio_256,
                    slot_mates ? coarse_grow_256 : plan.coarse_ratio_256)) {
      decision.failure = RangeReason::kInterfered;
    }
  }
  return decision;
}

// How far a point of the given estimate may lie from the truth along axis
// a: half its block for a code, nothing for a fit.
double HalfBlock(const KernelPlan& plan, RangeEstimate estimate, int a) {
  const double w = plan.axes[a].coding.stripe_width_px;
  if (estimate == RangeEstimate::kStripeCode) return 0.5 * w;
  if (estimate == RangeEstimate::kBlockCode) return double(1 << std::max(0, plan.max_block_bits - 1)) * w;
  return 0.0;  // a fit
}

// Whether some pixel within 2 of (x, y) holds a point (a fit, or a code
// decided: code_estimate) that agrees with coordinate c of axis a, within
// both their blocks and 4 stripes (what the surface's slope moves a
// neighbour by).
bool CodeSupported(const KernelPlan& plan, const SpaceCodeResult& result, const std::vector<std::uint8_t>& code_estimate,
                   int x, int y, int a, double c, RangeEstimate estimate) {
  const int width = result.width, height = result.height;
  constexpr int kReach = 2;
  for (int dy = -kReach; dy <= kReach; ++dy) {
    for (int dx = -kReach; dx <= kReach; ++dx) {
      const int nx = x + dx, ny = y + dy;
      if ((dx == 0 && dy == 0) || nx < 0 || ny < 0 || nx >= width || ny >= height) continue;
      const std::size_t j = std::size_t(ny) * std::size_t(width) + std::size_t(nx);
      const bool fit = result.mask[j] == kRangeValid && result.estimate[j] <= std::uint8_t(RangeEstimate::kNoiseFit);
      if (!fit && code_estimate[j] == 0) continue;
      const RangeEstimate neighbour = fit ? RangeEstimate::kFineFit : RangeEstimate(code_estimate[j]);
      const double tolerance =
          HalfBlock(plan, estimate, a) + HalfBlock(plan, neighbour, a) + 4 * plan.axes[a].coding.stripe_width_px;
      if (std::abs(c - double(result.coordinate[std::size_t(a)][j])) <= tolerance) return true;
    }
  }
  return false;
}

// The code fallback's support test: on each axis a code needs a neighbour
// that agrees with it (CodeSupported); where the reading chosen has none,
// another of the pixel's readings that has one (its plain code among them)
// is taken. On the lens's glare around a bright subject, where a background
// without surface just passes min_contrast, every pixel reads a code of its
// own (on the paper's rig looking at a torso-sized ellipsoid in the dark,
// 123 such points, 19 with this test; on the kamino410 captures it takes
// 0.1-0.4% of the pixels the whole-stripe decode gets right, most of them
// codes far off). The codes decided wait in the result's coordinates, which
// hold NaN at every pixel a code is decided for until the decisions are
// applied.
void SupportCodes(const KernelPlan& plan, std::vector<std::vector<CodeDecision>>* decided, SpaceCodeResult* result) {
  const int width = result->width;
  std::vector<std::uint8_t> code_estimate(result->mask.size(), 0);  // per pixel: the coarser axis's decided code
  for (const std::vector<CodeDecision>& list : *decided) {
    for (const CodeDecision& decision : list) {
      if (decision.failure != RangeReason::kNone) continue;
      code_estimate[decision.pixel] = std::uint8_t(decision.estimate);
      for (int a = 0; a < plan.num_axes; ++a) {
        result->coordinate[std::size_t(a)][decision.pixel] = float(decision.coordinates[a]);
      }
    }
  }
  const SpaceCodeResult& pending = *result;
  tbb::parallel_for(0, int(decided->size()), [&](int block) {
    for (CodeDecision& decision : (*decided)[std::size_t(block)]) {
      if (decision.failure != RangeReason::kNone) continue;
      const std::size_t i = decision.pixel;
      const int x = int(i % std::size_t(width)), y = int(i / std::size_t(width));
      decision.estimate = RangeEstimate::kStripeCode;
      for (int a = 0; a < plan.num_axes && decision.failure == RangeReason::kNone; ++a) {
        if (pending.axis_estimate[std::size_t(a)][i] != 0) {
          decision.axis_estimate[a] = RangeEstimate(pending.axis_estimate[std::size_t(a)][i]);
          decision.estimate = std::max(decision.estimate, decision.axis_estimate[a]);
          continue;
        }
        if (!CodeSupported(plan, pending, code_estimate, x, y, a, decision.coordinates[a], decision.axis_estimate[a])) {
          int found = -1;
          for (int k = 0; k < decision.others[a] && found < 0; ++k) {
            if (CodeSupported(plan, pending, code_estimate, x, y, a, decision.other[a][k],
                              decision.other_estimate[a][k])) {
              found = k;
            }
          }
          if (found < 0) {
            decision.failure = RangeReason::kFitInconsistent;
            break;
          }
          decision.coordinates[a] = decision.other[a][found];
          decision.axis_estimate[a] = decision.other_estimate[a][found];
        }
        decision.estimate = std::max(decision.estimate, decision.axis_estimate[a]);
      }
    }
  });
}

// The code fallback's decisions applied: a failure masks the pixel for its
// reason, a code makes it valid with the code's coordinate on each axis
// without a fit.
void ApplyCodeDecisions(const KernelPlan& plan, const std::vector<std::vector<CodeDecision>>& decided,
                        SpaceCodeResult* result) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (const std::vector<CodeDecision>& list : decided) {
    for (const CodeDecision& decision : list) {
      const std::size_t i = decision.pixel;
      if (decision.failure != RangeReason::kNone) {
        SetMask(result, i, MaskBitOf(decision.failure));
        result->reason[i] = std::uint8_t(decision.failure);
        for (std::vector<float>& axis : result->coordinate) axis[i] = nan;
        for (std::vector<float>& axis : result->residual_px) axis[i] = nan;
        continue;
      }
      SetMask(result, i, kRangeValid);
      result->estimate[i] = std::uint8_t(decision.estimate);
      for (int a = 0; a < plan.num_axes; ++a) {
        const std::size_t axis = std::size_t(a);
        if (result->axis_estimate[axis][i] == 0) {
          result->coordinate[axis][i] = float(decision.coordinates[a]);
          result->residual_px[axis][i] = nan;
          result->axis_estimate[axis][i] = std::uint8_t(decision.axis_estimate[a]);
        }
      }
    }
  }
}

template <typename T>
void CodeFallback(const T* stack, const KernelPlan& plan, const SpaceCodeOptions& options, SpaceCodeResult* result) {
  const int width = result->width, height = result->height;
  const std::int32_t grow_256 = options.foreign_projectors && options.interference_ratio > 0
                                    ? std::int32_t(std::lround(std::max(options.interference_grow_ratio,
                                                                        options.interference_ratio) * 256))
                                    : 0;
  const std::uint8_t* const mask = result->mask.data();
  const std::uint8_t* const reasons = result->reason.data();
  constexpr int kBlockRows = 32;
  const int blocks = (height + kBlockRows - 1) / kBlockRows;
  std::vector<std::vector<CodeDecision>> decided(static_cast<std::size_t>(blocks));
  tbb::parallel_for(0, blocks, [&](int block) {
    const std::size_t first = std::size_t(block) * kBlockRows * std::size_t(width);
    const std::size_t last = std::min(std::size_t(height), std::size_t(block + 1) * kBlockRows) * std::size_t(width);
    ForEachMasked(mask, first, last, kRangeUnreliableBit | kRangeInconsistent, [&](std::size_t i) {
      if (TakesCodeFallback(mask, reasons, i)) {
        decided[std::size_t(block)].push_back(DecideCode(stack, plan, options, *result, i, grow_256));
      }
    });
  });
  SupportCodes(plan, &decided, result);
  ApplyCodeDecisions(plan, decided, result);
  // Left to clear: an axis's fit on a pixel whose other axis failed for a
  // reason no code follows (with one axis there is none).
  if (plan.num_axes > 1) {
    const float nan = std::numeric_limits<float>::quiet_NaN();
    ForEachMasked(mask, 0, result->mask.size(), std::uint8_t(~kRangeValid), [&](std::size_t i) {
      for (std::vector<float>& axis : result->coordinate) axis[i] = nan;
      for (std::vector<float>& axis : result->residual_px) axis[i] = nan;
      for (std::vector<std::uint8_t>& axis : result->axis_estimate) axis[i] = 0;
    });
  }
}

// Checks the decode's inputs: bad options, sequence or image size are the
// caller's (InputError), a scan geometry missing is ours.
void CheckDecodeInputs(int width, int height, const PatternSequence& sequence, const std::vector<ScanGeometry>& scan,
                       const SpaceCodeOptions& options) {
  std::string why;
  if (!options.Check(&why)) throw InputError("space-code decode options: " + why);
  if (const std::string problem = sequence.Validate(); !problem.empty()) {
    throw InputError("space-code decode: sequence: " + problem);
  }
  if (scan.size() != sequence.axes.size()) throw InternalError("space-code decode: one scan geometry per axis needed");
  if (sequence.axes.size() > std::size_t(kMaxAxes)) throw InputError("space-code decode: more than two coded axes");
  if (width < 2 || height < 2) throw InputError("space-code decode: image smaller than 2 x 2");
}

// The instruction set named (empty: the best one this CPU runs).
const InstructionSet& ChooseInstructionSet(const std::string& name) {
  for (const InstructionSet& candidate : InstructionSets()) {
    if (!candidate.runs_here()) continue;
    if (name.empty() || name == candidate.name) return candidate;
  }
  throw InputError("space-code decode: instruction set \"" + name + "\" is not available here");
}

// Coded axis a prepared for the kernel: its frames, the noise of its d, the
// stripes the projector can show, and the interference test's bits.
KernelAxis PrepareAxis(const PatternSequence& sequence, const ScanGeometry& scan, const SpaceCodeOptions& options,
                       const NoiseModel& noise, int a) {
  KernelAxis axis;
  axis.coding = sequence.axes[std::size_t(a)];
  axis.scan = scan;
  if (axis.coding.code_bits > kMaxBits) throw InputError("space-code decode: more than 16 code bits on an axis");
  for (int bit = 0; bit < axis.coding.code_bits; ++bit) {
    axis.plain[bit] = sequence.FindCodeFrame(axis.coding.axis, bit, false);
    axis.inverse[bit] = sequence.FindCodeFrame(axis.coding.axis, bit, true);
  }
  axis.gray = sequence.frames[std::size_t(axis.plain[0])].role == FrameRole::kGrayCode;
  axis.all_inverses = true;
  for (int bit = 0; bit < axis.coding.code_bits; ++bit) axis.all_inverses = axis.all_inverses && axis.inverse[bit] >= 0;
  // The variance of the axis's d (pattern - inverse: 2 a + g L; pattern
  // - (white + black) / 2, at a pattern half the time lit: 1.5 a + 0.75 g L).
  axis.noise_c0 = float(axis.all_inverses ? 2 * noise.read_dn2 : 1.5 * noise.read_dn2);
  axis.noise_c1 = float(axis.all_inverses ? noise.gain_dn : 0.75 * noise.gain_dn);
  axis.possible_stripes = 1L << axis.coding.code_bits;
  if (axis.scan.projector_size > 0) {
    const double extent = (axis.scan.projector_size - axis.coding.offset_px) / axis.coding.stripe_width_px;
    axis.possible_stripes = std::min(axis.possible_stripes, long(std::ceil(extent)));
  }
  // The interference test's bits: those whose runs (2^(bit+1) stripes)
  // exceed twice its margin; the medium ones among them give the reference.
  axis.coarse_bits = 0;
  axis.reference_bits = 0;
  for (int bit = 0; options.interference_ratio > 0 && bit < axis.coding.code_bits; ++bit) {
    const double run = double(2L << bit);
    if (run > 2 * options.interference_margin_stripes) {
      axis.coarse_bits |= 1 << bit;
      if (run <= options.interference_reference_max_run_stripes) axis.reference_bits |= 1 << bit;
    }
  }
  return axis;
}

// What the kernel follows: the options in the units of its loops (samples,
// x 256 fixed point, squares), the view's coarse swing and the stack's
// noise (estimated here, also returned in *noise), the tiles' halo and
// padding, and each axis (PrepareAxis).
template <typename T>
KernelPlan MakeKernelPlan(const T* stack, int width, int height, const PatternSequence& sequence, double full_scale,
                          const std::vector<ScanGeometry>& scan, const SpaceCodeOptions& options, NoiseModel* noise) {
  KernelPlan plan;
  plan.width = width;
  plan.height = height;
  plan.white = sequence.FindRole(FrameRole::kWhite);
  plan.black = sequence.FindRole(FrameRole::kBlack);
  plan.has_white_black = plan.white >= 0 && plan.black >= 0;
  plan.num_axes = int(sequence.axes.size());
  plan.full_scale = full_scale;
  plan.min_contrast = int(std::ceil(options.min_contrast * full_scale - 1e-9));
  plan.inverse_full_scale = float(1.0 / full_scale);
  plan.confidence_256 = std::int32_t(std::lround(options.bit_confidence * 256));
  plan.ratio_256 = std::int32_t(std::lround(options.interference_ratio * 256));
  // (The coarsest bits' bound is white - black scaled by how far they swing
  // in this view: the optics' glare takes the same share everywhere.)
  plan.coarse_swing = options.foreign_projectors && options.sub_stripe && options.interference_ratio > 0
                          ? EstimateCoarseSwing(stack, width, height, sequence, options, full_scale)
                          : 1.0;
  plan.coarse_ratio_256 = options.foreign_projectors
                              ? std::int32_t(std::lround(options.interference_coarse_ratio * plan.coarse_swing * 256))
                              : 0;
  plan.step_factor = float(options.edge_min_step * 0.5);
  *noise =
      options.sub_stripe ? EstimateNoise(stack, width, height, sequence, scan, full_scale) : NoiseModel{1.0 / 12.0, 0, 0};
  plan.noise_a = noise->read_dn2;
  plan.noise_g = noise->gain_dn;
  plan.fallback = options.fallback && options.sub_stripe;
  plan.fallback_window = options.fallback_window_px;
  plan.weak_k2 = float(options.weak_edge_sigmas * options.weak_edge_sigmas);
  plan.certain_k2 = float(options.certain_bit_sigmas * options.certain_bit_sigmas);
  plan.max_block_bits = options.max_block_bits;
  plan.systematic_fraction = options.systematic_fraction;
  plan.stripe_average = options.stripe_average_px;
  plan.reject_saturated = options.reject_saturated;
  plan.noise_fit_max_chi2 = float(options.noise_fit_max_chi2);
  plan.noise_fit_floor_var = float(options.noise_fit_floor_px * options.noise_fit_floor_px);
  plan.noise_fit_max_sigma = float(options.noise_fit_max_sigma_stripes);
  plan.interference_sigmas = float(options.interference_noise_sigmas);
  plan.halo = std::max({options.window_px, options.wide_window_px, plan.fallback ? options.fallback_window_px : 0}) + 1;
  plan.pad = plan.halo;
  plan.pitch = width + 2 * plan.pad;
  for (int a = 0; a < plan.num_axes; ++a) plan.axes[a] = PrepareAxis(sequence, scan[std::size_t(a)], options, *noise, a);
  return plan;
}

// Sizes the result's arrays for the plan's image and axes, and points the
// kernel's output at them.
KernelOutput PrepareResult(const KernelPlan& plan, const NoiseModel& noise, SpaceCodeResult* result) {
  const std::size_t n = std::size_t(plan.width) * std::size_t(plan.height);
  result->width = plan.width;
  result->height = plan.height;
  result->contrast.resize(n);
  result->mask.resize(n);
  result->estimate.resize(n);
  result->reason.resize(n);
  result->noise = noise;
  result->coordinate.resize(std::size_t(plan.num_axes));
  result->residual_px.resize(std::size_t(plan.num_axes));
  result->axis_estimate.resize(std::size_t(plan.num_axes));
  KernelOutput out;
  for (int a = 0; a < plan.num_axes; ++a) {
    const std::size_t axis = std::size_t(a);
    result->coordinate[axis].resize(n);
    result->residual_px[axis].resize(n);
    result->axis_estimate[axis].resize(n);
    out.coordinate[a] = result->coordinate[axis].data();
    out.residual[a] = result->residual_px[axis].data();
    out.axis_estimate[a] = result->axis_estimate[axis].data();
  }
  out.contrast = result->contrast.data();
  out.mask = result->mask.data();
  out.estimate = result->estimate.data();
  out.reason = result->reason.data();
  return out;
}

// Every tile through the kernel, shared out among the threads, and the
// pixels per mask reason summed in tile order (the same at any thread count).
template <typename T>
void DecodeTiles(TileFunction<T> decode_tile, const T* stack, const KernelPlan& plan, const SpaceCodeOptions& options,
                 const KernelOutput& out, SpaceCodeResult* result) {
  const int width = plan.width, height = plan.height;
  const int tiles = (height + kTileRows - 1) / kTileRows;
  const int most_rows = std::min(height, kTileRows + 2 * plan.halo);
  const std::size_t padded = std::size_t(most_rows + 2 * plan.pad) * std::size_t(plan.pitch);
  const std::size_t out_pixels = std::size_t(kTileRows) * std::size_t(width);
  std::vector<std::array<std::int64_t, 7>> tile_counts(std::size_t(tiles), std::array<std::int64_t, 7>{});
  tbb::parallel_for(tbb::blocked_range<int>(0, tiles, 1), [&](const tbb::blocked_range<int>& tile_range) {
    // Each thread's buffers outlive the call (see ThreadBuffers::Prepare).
    static thread_local ThreadBuffers buffers;
    buffers.Prepare(plan.num_axes, padded, out_pixels, std::size_t(width));
    for (int tile = tile_range.begin(); tile != tile_range.end(); ++tile) {
      decode_tile(plan, options, stack, tile, buffers.scratch, out, tile_counts[std::size_t(tile)].data());
    }
  });
  for (int bit = 0; bit < 7; ++bit) result->reason_count[bit] = 0;
  for (const auto& counts : tile_counts) {
    for (int bit = 0; bit < 7; ++bit) result->reason_count[bit] += counts[std::size_t(bit)];
  }
}

}  // namespace

std::vector<std::string> DecodeInstructionSets() {
  std::vector<std::string> names;
  for (const InstructionSet& set : InstructionSets()) {
    if (set.runs_here()) names.push_back(set.name);
  }
  return names;
}

// The tiles first; then, on the whole image, the passes that need pixels
// beyond a tile: interference grown and spread (with slot-mates), fits
// taken away among failures (failed_neighbours), and the code fallback.
template <typename T>
void DecodeSpaceCodeInto(const T* stack, int width, int height, const PatternSequence& sequence, double full_scale,
                         const std::vector<ScanGeometry>& scan, const SpaceCodeOptions& options,
                         SpaceCodeResult* result_out, const std::string& instruction_set) {
  CheckDecodeInputs(width, height, sequence, scan, options);
  const TileFunction<T> decode_tile = ChooseInstructionSet(instruction_set).Get(static_cast<T*>(nullptr));
  NoiseModel noise;
  const KernelPlan plan = MakeKernelPlan(stack, width, height, sequence, full_scale, scan, options, &noise);
  SpaceCodeResult& result = *result_out;
  const KernelOutput out = PrepareResult(plan, noise, &result);
  DecodeTiles(decode_tile, stack, plan, options, out, &result);
  if (options.sub_stripe && options.foreign_projectors && options.interference_ratio > 0 &&
      options.interference_grow_ratio > 0) {
    GrowInterference(stack, plan, options, &result);
    SpreadInterferenceAlongScan(plan, options.window_px, &result);
  }
  if (options.sub_stripe && options.failed_neighbours > 0) {
    DemoteAmongFailures(options.failed_neighbours, plan.fallback, &result);
  }
  if (plan.fallback) CodeFallback(stack, plan, options, &result);
  result.valid_pixels = result.reason_count[0];
}

template <typename T>
SpaceCodeResult DecodeSpaceCode(const T* stack, int width, int height, const PatternSequence& sequence,
                                double full_scale, const std::vector<ScanGeometry>& scan,
                                const SpaceCodeOptions& options) {
  SpaceCodeResult result;
  DecodeSpaceCodeInto(stack, width, height, sequence, full_scale, scan, options, &result);
  return result;
}

#define POLESCAN_INSTANTIATE_DECODE(T)                                                                             \
  template NoiseModel EstimateNoise<T>(const T*, int, int, const PatternSequence&, const std::vector<ScanGeometry>&, \
                                       double);                                                                     \
  template SpaceCodeResult DecodeSpaceCode<T>(const T*, int, int, const PatternSequence&, double,                 \
                                              const std::vector<ScanGeometry>&, const SpaceCodeOptions&);         \
  template void DecodeSpaceCodeInto<T>(const T*, int, int, const PatternSequence&, double,                        \
                                       const std::vector<ScanGeometry>&, const SpaceCodeOptions&, SpaceCodeResult*, \
                                       const std::string&);
POLESCAN_INSTANTIATE_DECODE(std::uint8_t)
POLESCAN_INSTANTIATE_DECODE(std::uint16_t)
#undef POLESCAN_INSTANTIATE_DECODE

}  // namespace polescan
