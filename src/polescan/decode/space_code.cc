#include "polescan/decode/space_code.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <type_traits>

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include "polescan/decode/whole_stripe.h"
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
  if (window_px < 1 || window_px > 32) return fail("window_px must be in 1..32");
  if (!(max_residual_stripes > 0)) return fail("max_residual_stripes must be > 0");
  if (!(max_coarse_disagreement_stripes > 0)) return fail("max_coarse_disagreement_stripes must be > 0");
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

// Per-thread buffers of one tile of rows (with its halo).
struct TileBuffers {
  std::vector<std::vector<std::uint16_t>> code, confident;  // per axis, per tile pixel
  std::vector<std::int32_t> contrast;                        // white - black in samples
  std::vector<std::int32_t> threshold;                       // confidence threshold of one row, in |d| units (as Wide)
  std::vector<std::uint8_t> mask;                            // pixel-level reasons
  // Per axis, per tile pixel: the edge in the interval from this pixel to the
  // next one along the scan line (position in [0, 1], negative: none) and its
  // projector coordinate.
  std::vector<std::vector<float>> edge_t, edge_c;
  std::vector<std::vector<float>> coordinate, residual;  // per axis, tile rows without halo
  std::vector<std::vector<std::uint8_t>> axis_mask;
  std::vector<double> ft, fc;  // the slow path's gathered edges
};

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

  const int halo = options.window_px + 1;
  constexpr int kTileRows = 64;
  const int tiles = (height + kTileRows - 1) / kTileRows;
  const int min_contrast = int(std::ceil(options.min_contrast * full_scale - 1e-9));
  const T* const frames = stack;
  auto sample = [&](int f, std::size_t pixel) { return std::int32_t(frames[std::size_t(f) * n + pixel]); };
  // d of a bit at a pixel, in samples (against the midpoint: doubled).
  auto d_value = [&](const AxisPlan& plan, int bit, std::size_t pixel) -> double {
    const int inverse = plan.inverse[std::size_t(bit)];
    const std::int32_t p = sample(plan.plain[std::size_t(bit)], pixel);
    if (inverse >= 0) return double(p - sample(inverse, pixel));
    return 0.5 * double(2 * p - sample(white, pixel) - sample(black, pixel));
  };

  // Per axis: the stripe centre of every code word, NaN for impossible codes.
  std::vector<std::vector<float>> centre(num_axes);
  for (std::size_t a = 0; a < num_axes; ++a) {
    const AxisPlan& plan = axes[a];
    centre[a].resize(std::size_t(1) << plan.coding.code_bits);
    for (std::uint32_t word = 0; word < centre[a].size(); ++word) {
      const long stripe = long(plan.gray ? GrayToBinary(word) : word);
      centre[a][word] = stripe < plan.possible_stripes ? float(StripeCentre(plan.coding, stripe)) : kNaN;
    }
  }

  // Arithmetic of d: 16-bit lanes for 8-bit stacks (twice the SIMD width).
  using Wide = std::conditional_t<sizeof(T) == 1, std::int16_t, std::int32_t>;
  const float inverse_full_scale = float(1.0 / full_scale);
  tbb::enumerable_thread_specific<TileBuffers> buffers;
  std::vector<std::array<std::int64_t, 6>> tile_counts(std::size_t(tiles), std::array<std::int64_t, 6>{});
  const std::int32_t confidence_256 = std::int32_t(std::lround(options.bit_confidence * 256));
  const std::int32_t step_256 = std::int32_t(std::lround(options.edge_min_step * 256));
  tbb::parallel_for(tbb::blocked_range<int>(0, tiles, 1), [&](const tbb::blocked_range<int>& tile_range) {
    TileBuffers& b = buffers.local();
    for (int tile = tile_range.begin(); tile != tile_range.end(); ++tile) {
      const int r0 = tile * kTileRows, r1 = std::min(height, r0 + kTileRows);
      const int h0 = std::max(0, r0 - halo), h1 = std::min(height, r1 + halo);
      const int rows = h1 - h0;
      const std::size_t tile_pixels = std::size_t(rows) * std::size_t(width);
      const std::size_t out_pixels = std::size_t(r1 - r0) * std::size_t(width);
      b.code.resize(num_axes);
      b.confident.resize(num_axes);
      b.edge_t.resize(num_axes);
      b.edge_c.resize(num_axes);
      b.coordinate.resize(num_axes);
      b.residual.resize(num_axes);
      b.axis_mask.resize(num_axes);
      for (std::size_t a = 0; a < num_axes; ++a) {
        b.code[a].assign(tile_pixels, 0);
        b.confident[a].assign(tile_pixels, 0);
        b.edge_t[a].assign(tile_pixels, -1.0f);
        b.edge_c[a].assign(tile_pixels, 0.0f);
        b.coordinate[a].assign(out_pixels, kNaN);
        b.residual[a].assign(out_pixels, kNaN);
        b.axis_mask[a].assign(out_pixels, 0);
      }
      b.contrast.resize(tile_pixels);
      b.threshold.resize(std::size_t(width));
      b.mask.resize(tile_pixels);

      // An edge between tile pixels i0 and i1 (global p0, p1) of an axis, if any.
      auto find_edge = [&](std::size_t a, std::size_t i0, std::size_t i1, std::size_t p0, std::size_t p1) {
        const AxisPlan& plan = axes[a];
        const std::uint32_t g0 = b.code[a][i0], g1 = b.code[a][i1];
        const std::uint32_t changed = g0 ^ g1;
        if (__builtin_expect(!changed, 1) || b.mask[i0] || b.mask[i1]) return;
        // Only the coarsest changed bit can be a single boundary.
        const int bit = 31 - __builtin_clz(changed);
        const double v0 = d_value(plan, bit, p0), v1 = d_value(plan, bit, p1);
        if (std::abs(v0 - v1) * 512 < double(step_256) * double(b.contrast[i0] + b.contrast[i1])) return;
        const std::uint32_t prefix = g0 >> (bit + 1);
        const std::uint32_t block = plan.gray ? GrayToBinary(prefix) : prefix;
        const int lower = plan.gray ? int(block & 1) : 0;
        const int direction = int((g0 >> bit) & 1) == lower ? 1 : -1;
        if (direction != plan.scan.sign) return;
        const long boundary = (long(block) << (bit + 1)) + (1L << bit);
        b.edge_t[a][i0] = float(v0 / (v0 - v1));
        b.edge_c[a][i0] = float(plan.coding.offset_px + double(boundary) * plan.coding.stripe_width_px - 0.5);
      };

      // Pass 1, row by row over the tile and its halo: contrast, code words,
      // confident bits, and the edges to the previous row and along the row
      // (while the row's samples are in cache).
      for (int row = h0; row < h1; ++row) {
        const std::size_t global = std::size_t(row) * std::size_t(width);
        const std::size_t local = std::size_t(row - h0) * std::size_t(width);
        std::int32_t* __restrict contrast = b.contrast.data() + local;
        Wide* __restrict threshold = reinterpret_cast<Wide*>(b.threshold.data());
        std::uint8_t* __restrict mask = b.mask.data() + local;
        if (has_white_black) {
          const T* __restrict wr = frames + std::size_t(white) * n + global;
          const T* __restrict br = frames + std::size_t(black) * n + global;
          const std::int32_t full = std::int32_t(full_scale);
          for (int x = 0; x < width; ++x) {
            const std::int32_t c = std::int32_t(wr[x]) - std::int32_t(br[x]);
            contrast[x] = c;
            mask[x] = std::uint8_t((c < min_contrast ? kDecodeLowContrast : 0) |
                                   (options.reject_saturated && std::int32_t(wr[x]) >= full ? kDecodeSaturated : 0));
          }
        } else {
          for (int x = 0; x < width; ++x) contrast[x] = 0;
          for (const AxisPlan& plan : axes) {
            for (std::size_t bit = 0; bit < plan.plain.size(); ++bit) {
              const T* __restrict p = frames + std::size_t(plan.plain[bit]) * n + global;
              const T* __restrict q = frames + std::size_t(plan.inverse[bit]) * n + global;
              for (int x = 0; x < width; ++x) {
                contrast[x] = std::max(contrast[x], std::abs(std::int32_t(p[x]) - std::int32_t(q[x])));
              }
            }
          }
          for (int x = 0; x < width; ++x) mask[x] = contrast[x] < min_contrast ? kDecodeLowContrast : 0;
        }
        // |d| >= threshold: d trusted on its own.
        for (int x = 0; x < width; ++x) threshold[x] = Wide((confidence_256 * contrast[x] + 255) >> 8);
        for (std::size_t a = 0; a < num_axes; ++a) {
          const AxisPlan& plan = axes[a];
          std::uint16_t* __restrict code = b.code[a].data() + local;
          std::uint16_t* __restrict confident = b.confident[a].data() + local;
          for (std::size_t bit = 0; bit < plan.plain.size(); ++bit) {
            const std::uint16_t one = std::uint16_t(1u << bit);
            const T* __restrict p = frames + std::size_t(plan.plain[bit]) * n + global;
            if (plan.inverse[bit] >= 0) {
              const T* __restrict q = frames + std::size_t(plan.inverse[bit]) * n + global;
              for (int x = 0; x < width; ++x) {
                const Wide d = Wide(Wide(p[x]) - Wide(q[x]));
                const Wide magnitude = Wide(d < 0 ? -d : d);
                code[x] = std::uint16_t(code[x] | (d > 0 ? one : 0));
                confident[x] = std::uint16_t(confident[x] | (magnitude >= threshold[x] ? one : 0));
              }
            } else {
              const T* __restrict wr = frames + std::size_t(white) * n + global;
              const T* __restrict br = frames + std::size_t(black) * n + global;
              for (int x = 0; x < width; ++x) {
                const std::int32_t d2 = 2 * std::int32_t(p[x]) - std::int32_t(wr[x]) - std::int32_t(br[x]);
                const std::int32_t magnitude = d2 < 0 ? -d2 : d2;
                code[x] = std::uint16_t(code[x] | (d2 > 0 ? one : 0));
                confident[x] = std::uint16_t(confident[x] | (magnitude >= 2 * std::int32_t(threshold[x]) ? one : 0));
              }
            }
          }
          if (!options.sub_stripe) continue;
          if (plan.scan.along_rows) {
            for (int x = 0; x + 1 < width; ++x) {
              find_edge(a, local + std::size_t(x), local + std::size_t(x) + 1, global + std::size_t(x),
                        global + std::size_t(x) + 1);
            }
          } else if (row > h0) {
            const std::size_t up = local - std::size_t(width), up_global = global - std::size_t(width);
            for (int x = 0; x < width; ++x) {
              find_edge(a, up + std::size_t(x), local + std::size_t(x), up_global + std::size_t(x), global + std::size_t(x));
            }
          }
        }
      }

      // Pass 2, per axis and scan line: the per-pixel fit.
      for (std::size_t a = 0; a < num_axes; ++a) {
        const AxisPlan& plan = axes[a];
        const double w = plan.coding.stripe_width_px;
        const double inverse_w = 1.0 / w;
        const float* coarse_centre = centre[a].data();
        const std::uint16_t* code = b.code[a].data();
        const std::uint16_t* confident = b.confident[a].data();
        const float* edge_t = b.edge_t[a].data();
        const float* edge_c = b.edge_c[a].data();
        const bool along_rows = plan.scan.along_rows;
        if (!options.sub_stripe) {
          for (int row = r0; row < r1; ++row) {
            for (int x = 0; x < width; ++x) {
              const std::size_t i = std::size_t(row - h0) * std::size_t(width) + std::size_t(x);
              const std::size_t out = std::size_t(row - r0) * std::size_t(width) + std::size_t(x);
              if (b.mask[i]) continue;
              const float c = coarse_centre[code[i]];
              if (std::isnan(c)) {
                b.axis_mask[a][out] = kDecodeImpossibleCode;
              } else {
                b.coordinate[a][out] = c;
              }
            }
          }
          continue;
        }
        // Scan lines of this tile: rows r0..r1 (along rows) or every column over h0..h1.
        const int lines = along_rows ? r1 - r0 : width;
        const int length = along_rows ? width : rows;
        const std::size_t stride = along_rows ? 1 : std::size_t(width);
        const double max_rms = options.max_residual_stripes * w;
        const double max_coarse = options.max_coarse_disagreement_stripes * w;
        const int window = options.window_px;
        const int line_length = along_rows ? width : height;  // the whole scan line, for its ends
        float inverse_count[2 * 32 + 1];
        inverse_count[0] = 0;
        for (int c = 1; c <= 2 * window; ++c) inverse_count[c] = 1.0f / float(c);
        // Columns are scanned in groups side by side, row after row, so that
        // each row of the tile's buffers is read once per group, not once per column.
        const int group = along_rows ? 1 : 16;
        const int k_begin = along_rows ? 0 : r0 - h0, k_end = along_rows ? width : r1 - h0;
        const int k_offset = along_rows ? 0 : h0;  // position on the whole scan line
        for (int line0 = 0; line0 < lines; line0 += group) {
          const int g = std::min(group, lines - line0);
          auto line_start = [&](int line) {
            return along_rows ? std::size_t(r0 - h0 + line) * std::size_t(width) : std::size_t(line);
          };
          for (int k = k_begin; k < k_end; ++k) {
           for (int l = 0; l < g; ++l) {
            const int line = line0 + l;
            const std::size_t start = line_start(line);
            const std::size_t i = start + std::size_t(k) * stride;
            if (b.mask[i]) continue;
            const std::size_t out = along_rows ? std::size_t(line) * std::size_t(width) + std::size_t(k)
                                               : std::size_t(k - (r0 - h0)) * std::size_t(width) + std::size_t(line);
            const std::uint32_t word = code[i];
            const double coarse = coarse_centre[word];
            if (std::isnan(coarse)) {
              b.axis_mask[a][out] = kDecodeImpossibleCode;
              continue;
            }
            // The window: edges of intervals k - window .. k + window - 1
            // (|t - k| <= window). Moments relative to the pixel (u = t - k)
            // and to its plain decode (v = c - coarse), in single precision.
            const int lo = std::max(0, k - window), hi = std::min(length - 1, k + window);
            const float reference = float(coarse);
            float m = 0, su = 0, sv = 0, suu = 0, suv = 0, svv = 0, nearest = 1e30f;
            int before = 0, after = 0;
            // Branch-free: about half the intervals hold an edge, at random.
            for (int j = lo; j < hi; ++j) {
              const std::size_t e = start + std::size_t(j) * stride;
              const float f = edge_t[e];
              const float weight = f >= 0 ? 1.0f : 0.0f;
              const float u = float(j - k) + f, v = (edge_c[e] - reference) * weight;
              const float wu = u * weight;
              m += weight;
              su += wu;
              sv += v;
              suu += wu * u;
              suv += wu * v;
              svv += v * v;
              const int has = f >= 0;
              before += has & int(u <= 0);
              after += has & int(u >= 0);
              nearest = std::min(nearest, std::abs(u) + (1.0f - weight) * 1e30f);
            }
            // Interpolate between edges on both sides; extrapolate only by up
            // to a pixel, at the ends of the scan line (the image border). At
            // the rims of a surface, where pixels mix surface and background,
            // extrapolation is not trusted.
            const int position = k + k_offset;
            const bool line_end = position < window || position >= line_length - window;
            auto bracketed = [&](int count, int n_before, int n_after, double nearest_edge) {
              if (count < 2) return false;
              if (n_before > 0 && n_after > 0) return true;
              return line_end && nearest_edge <= 1.0;
            };
            const int count = int(m);
            if (!bracketed(count, before, after, nearest)) {
              b.axis_mask[a][out] = kDecodeUnreliable;
              continue;
            }
            // Least-squares line v = alpha + beta * u.
            const float det = m * suu - su * su;
            const float beta_f = det > 1e-6f ? (m * suv - su * sv) / det : 0.0f;
            const float inverse_m = inverse_count[count];
            const float alpha_f = (sv - beta_f * su) * inverse_m;
            double alpha = double(reference) + double(alpha_f), beta = beta_f;
            // Mean squared residual (no square root on the common path).
            double mean_square = double((svv - alpha_f * sv - beta_f * suv) * inverse_m);
            bool fitted = true;
            double rms = -1;  // computed below when needed
            if (mean_square > max_rms * max_rms && count > 3) {
              rms = std::sqrt(std::max(0.0, mean_square));
              // Slow path: drop the worst edge while the fit is poor (a depth
              // edge or a stray crossing inside the window).
              b.ft.clear();
              b.fc.clear();
              for (int j = lo; j < hi; ++j) {
                const std::size_t e = start + std::size_t(j) * stride;
                if (edge_t[e] < 0) continue;
                b.ft.push_back(j + double(edge_t[e]) - k);
                b.fc.push_back(edge_c[e]);
              }
              for (int attempt = 0; attempt < 2 && rms > max_rms && b.ft.size() > 3; ++attempt) {
                std::size_t worst = 0;
                double worst_r = -1;
                for (std::size_t e = 0; e < b.ft.size(); ++e) {
                  const double r = std::abs(b.fc[e] - alpha - beta * b.ft[e]);
                  if (r > worst_r) {
                    worst_r = r;
                    worst = e;
                  }
                }
                b.ft.erase(b.ft.begin() + std::ptrdiff_t(worst));
                b.fc.erase(b.fc.begin() + std::ptrdiff_t(worst));
                double s_t = 0, s_c = 0, s_tt = 0, s_tc = 0;
                nearest = 1e30f;
                int nb = 0, na = 0;
                for (std::size_t e = 0; e < b.ft.size(); ++e) {
                  s_t += b.ft[e];
                  s_c += b.fc[e];
                  s_tt += b.ft[e] * b.ft[e];
                  s_tc += b.ft[e] * b.fc[e];
                  nb += b.ft[e] <= 0;
                  na += b.ft[e] >= 0;
                  nearest = std::min(nearest, float(std::abs(b.ft[e])));
                }
                const double m2 = double(b.ft.size());
                const double det2 = m2 * s_tt - s_t * s_t;
                if (det2 > 1e-9) {
                  beta = (m2 * s_tc - s_t * s_c) / det2;
                  alpha = (s_c - beta * s_t) / m2;
                } else {
                  beta = 0;
                  alpha = s_c / m2;
                }
                double sum2 = 0;
                for (std::size_t e = 0; e < b.ft.size(); ++e) sum2 += std::pow(b.fc[e] - alpha - beta * b.ft[e], 2);
                rms = std::sqrt(sum2 / m2);
                fitted = bracketed(int(b.ft.size()), nb, na, nearest);
              }
              mean_square = rms * rms;
            }
            bool consistent = fitted && mean_square <= max_rms * max_rms && beta * plan.scan.sign > 0 &&
                              std::abs(alpha - coarse) <= max_coarse;
            if (consistent) {
              // Every bit the pixel decodes with confidence must agree, up to
              // half a stripe either side (the pixel's own footprint).
              // (Stripe indices are floor()ed through a positive shift.)
              const double s = (alpha + 0.5 - plan.coding.offset_px) * inverse_w + 65536.0;
              const long s_lo = long(s - 0.5) - 65536, s_hi = long(s + 0.5) - 65536;
              const std::uint32_t word_lo = std::uint32_t(plan.gray ? (s_lo ^ (s_lo >> 1)) : s_lo);
              const std::uint32_t word_hi = std::uint32_t(plan.gray ? (s_hi ^ (s_hi >> 1)) : s_hi);
              consistent = (confident[i] & (word_lo ^ word) & (word_hi ^ word)) == 0;
            }
            if (!consistent) {
              b.axis_mask[a][out] = kDecodeInconsistent;
              continue;
            }
            b.coordinate[a][out] = float(alpha);
            b.residual[a][out] = std::sqrt(float(std::max(0.0, mean_square)));
           }
          }
        }
      }

      // The tile's output: a pixel is valid only when every axis is.
      std::array<std::int64_t, 6>& counts = tile_counts[std::size_t(tile)];
      const std::size_t global0 = std::size_t(r0) * std::size_t(width);
      const std::size_t local0 = std::size_t(r0 - h0) * std::size_t(width);
      std::uint8_t* __restrict mask_out = result.mask.data() + global0;
      for (std::size_t j = 0; j < out_pixels; ++j) mask_out[j] = b.mask[local0 + j];
      for (std::size_t a = 0; a < num_axes; ++a) {
        for (std::size_t j = 0; j < out_pixels; ++j) mask_out[j] |= b.axis_mask[a][j];
      }
      for (std::size_t j = 0; j < out_pixels; ++j) {
        result.contrast[global0 + j] = float(b.contrast[local0 + j]) * inverse_full_scale;
      }
      for (std::size_t a = 0; a < num_axes; ++a) {
        float* __restrict coordinate_out = result.coordinate[a].data() + global0;
        float* __restrict residual_out = result.residual_px[a].data() + global0;
        for (std::size_t j = 0; j < out_pixels; ++j) {
          coordinate_out[j] = mask_out[j] ? kNaN : b.coordinate[a][j];
          residual_out[j] = mask_out[j] ? kNaN : b.residual[a][j];
        }
      }
      for (std::size_t j = 0; j < out_pixels; ++j) {
        const std::uint8_t m = mask_out[j] ? mask_out[j] : std::uint8_t(kDecodeValid);
        mask_out[j] = m;
        for (int bit = 0; bit < 6; ++bit) counts[std::size_t(bit)] += (m >> bit) & 1;
      }
    }
  });
  for (const auto& counts : tile_counts) {
    for (int bit = 0; bit < 6; ++bit) result.reason_count[bit] += counts[std::size_t(bit)];
  }
  result.valid_pixels = result.reason_count[0];
  return result;
}

template SpaceCodeResult DecodeSpaceCode<std::uint8_t>(const std::uint8_t*, int, int, const PatternSequence&, double,
                                                       const std::vector<ScanGeometry>&, const SpaceCodeOptions&);
template SpaceCodeResult DecodeSpaceCode<std::uint16_t>(const std::uint16_t*, int, int, const PatternSequence&, double,
                                                        const std::vector<ScanGeometry>&, const SpaceCodeOptions&);

}  // namespace polescan
