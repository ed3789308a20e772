#include "polescan/decode/space_code.h"

#include <algorithm>
#include <array>
#include <cstring>
#include <cmath>
#include <limits>
#include <type_traits>

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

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
  if (!(interference_max_run_stripes > 2 * interference_margin_stripes)) {
    return fail("interference_max_run_stripes must exceed twice interference_margin_stripes");
  }
  if (!(interference_margin_stripes >= 1 && interference_margin_stripes <= 1000)) {
    return fail("interference_margin_stripes must be in [1, 1000]");
  }
  return true;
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

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

inline std::uint32_t GrayToBinary(std::uint32_t gray) {
  gray ^= gray >> 1;
  gray ^= gray >> 2;
  gray ^= gray >> 4;
  gray ^= gray >> 8;
  return gray;
}

// One coded axis, prepared: where its frames are and how its stripes map.
struct AxisPlan {
  AxisCoding coding;
  bool gray = true;
  std::vector<int> plain, inverse;  // frame per bit (inverse -1 when absent)
  ScanGeometry scan;
  long possible_stripes = 0;  // stripes whose first pixel is inside the projector
};

// Per-thread buffers of one tile of rows with its halo, padded by `pad`
// pixels on every side so that window loops need no bounds checks (padding
// pixels carry a nonzero mask and no edges). Index (r, x) of the tile is
// (r + pad) * pitch + x + pad.
struct TileBuffers {
  std::vector<std::vector<std::int32_t>> code, confident;  // per axis: code word, bits trusted on their own
  std::vector<std::vector<std::int32_t>> strong;            // per axis: bits at full contrast (|d| >= ratio x contrast)
  std::vector<std::int32_t> contrast;                       // white - black in samples
  std::vector<std::uint8_t> mask;                           // pixel-level reasons
  // Per axis: the edge in the interval from this pixel to the next one along
  // the scan line (position in [0, 1], negative: none) and its projector coordinate.
  std::vector<std::vector<float>> edge_t, edge_c;
  std::vector<std::vector<float>> coordinate, residual;  // per axis, output rows of the tile (unpadded)
  std::vector<std::vector<std::uint8_t>> axis_mask;
  // Row scratch of the vector loops.
  std::vector<std::int32_t> row_threshold, row_strong, row_bit, row_s0;
  std::vector<float> row_v0, row_v1;
  std::vector<int> slow;          // output pixels needing the robust refit
  std::vector<double> ft, fc;     // the robust refit's gathered edges
};

// Sets the padding (pad rows above and below, pad columns either side) of a
// tile buffer of `rows` x `cols` interior pixels.
template <typename V>
void FillPadding(std::vector<V>& buffer, int rows, int cols, int pad, V value) {
  const std::size_t pitch = std::size_t(cols + 2 * pad);
  std::fill(buffer.begin(), buffer.begin() + std::ptrdiff_t(std::size_t(pad) * pitch), value);
  std::fill(buffer.end() - std::ptrdiff_t(std::size_t(pad) * pitch), buffer.end(), value);
  for (int r = 0; r < rows; ++r) {
    const std::size_t row = std::size_t(r + pad) * pitch;
    std::fill(buffer.begin() + std::ptrdiff_t(row), buffer.begin() + std::ptrdiff_t(row + std::size_t(pad)), value);
    std::fill(buffer.begin() + std::ptrdiff_t(row + std::size_t(pad + cols)), buffer.begin() + std::ptrdiff_t(row + pitch),
              value);
  }
}

}  // namespace

template <typename T>
SpaceCodeResult DecodeSpaceCode(const T* stack, int width, int height, const PatternSequence& sequence,
                                double full_scale, const std::vector<ScanGeometry>& scan,
                                const SpaceCodeOptions& options) {
  std::string why;
  if (!options.Check(&why)) throw InputError("space-code decode options: " + why);
  if (const std::string problem = sequence.Validate(); !problem.empty()) {
    throw InputError("space-code decode: sequence: " + problem);
  }
  if (scan.size() != sequence.axes.size()) throw InternalError("space-code decode: one scan geometry per axis needed");
  if (width < 2 || height < 2) throw InputError("space-code decode: image smaller than 2 x 2");
  const std::size_t n = std::size_t(width) * std::size_t(height);
  const int white = sequence.FindRole(FrameRole::kWhite), black = sequence.FindRole(FrameRole::kBlack);
  const bool has_white_black = white >= 0 && black >= 0;
  const std::size_t num_axes = sequence.axes.size();

  std::vector<AxisPlan> axes(num_axes);
  for (std::size_t a = 0; a < num_axes; ++a) {
    AxisPlan& plan = axes[a];
    plan.coding = sequence.axes[a];
    plan.scan = scan[a];
    if (plan.coding.code_bits > 16) throw InputError("space-code decode: more than 16 code bits on an axis");
    for (int bit = 0; bit < plan.coding.code_bits; ++bit) {
      plan.plain.push_back(sequence.FindCodeFrame(plan.coding.axis, bit, false));
      plan.inverse.push_back(sequence.FindCodeFrame(plan.coding.axis, bit, true));
    }
    plan.gray = sequence.frames[std::size_t(plan.plain[0])].role == FrameRole::kGrayCode;
    plan.possible_stripes = 1L << plan.coding.code_bits;
    if (plan.scan.projector_size > 0) {
      const double extent = (plan.scan.projector_size - plan.coding.offset_px) / plan.coding.stripe_width_px;
      plan.possible_stripes = std::min(plan.possible_stripes, long(std::ceil(extent)));
    }
  }

  SpaceCodeResult result;
  result.width = width;
  result.height = height;
  result.contrast.resize(n);
  result.mask.resize(n);
  result.coordinate.assign(num_axes, std::vector<float>(n));
  result.residual_px.assign(num_axes, std::vector<float>(n));

  const int halo = std::max(options.window_px, options.wide_window_px) + 1;
  constexpr int kTileRows = 64;
  const int tiles = (height + kTileRows - 1) / kTileRows;
  const int min_contrast = int(std::ceil(options.min_contrast * full_scale - 1e-9));
  const T* const frames = stack;
  const float inverse_full_scale = float(1.0 / full_scale);
  // Per axis, the bits the interference test looks at: those whose runs
  // (2^(bit+1) stripes) exceed twice its margin.
  std::vector<std::int32_t> coarse_bits_of(num_axes, 0);
  for (std::size_t a = 0; a < num_axes; ++a) {
    if (options.interference_ratio <= 0) continue;
    for (int bit = 0; bit < axes[a].coding.code_bits; ++bit) {
      const double run = double(2L << bit);
      if (run > 2 * options.interference_margin_stripes && run <= options.interference_max_run_stripes) {
        coarse_bits_of[a] |= 1 << bit;
      }
    }
  }
  tbb::enumerable_thread_specific<TileBuffers> buffers;
  std::vector<std::array<std::int64_t, 7>> tile_counts(std::size_t(tiles), std::array<std::int64_t, 7>{});
  const std::int32_t confidence_256 = std::int32_t(std::lround(options.bit_confidence * 256));
  const float step_factor = float(options.edge_min_step * 0.5);
  const int window = options.window_px;
  const int pad = std::max(options.window_px, options.wide_window_px) + 1;
  const int pitch = width + 2 * pad;
  tbb::parallel_for(tbb::blocked_range<int>(0, tiles, 1), [&](const tbb::blocked_range<int>& tile_range) {
    TileBuffers& b = buffers.local();
    // Local copies: values captured by reference could alias the buffers
    // being written, which stops the loops from vectorising.
    const int cols = width, image_rows = height;
    const bool reject_saturated = options.reject_saturated;
    const bool l_sub_stripe = options.sub_stripe;
    const int l_wide_window = options.wide_window_px;
    const std::size_t plane = n;
    // (and the same for every scalar the loops use)
    const int l_min_contrast = min_contrast;
    const double l_full_scale = full_scale;
    const std::int32_t l_confidence_256 = confidence_256;
    const std::int32_t l_ratio_256 = std::int32_t(std::lround(options.interference_ratio * 256));
    const float l_step_factor = step_factor;
    const int l_window = window, l_pitch = pitch, l_pad = pad, l_halo = halo;
    const T* const l_frames = frames;
    const int l_white = white, l_black = black;
    const bool l_has_white_black = has_white_black;
    const std::size_t l_num_axes = num_axes;
    const float l_inverse_full_scale = inverse_full_scale;
    for (int tile = tile_range.begin(); tile != tile_range.end(); ++tile) {
      const int r0 = tile * kTileRows, r1 = std::min(image_rows, r0 + kTileRows);
      const int h0 = std::max(0, r0 - l_halo), h1 = std::min(image_rows, r1 + l_halo);
      const int rows = h1 - h0;
      const std::size_t padded = std::size_t(rows + 2 * l_pad) * std::size_t(l_pitch);
      const std::size_t out_pixels = std::size_t(r1 - r0) * std::size_t(cols);
      auto at = [&](int r, int x) { return std::size_t(r + l_pad) * std::size_t(l_pitch) + std::size_t(x + l_pad); };
      b.code.resize(l_num_axes);
      b.confident.resize(l_num_axes);
      b.strong.resize(l_num_axes);
      b.edge_t.resize(l_num_axes);
      b.edge_c.resize(l_num_axes);
      b.coordinate.resize(l_num_axes);
      b.residual.resize(l_num_axes);
      b.axis_mask.resize(l_num_axes);
      for (std::size_t a = 0; a < l_num_axes; ++a) {
        // Only the padding needs values up front; the passes write every
        // interior element (code words and edges row by row, the outputs per pixel).
        b.code[a].resize(padded);
        b.confident[a].resize(padded);
        b.strong[a].resize(padded);
        b.edge_t[a].resize(padded);
        b.edge_c[a].resize(padded);
        FillPadding(b.code[a], rows, cols, l_pad, 0);
        FillPadding(b.confident[a], rows, cols, l_pad, 0);
        FillPadding(b.strong[a], rows, cols, l_pad, 0);
        FillPadding(b.edge_t[a], rows, cols, l_pad, -1.0f);
        FillPadding(b.edge_c[a], rows, cols, l_pad, 0.0f);
        b.coordinate[a].resize(out_pixels);
        b.residual[a].resize(out_pixels);
        b.axis_mask[a].resize(out_pixels);
      }
      b.contrast.resize(padded);
      b.mask.resize(padded);
      FillPadding(b.contrast, rows, cols, l_pad, 0);
      FillPadding(b.mask, rows, cols, l_pad, std::uint8_t(kDecodeLowContrast));
      b.row_threshold.resize(std::size_t(cols));
      b.row_strong.resize(std::size_t(cols));
      b.row_bit.resize(std::size_t(cols));
      b.row_s0.resize(std::size_t(cols));
      b.row_v0.resize(std::size_t(cols));
      b.row_v1.resize(std::size_t(cols));

      // Pass 1, row by row over the tile and its l_halo: contrast, pixel
      // masks, code words and the bits trusted on their own.
      for (int row = h0; row < h1; ++row) {
        const std::size_t global = std::size_t(row) * std::size_t(cols);
        const std::size_t local = at(row - h0, 0);
        std::int32_t* __restrict contrast = b.contrast.data() + local;
        std::int32_t* __restrict threshold = b.row_threshold.data();
        std::uint8_t* __restrict mask = b.mask.data() + local;
        if (l_has_white_black) {
          const T* __restrict wr = l_frames + std::size_t(l_white) * plane + global;
          const T* __restrict br = l_frames + std::size_t(l_black) * plane + global;
          const std::int32_t full = std::int32_t(l_full_scale);
          #pragma omp simd
          for (int x = 0; x < cols; ++x) {
            const std::int32_t c = std::int32_t(wr[x]) - std::int32_t(br[x]);
            contrast[x] = c;
            const std::int32_t saturated = std::int32_t(reject_saturated) & std::int32_t(std::int32_t(wr[x]) >= full);
            mask[x] = std::uint8_t((c < l_min_contrast ? kDecodeLowContrast : 0) | (saturated ? kDecodeSaturated : 0));
          }
        } else {
          for (int x = 0; x < cols; ++x) contrast[x] = 0;
          for (const AxisPlan& plan : axes) {
            for (std::size_t bit = 0; bit < plan.plain.size(); ++bit) {
              const T* __restrict p = l_frames + std::size_t(plan.plain[bit]) * plane + global;
              const T* __restrict q = l_frames + std::size_t(plan.inverse[bit]) * plane + global;
              #pragma omp simd
              for (int x = 0; x < cols; ++x) {
                contrast[x] = std::max(contrast[x], std::abs(std::int32_t(p[x]) - std::int32_t(q[x])));
              }
            }
          }
          #pragma omp simd
          for (int x = 0; x < cols; ++x) mask[x] = contrast[x] < l_min_contrast ? kDecodeLowContrast : 0;
        }
        // |d| >= threshold: d trusted on its own.
        #pragma omp simd
        for (int x = 0; x < cols; ++x) threshold[x] = (l_confidence_256 * contrast[x] + 255) >> 8;
        for (std::size_t a = 0; a < l_num_axes; ++a) {
          const AxisPlan& plan = axes[a];
          std::int32_t* __restrict code = b.code[a].data() + local;
          std::int32_t* __restrict confident = b.confident[a].data() + local;
          std::int32_t* __restrict strong = b.strong[a].data() + local;
          std::int32_t* __restrict strong_threshold = b.row_strong.data();
          std::fill(code, code + cols, 0);
          if (!l_sub_stripe) {
            // Whole stripes need the code words only.
            for (std::size_t bit = 0; bit < plan.plain.size(); ++bit) {
              const std::int32_t one = std::int32_t(1) << bit;
              const T* __restrict p = l_frames + std::size_t(plan.plain[bit]) * plane + global;
              if (plan.inverse[bit] >= 0) {
                const T* __restrict q = l_frames + std::size_t(plan.inverse[bit]) * plane + global;
                #pragma omp simd
                for (int x = 0; x < cols; ++x) code[x] |= p[x] > q[x] ? one : 0;
              } else {
                const T* __restrict wr = l_frames + std::size_t(l_white) * plane + global;
                const T* __restrict br = l_frames + std::size_t(l_black) * plane + global;
                #pragma omp simd
                for (int x = 0; x < cols; ++x) {
                  code[x] |= 2 * std::int32_t(p[x]) > std::int32_t(wr[x]) + std::int32_t(br[x]) ? one : 0;
                }
              }
            }
            continue;
          }
          std::fill(confident, confident + cols, 0);
          std::fill(strong, strong + cols, 0);
          // The interference test's reference: the largest swing among the
          // coarse bits (not white - black, which also holds the scene's
          // global light, half of which pattern and inverse each get).
          std::fill(strong_threshold, strong_threshold + cols, 0);
          for (std::size_t bit = 0; bit < plan.plain.size(); ++bit) {
            if (!((coarse_bits_of[a] >> bit) & 1)) continue;
            const T* __restrict p = l_frames + std::size_t(plan.plain[bit]) * plane + global;
            const T* __restrict q = plan.inverse[bit] >= 0 ? l_frames + std::size_t(plan.inverse[bit]) * plane + global : nullptr;
            const T* __restrict wr = l_has_white_black ? l_frames + std::size_t(l_white) * plane + global : nullptr;
            const T* __restrict br = l_has_white_black ? l_frames + std::size_t(l_black) * plane + global : nullptr;
            if (q) {
              #pragma omp simd
              for (int x = 0; x < cols; ++x) {
                const std::int32_t d = std::int32_t(p[x]) - std::int32_t(q[x]);
                const std::int32_t magnitude = d < 0 ? -d : d;
                strong_threshold[x] = magnitude > strong_threshold[x] ? magnitude : strong_threshold[x];
              }
            } else {
              #pragma omp simd
              for (int x = 0; x < cols; ++x) {
                const std::int32_t d2 = 2 * std::int32_t(p[x]) - std::int32_t(wr[x]) - std::int32_t(br[x]);
                const std::int32_t magnitude = (d2 < 0 ? -d2 : d2) / 2;
                strong_threshold[x] = magnitude > strong_threshold[x] ? magnitude : strong_threshold[x];
              }
            }
          }
          #pragma omp simd
          for (int x = 0; x < cols; ++x) strong_threshold[x] = (l_ratio_256 * strong_threshold[x] + 255) >> 8;
          for (std::size_t bit = 0; bit < plan.plain.size(); ++bit) {
            const std::int32_t one = std::int32_t(1) << bit;
            const T* __restrict p = l_frames + std::size_t(plan.plain[bit]) * plane + global;
            if (plan.inverse[bit] >= 0) {
              const T* __restrict q = l_frames + std::size_t(plan.inverse[bit]) * plane + global;
              #pragma omp simd
              for (int x = 0; x < cols; ++x) {
                const std::int32_t d = std::int32_t(p[x]) - std::int32_t(q[x]);
                const std::int32_t magnitude = d < 0 ? -d : d;
                code[x] |= d > 0 ? one : 0;
                confident[x] |= magnitude >= threshold[x] ? one : 0;
                strong[x] |= magnitude >= strong_threshold[x] ? one : 0;
              }
            } else {
              const T* __restrict wr = l_frames + std::size_t(l_white) * plane + global;
              const T* __restrict br = l_frames + std::size_t(l_black) * plane + global;
              #pragma omp simd
              for (int x = 0; x < cols; ++x) {
                const std::int32_t d2 = 2 * std::int32_t(p[x]) - std::int32_t(wr[x]) - std::int32_t(br[x]);
                const std::int32_t magnitude = d2 < 0 ? -d2 : d2;
                code[x] |= d2 > 0 ? one : 0;
                confident[x] |= magnitude >= 2 * threshold[x] ? one : 0;
                strong[x] |= magnitude >= 2 * strong_threshold[x] ? one : 0;
              }
            }
          }
        }
      }

      for (std::size_t a = 0; a < l_num_axes; ++a) {
        const AxisPlan& plan = axes[a];
        const int bits = plan.coding.code_bits;
        const float w = float(plan.coding.stripe_width_px);
        const float offset_px = float(plan.coding.offset_px);
        const std::int32_t possible = std::int32_t(std::min<long>(plan.possible_stripes, 1L << 30));
        const bool along_rows = plan.scan.along_rows;
        const std::size_t step = along_rows ? 1 : std::size_t(l_pitch);           // to the next pixel in the tile
        const std::size_t global_step = along_rows ? 1 : std::size_t(cols);    // in the stack
        const std::int32_t* __restrict code = b.code[a].data();
        const std::int32_t* __restrict confident = b.confident[a].data();
        float* __restrict edge_t = b.edge_t[a].data();
        float* __restrict edge_c = b.edge_c[a].data();
        // Branch-free Gray-or-binary: all ones for Gray code, else zero.
        const std::uint32_t gray_mask = plan.gray ? 0xffffffffu : 0u;
        const std::int32_t gray_mask_signed = plan.gray ? -1 : 0;
        const std::int32_t gray_bit = plan.gray ? 1 : 0;
        const std::int32_t rising_wanted = plan.scan.sign > 0 ? 1 : 0;
        if (!options.sub_stripe) {
          for (int row = r0; row < r1; ++row) {
            const std::size_t base = at(row - h0, 0);
            const std::size_t out_base = std::size_t(row - r0) * std::size_t(cols);
            const std::uint8_t* __restrict pixel_mask = b.mask.data() + base;
            const std::int32_t* __restrict word = code + base;
            std::uint8_t* __restrict axis_mask = b.axis_mask[a].data() + out_base;
            float* __restrict coordinate = b.coordinate[a].data() + out_base;
            float* __restrict residual = b.residual[a].data() + out_base;
            #pragma omp simd
            for (int x = 0; x < cols; ++x) {
              const std::uint32_t g = std::uint32_t(word[x]);
              const std::int32_t stripe = std::int32_t(g ^ (gray_mask & (GrayToBinary(g) ^ g)));
              const std::int32_t masked = pixel_mask[x] != 0;
              const std::int32_t impossible = stripe >= possible;
              axis_mask[x] = std::uint8_t(kDecodeImpossibleCode & -(impossible & (masked ^ 1)));
              coordinate[x] = (masked | impossible) ? kNaN : offset_px + (float(stripe) + 0.5f) * w - 0.5f;
              residual[x] = kNaN;
            }
          }
          continue;
        }

        // Pass 2, the edges: between each pixel and the next along the scan
        // line, the coarsest changed bit's boundary, when it is one.
        const int edge_rows = along_rows ? rows : rows - 1;
        const int edge_columns = along_rows ? cols - 1 : cols;
        // The last pixel of each scan line has no next one.
        if (along_rows) {
          for (int r = 0; r < rows; ++r) edge_t[at(r, cols - 1)] = -1.0f;
        } else {
          std::fill(edge_t + at(rows - 1, 0), edge_t + at(rows - 1, 0) + cols, -1.0f);
        }
        for (int r = 0; r < edge_rows; ++r) {
          const std::size_t base = at(r, 0);
          const std::size_t global = std::size_t(h0 + r) * std::size_t(cols);
          std::int32_t* __restrict hb = b.row_bit.data();
          std::int32_t* __restrict s0 = b.row_s0.data();
          float* __restrict v0 = b.row_v0.data();
          float* __restrict v1 = b.row_v1.data();
          const std::uint8_t* __restrict pixel_mask = b.mask.data();
          #pragma omp simd
          for (int x = 0; x < edge_columns; ++x) {
            const std::size_t i = base + std::size_t(x);
            const std::int32_t g0 = code[i], g1 = code[i + step];
            const std::int32_t usable = std::int32_t(pixel_mask[i] | pixel_mask[i + step]) == 0;
            const std::int32_t changed = (g0 ^ g1) & -usable;
            // The highest set bit as a power of two (0 for 0), through the float exponent.
            const float f = float(changed);
            std::int32_t bits_of_f;
            std::memcpy(&bits_of_f, &f, 4);
            bits_of_f &= std::int32_t(0xff800000u);
            float power;
            std::memcpy(&power, &bits_of_f, 4);
            hb[x] = std::int32_t(power);
            s0[x] = std::int32_t(std::uint32_t(g0) ^ (gray_mask & (GrayToBinary(std::uint32_t(g0)) ^ std::uint32_t(g0))));
            v0[x] = 0;
            v1[x] = 0;
          }
          for (int bit = 0; bit < bits; ++bit) {
            const std::int32_t one = std::int32_t(1) << bit;
            const T* __restrict p = l_frames + std::size_t(plan.plain[std::size_t(bit)]) * plane + global;
            if (plan.inverse[std::size_t(bit)] >= 0) {
              const T* __restrict q = l_frames + std::size_t(plan.inverse[std::size_t(bit)]) * plane + global;
              #pragma omp simd
              for (int x = 0; x < edge_columns; ++x) {
                const bool selected = hb[x] == one;
                const float d0 = float(std::int32_t(p[x]) - std::int32_t(q[x]));
                const float d1 = float(std::int32_t(p[x + global_step]) - std::int32_t(q[x + global_step]));
                v0[x] += selected ? d0 : 0.0f;
                v1[x] += selected ? d1 : 0.0f;
              }
            } else {
              const T* __restrict wr = l_frames + std::size_t(l_white) * plane + global;
              const T* __restrict br = l_frames + std::size_t(l_black) * plane + global;
              #pragma omp simd
              for (int x = 0; x < edge_columns; ++x) {
                const bool selected = hb[x] == one;
                const float d0 = float(std::int32_t(p[x])) - 0.5f * float(std::int32_t(wr[x]) + std::int32_t(br[x]));
                const float d1 = float(std::int32_t(p[x + global_step])) -
                                 0.5f * float(std::int32_t(wr[x + global_step]) + std::int32_t(br[x + global_step]));
                v0[x] += selected ? d0 : 0.0f;
                v1[x] += selected ? d1 : 0.0f;
              }
            }
          }
          const std::int32_t* __restrict contrast = b.contrast.data();
          #pragma omp simd
          for (int x = 0; x < edge_columns; ++x) {
            const std::size_t i = base + std::size_t(x);
            const std::int32_t h = hb[x];
            const float difference = v0[x] - v1[x];
            const float contrast_sum = float(contrast[i] + contrast[i + step]);
            const bool strong = std::abs(difference) >= l_step_factor * contrast_sum;
            // Boundary index: the bits above h from the binary code, then h.
            const std::int32_t boundary = (s0[x] & ~(2 * h - 1)) | h;
            const std::int32_t lower = std::int32_t((s0[x] & (2 * h)) != 0) & gray_bit;
            const std::int32_t at_k = (code[i] & h) != 0;
            const std::int32_t rising = at_k == lower;  // the projector coordinate grows along the line
            const bool edge = (int(h != 0) & int(strong) & int(rising == rising_wanted)) != 0;
            edge_t[i] = edge ? v0[x] / difference : -1.0f;
            edge_c[i] = edge ? offset_px + float(boundary) * w - 0.5f : 0.0f;
          }
        }

        // Pass 3, per output pixel: the least-squares line through the edges
        // of intervals k - l_window .. k + l_window - 1 along the scan line
        // (|t - k| <= l_window), in moments relative to the pixel (u = t - k)
        // and to its plain decode (v = c - coarse).
        const float max_ms = float(options.max_residual_stripes * plan.coding.stripe_width_px);
        const float max_mean_square = max_ms * max_ms;
        const float max_coarse = float(options.max_coarse_disagreement_stripes * plan.coding.stripe_width_px);
        const int line_length = along_rows ? cols : image_rows;
        const float inverse_w = 1.0f / w;
        const float sign = float(plan.scan.sign);
        // The interference test's margin (stripes) and the bits it looks at:
        // those whose runs (2^(bit+1) stripes) exceed twice the margin.
        const float margin = float(options.interference_margin_stripes);
        const std::int32_t coarse_bits = coarse_bits_of[a];
        // The window is a compile-time constant (1..8) so that its loop unrolls
        // and the pixel loop vectorises with the moments in registers.
        // wide: a second pass with a wider window, for the pixels the first
        // left unreliable (too few edges: blurred fine bits, dense stripes);
        // it writes only those and sends poor fits to inconsistent.
        auto fit_row = [=, &b](int row, auto window_constant, bool wide, int x_begin,
                               int x_end) {  // scalars by value: no escaping addresses
          constexpr int kWindow = decltype(window_constant)::value;
          const int r = row - h0;
          const std::size_t base = at(r, 0);
          float* __restrict reference = b.row_v0.data();
          const std::size_t out_base = std::size_t(row - r0) * std::size_t(cols);
          std::uint8_t* __restrict axis_mask = b.axis_mask[a].data() + out_base;
          float* __restrict coordinate = b.coordinate[a].data() + out_base;
          float* __restrict residual = b.residual[a].data() + out_base;
          const std::uint8_t* __restrict pixel_mask = b.mask.data() + base;
          const std::int32_t* __restrict word = code + base;
          const std::int32_t* __restrict trusted = confident + base;
          const std::int32_t* __restrict strong_row = b.strong[a].data() + base;
          const float* __restrict et0 = edge_t + base;
          const float* __restrict ec0 = edge_c + base;
          const std::ptrdiff_t line_step = std::ptrdiff_t(step);
          const bool row_end = !along_rows && (row < kWindow || row >= image_rows - kWindow);
          // Pixels within a window of the scan line's ends may extrapolate.
          const std::int32_t row_end_flag = row_end ? 1 : 0;
          const int first_inner = along_rows ? kWindow : 0;
          const int last_inner = along_rows ? line_length - kWindow : cols;
          #pragma omp simd
          for (int x = x_begin; x < x_end; ++x) {
            // Every load unconditional (conditional loads stop vectorisation).
            const std::uint32_t g = std::uint32_t(word[x]);
            const std::int32_t stripe_x = std::int32_t(g ^ (gray_mask & (GrayToBinary(g) ^ g)));
            const float ref = offset_px + (float(stripe_x) + 0.5f) * w - 0.5f;
            reference[x] = ref;
            float mx = 0, sux = 0, svx = 0, suux = 0, suvx = 0, svvx = 0, near = 1e30f;
            std::int32_t n_before = 0, n_after = 0;
            _Pragma("GCC unroll 16") for (int j = -kWindow; j < kWindow; ++j) {
              const float f = et0[x + j * line_step];
              const float c = ec0[x + j * line_step];
              // Arithmetic masking (weight 0 or 1): selects here stop vectorisation.
              const std::int32_t has = f >= 0;
              const float weight = float(has);
              const float u = float(j) + f;
              const float v = (c - ref) * weight;
              const float wu = u * weight;
              mx += weight;
              sux += wu;
              svx += v;
              suux += wu * u;
              suvx += wu * v;
              svvx += v * v;
              n_before += has & std::int32_t(u <= 0);
              n_after += has & std::int32_t(u >= 0);
              const float distance = std::abs(u) + (1.0f - weight) * 1e30f;
              near = distance < near ? distance : near;
            }
            const std::int32_t line_end = row_end_flag | std::int32_t(x < first_inner) | std::int32_t(x >= last_inner);
            const std::int32_t word_x = std::int32_t(g), trusted_x = trusted[x], strong_x = strong_row[x];
            const std::int32_t masked = pixel_mask[x] != 0;
            const std::int32_t enough = mx >= 2;
            const std::int32_t both_sides = std::int32_t(n_before > 0) & std::int32_t(n_after > 0);
            const std::int32_t bracketed = enough & (both_sides | (line_end & std::int32_t(near <= 1.0f)));
            const float det = mx * suux - sux * sux;
            const float safe_det = det > 1e-6f ? det : 1.0f;
            const float beta = det > 1e-6f ? (mx * suvx - sux * svx) / safe_det : 0.0f;
            const float inverse_m = 1.0f / (mx > 1.0f ? mx : 1.0f);
            const float alpha_rel = (svx - beta * sux) * inverse_m;
            const float raw_square = (svvx - alpha_rel * svx - beta * suvx) * inverse_m;
            const float mean_square = raw_square > 0.0f ? raw_square : 0.0f;
            const float alpha = ref + alpha_rel;
            // Every bit the pixel decodes with confidence must agree, up to
            // half a stripe either side (the pixel's own footprint); stripe
            // indices are floored through a positive shift.
            const float shifted = (alpha + 0.5f - offset_px) * inverse_w + 65536.0f;
            const std::int32_t s_lo = std::int32_t(shifted - 0.5f) - 65536, s_hi = std::int32_t(shifted + 0.5f) - 65536;
            const std::int32_t word_lo = s_lo ^ (gray_mask_signed & (s_lo >> 1));
            const std::int32_t word_hi = s_hi ^ (gray_mask_signed & (s_hi >> 1));
            const std::int32_t bits_agree = (trusted_x & (word_lo ^ word_x) & (word_hi ^ word_x)) == 0;
            // Foreign light: a coarse bit far from its own edges (no boundary
            // within the margin either side) whose pattern-inverse difference
            // falls short of the white-black contrast. With one projector
            // every such bit swings fully; with a second one lighting the
            // point the swings add or cancel bit by bit.
            const std::int32_t s_mid = std::int32_t(shifted) - 65536;
            const std::int32_t s_before = std::int32_t(shifted - margin) - 65536;
            const std::int32_t s_after = std::int32_t(shifted + margin) - 65536;
            const std::int32_t g_mid = s_mid ^ (gray_mask_signed & (s_mid >> 1));
            const std::int32_t g_before = s_before ^ (gray_mask_signed & (s_before >> 1));
            const std::int32_t g_after = s_after ^ (gray_mask_signed & (s_after >> 1));
            const std::int32_t far_bits = ~((g_before ^ g_mid) | (g_after ^ g_mid)) & coarse_bits;
            const std::int32_t interfered = (far_bits & ~strong_x) != 0;
            const std::int32_t fit_ok = mean_square <= max_mean_square;
            const std::int32_t consistent = fit_ok & std::int32_t(beta * sign > 0) &
                                            std::int32_t(alpha_rel <= max_coarse) & std::int32_t(alpha_rel >= -max_coarse) &
                                            bits_agree;
            const std::int32_t impossible = stripe_x >= possible;
            const std::int32_t refit = (fit_ok ^ 1) & std::int32_t(mx > 3) & std::int32_t(!wide);
            // Reason, in order of precedence; 255: the robust refit decides (below).
            // (Written with bit masks, -flag = all ones, which vectorise where selects do not.)
            std::int32_t reason = kDecodeInconsistent & ~(-consistent);
            reason = (kDecodeInterfered & -(interfered & consistent)) | (reason & ~(-(interfered & consistent)));
            reason = (255 & -refit) | (reason & ~(-refit));
            reason = (kDecodeUnreliable & ~(-bracketed)) | (reason & -bracketed);
            reason = (kDecodeImpossibleCode & -impossible) | (reason & ~(-impossible));
            reason &= ~(-masked);
            const std::int32_t valid = (masked ^ 1) & (impossible ^ 1) & bracketed & consistent & (interfered ^ 1);
            const float root = std::sqrt(mean_square);
            // (The second pass keeps what the first decided, with bit masks.)
            const std::int32_t previous_reason = axis_mask[x];
            const float previous_coordinate = coordinate[x], previous_residual = residual[x];
            const std::int32_t write = std::int32_t(!wide) | std::int32_t(previous_reason == kDecodeUnreliable);
            axis_mask[x] = std::uint8_t((reason & -write) | (previous_reason & ~(-write)));
            const float new_coordinate = valid ? alpha : kNaN, new_residual = valid ? root : kNaN;
            coordinate[x] = write ? new_coordinate : previous_coordinate;
            residual[x] = write ? new_residual : previous_residual;
          }
        };
        auto fit_row_with = [&](int row, int window, bool wide, int x_begin, int x_end) {
          switch (window) {
            case 1: fit_row(row, std::integral_constant<int, 1>(), wide, x_begin, x_end); break;
            case 2: fit_row(row, std::integral_constant<int, 2>(), wide, x_begin, x_end); break;
            case 3: fit_row(row, std::integral_constant<int, 3>(), wide, x_begin, x_end); break;
            case 4: fit_row(row, std::integral_constant<int, 4>(), wide, x_begin, x_end); break;
            case 5: fit_row(row, std::integral_constant<int, 5>(), wide, x_begin, x_end); break;
            case 6: fit_row(row, std::integral_constant<int, 6>(), wide, x_begin, x_end); break;
            case 7: fit_row(row, std::integral_constant<int, 7>(), wide, x_begin, x_end); break;
            default: fit_row(row, std::integral_constant<int, 8>(), wide, x_begin, x_end); break;
          }
        };
        for (int row = r0; row < r1; ++row) {
          fit_row_with(row, l_window, false, 0, cols);
          const std::size_t base = at(row - h0, 0);
          const std::size_t out_base = std::size_t(row - r0) * std::size_t(cols);
          std::uint8_t* __restrict axis_mask = b.axis_mask[a].data() + out_base;
          if (l_wide_window > l_window) {
            // The wider window, in runs of 64 pixels that hold an unreliable one.
            constexpr int kRun = 64;
            for (int x0 = 0; x0 < cols; x0 += kRun) {
              const int x1 = std::min(cols, x0 + kRun);
              int unreliable = 0;
              for (int x = x0; x < x1; ++x) unreliable |= axis_mask[x] == kDecodeUnreliable;
              if (unreliable) fit_row_with(row, l_wide_window, true, x0, x1);
            }
          }
          float* __restrict coordinate = b.coordinate[a].data() + out_base;
          float* __restrict residual = b.residual[a].data() + out_base;
          const std::int32_t* __restrict word = code + base;
          const std::int32_t* __restrict trusted = confident + base;
          const float* __restrict reference = b.row_v0.data();
          const bool row_end = !along_rows && (row < l_window || row >= image_rows - l_window);
          // The robust refit, for the few pixels whose l_window fits poorly (a
          // depth edge or a stray crossing inside it): drop the worst edge
          // while the fit stays poor.
          for (int x = 0; x < cols; ++x) {
            if (axis_mask[x] != 255) continue;
            b.ft.clear();
            b.fc.clear();
            for (int j = -l_window; j < l_window; ++j) {
              const std::size_t e = base + std::size_t(x) + std::size_t(std::ptrdiff_t(j) * std::ptrdiff_t(step));
              if (edge_t[e] < 0) continue;
              b.ft.push_back(j + double(edge_t[e]));
              b.fc.push_back(edge_c[e]);
            }
            const bool line_end = row_end || (along_rows && (x < l_window || x >= line_length - l_window));
            double alpha = 0, beta = 0, rms = 1e30;
            bool fitted = false;
            for (int attempt = 0; attempt < 3 && b.ft.size() >= 2; ++attempt) {
              const double count = double(b.ft.size());
              double s_t = 0, s_c = 0, s_tt = 0, s_tc = 0, near = 1e30;
              int nb = 0, na = 0;
              for (std::size_t e = 0; e < b.ft.size(); ++e) {
                s_t += b.ft[e];
                s_c += b.fc[e];
                s_tt += b.ft[e] * b.ft[e];
                s_tc += b.ft[e] * b.fc[e];
                nb += b.ft[e] <= 0;
                na += b.ft[e] >= 0;
                near = std::min(near, std::abs(b.ft[e]));
              }
              const double det = count * s_tt - s_t * s_t;
              beta = det > 1e-9 ? (count * s_tc - s_t * s_c) / det : 0.0;
              alpha = (s_c - beta * s_t) / count;
              double sum2 = 0;
              std::size_t worst = 0;
              double worst_r = -1;
              for (std::size_t e = 0; e < b.ft.size(); ++e) {
                const double res = b.fc[e] - alpha - beta * b.ft[e];
                sum2 += res * res;
                if (std::abs(res) > worst_r) {
                  worst_r = std::abs(res);
                  worst = e;
                }
              }
              rms = std::sqrt(sum2 / count);
              fitted = (nb > 0 && na > 0) || (line_end && near <= 1.0);
              if (rms <= max_ms || !fitted || b.ft.size() <= 3) break;
              b.ft.erase(b.ft.begin() + std::ptrdiff_t(worst));
              b.fc.erase(b.fc.begin() + std::ptrdiff_t(worst));
            }
            bool consistent = fitted && rms <= max_ms && beta * plan.scan.sign > 0 &&
                              std::abs(alpha - reference[x]) <= max_coarse;
            if (consistent) {
              const double shifted = (alpha + 0.5 - offset_px) * double(inverse_w) + 65536.0;
              const std::int32_t s_lo = std::int32_t(shifted - 0.5) - 65536, s_hi = std::int32_t(shifted + 0.5) - 65536;
              const std::int32_t word_lo = plan.gray ? (s_lo ^ (s_lo >> 1)) : s_lo;
              const std::int32_t word_hi = plan.gray ? (s_hi ^ (s_hi >> 1)) : s_hi;
              consistent = (trusted[x] & (word_lo ^ word[x]) & (word_hi ^ word[x])) == 0;
            }
            if (consistent && coarse_bits) {
              const double sh = (alpha + 0.5 - offset_px) * double(inverse_w) + 65536.0;
              auto gray_of = [&](double v) {
                const std::int32_t st = std::int32_t(v) - 65536;
                return st ^ (gray_mask_signed & (st >> 1));
              };
              const std::int32_t g_mid = gray_of(sh);
              const std::int32_t far_bits =
                  ~((gray_of(sh - margin) ^ g_mid) | (gray_of(sh + margin) ^ g_mid)) & coarse_bits;
              if (far_bits & ~b.strong[a][base + std::size_t(x)]) {
                axis_mask[x] = kDecodeInterfered;
                continue;
              }
            }
            axis_mask[x] = consistent ? 0 : kDecodeInconsistent;
            if (consistent) {
              coordinate[x] = float(alpha);
              residual[x] = float(rms);
            }
          }
        }
      }

      // The tile's output: a pixel is valid only when every axis is.
      std::array<std::int64_t, 7>& counts = tile_counts[std::size_t(tile)];
      const std::size_t global0 = std::size_t(r0) * std::size_t(cols);
      std::uint8_t* __restrict mask_out = result.mask.data() + global0;
      float* __restrict contrast_out = result.contrast.data() + global0;
      for (int row = r0; row < r1; ++row) {
        const std::size_t local = at(row - h0, 0);
        const std::size_t out = std::size_t(row - r0) * std::size_t(cols);
        #pragma omp simd
        for (int x = 0; x < cols; ++x) {
          mask_out[out + std::size_t(x)] = b.mask[local + std::size_t(x)];
          contrast_out[out + std::size_t(x)] = float(b.contrast[local + std::size_t(x)]) * l_inverse_full_scale;
        }
      }
      for (std::size_t a = 0; a < l_num_axes; ++a) {
        const std::uint8_t* __restrict axis_mask = b.axis_mask[a].data();
        #pragma omp simd
        for (std::size_t j = 0; j < out_pixels; ++j) mask_out[j] |= axis_mask[j];
      }
      for (std::size_t a = 0; a < l_num_axes; ++a) {
        float* __restrict coordinate_out = result.coordinate[a].data() + global0;
        float* __restrict residual_out = result.residual_px[a].data() + global0;
        const float* __restrict coordinate = b.coordinate[a].data();
        const float* __restrict residual = b.residual[a].data();
        #pragma omp simd
        for (std::size_t j = 0; j < out_pixels; ++j) {
          const bool masked = mask_out[j] != 0;
          const float c = coordinate[j], r = residual[j];
          coordinate_out[j] = masked ? kNaN : c;
          residual_out[j] = masked ? kNaN : r;
        }
      }
      #pragma omp simd
      for (std::size_t j = 0; j < out_pixels; ++j) {
        const std::uint8_t m = mask_out[j];
        mask_out[j] = m ? m : std::uint8_t(kDecodeValid);
      }
      for (int bit = 0; bit < 7; ++bit) {
        std::int64_t n_bit = 0;
        #pragma omp simd reduction(+ : n_bit)
        for (std::size_t j = 0; j < out_pixels; ++j) n_bit += (mask_out[j] >> bit) & 1;
        counts[std::size_t(bit)] += n_bit;
      }
    }
  });
  for (const auto& counts : tile_counts) {
    for (int bit = 0; bit < 7; ++bit) result.reason_count[bit] += counts[std::size_t(bit)];
  }
  result.valid_pixels = result.reason_count[0];
  return result;
}

template SpaceCodeResult DecodeSpaceCode<std::uint8_t>(const std::uint8_t*, int, int, const PatternSequence&, double,
                                                       const std::vector<ScanGeometry>&, const SpaceCodeOptions&);
template SpaceCodeResult DecodeSpaceCode<std::uint16_t>(const std::uint16_t*, int, int, const PatternSequence&, double,
                                                        const std::vector<ScanGeometry>&, const SpaceCodeOptions&);

}  // namespace polescan
