#include "polescan/decode/space_code.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <tbb/blocked_range.h>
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

long GrayToBinary(long gray, int bits) {
  long binary = gray;
  for (int shift = 1; shift < bits; shift <<= 1) binary ^= binary >> shift;
  return binary;
}

// One coded axis, prepared: where its frames are and how its stripes map.
struct AxisPlan {
  AxisCoding coding;
  bool gray = true;
  std::vector<int> plain, inverse;  // frame per bit (inverse -1 when absent)
  ScanGeometry scan;
  long possible_stripes = 0;  // stripes whose first pixel is inside the projector
};

struct Edge {
  float t;  // position along the scan line, pixels
  float c;  // projector coordinate of the boundary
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

  std::vector<AxisPlan> axes(sequence.axes.size());
  for (std::size_t a = 0; a < axes.size(); ++a) {
    AxisPlan& plan = axes[a];
    plan.coding = sequence.axes[a];
    plan.scan = scan[a];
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

  // d values are stored as int16: halved for stacks deeper than 14 bits.
  const int shift = full_scale > 16383 ? 2 : 0;
  auto frame_row = [&](int f, int row) { return stack + std::size_t(f) * n + std::size_t(row) * std::size_t(width); };

  SpaceCodeResult result;
  result.width = width;
  result.height = height;
  result.contrast.assign(n, 0.0f);
  result.mask.assign(n, 0);
  result.coordinate.assign(axes.size(), std::vector<float>(n, kNaN));
  result.residual_px.assign(axes.size(), std::vector<float>(n, kNaN));

  // Contrast (in d units) and the pixel-level masks.
  std::vector<std::int32_t> contrast_d(n, 0);
  const double min_contrast = options.min_contrast * full_scale;
  tbb::parallel_for(tbb::blocked_range<int>(0, height, 8), [&](const tbb::blocked_range<int>& rows) {
    for (int row = rows.begin(); row != rows.end(); ++row) {
      const std::size_t base = std::size_t(row) * std::size_t(width);
      if (has_white_black) {
        const T* w = frame_row(white, row);
        const T* b = frame_row(black, row);
        for (int x = 0; x < width; ++x) {
          const int c = int(w[x]) - int(b[x]);
          contrast_d[base + std::size_t(x)] = c;
          std::uint8_t m = 0;
          if (c < min_contrast) m |= kDecodeLowContrast;
          if (options.reject_saturated && double(w[x]) >= full_scale) m |= kDecodeSaturated;
          result.mask[base + std::size_t(x)] = m;
        }
      } else {
        // The largest |pattern - inverse| of the pixel.
        for (int x = 0; x < width; ++x) {
          int c = 0;
          for (const AxisPlan& plan : axes) {
            for (std::size_t bit = 0; bit < plan.plain.size(); ++bit) {
              c = std::max(c, std::abs(int(frame_row(plan.plain[bit], row)[x]) -
                                       int(frame_row(plan.inverse[bit], row)[x])));
            }
          }
          contrast_d[base + std::size_t(x)] = c;
          result.mask[base + std::size_t(x)] = c < min_contrast ? kDecodeLowContrast : 0;
        }
      }
      for (int x = 0; x < width; ++x) {
        result.contrast[base + std::size_t(x)] = float(contrast_d[base + std::size_t(x)] / full_scale);
        contrast_d[base + std::size_t(x)] >>= shift;
      }
    }
  });

  for (std::size_t a = 0; a < axes.size(); ++a) {
    const AxisPlan& plan = axes[a];
    const int bits = plan.coding.code_bits;
    const double w = plan.coding.stripe_width_px;
    // Pass 1, per pixel: d per bit, the raw code word, the plain stripe.
    std::vector<std::vector<std::int16_t>> d(static_cast<std::size_t>(bits), std::vector<std::int16_t>(n));
    std::vector<std::int32_t> code(n, 0);
    tbb::parallel_for(tbb::blocked_range<int>(0, height, 8), [&](const tbb::blocked_range<int>& rows) {
      std::vector<std::int32_t> reference(std::size_t(width), 0);
      for (int row = rows.begin(); row != rows.end(); ++row) {
        const std::size_t base = std::size_t(row) * std::size_t(width);
        std::int32_t* word = code.data() + base;
        for (int bit = 0; bit < bits; ++bit) {
          const T* p = frame_row(plan.plain[std::size_t(bit)], row);
          std::int16_t* out = d[std::size_t(bit)].data() + base;
          if (plan.inverse[std::size_t(bit)] >= 0) {
            const T* q = frame_row(plan.inverse[std::size_t(bit)], row);
            for (int x = 0; x < width; ++x) {
              const std::int32_t v = (std::int32_t(p[x]) - std::int32_t(q[x])) >> shift;
              out[x] = std::int16_t(v);
              word[x] |= std::int32_t(v > 0) << bit;
            }
          } else {
            // Against the white/black midpoint: d = pattern - (white + black) / 2.
            const T* wh = frame_row(white, row);
            const T* bl = frame_row(black, row);
            for (int x = 0; x < width; ++x) {
              const std::int32_t v2 = 2 * std::int32_t(p[x]) - std::int32_t(wh[x]) - std::int32_t(bl[x]);
              const std::int32_t v = v2 >> (shift + 1);
              out[x] = std::int16_t(v);
              word[x] |= std::int32_t(v2 > 0) << bit;
            }
          }
        }
      }
    });

    auto stripe_of_word = [&](std::int32_t word) { return plan.gray ? GrayToBinary(word, bits) : long(word); };
    // Which side of a bit-b boundary has the lower stripes: the value of bit b there.
    auto lower_side_bit = [&](long block) { return plan.gray ? int(block & 1) : 0; };

    // Pass 2, per scan line: edges, then the per-pixel fit.
    const bool along_rows = plan.scan.along_rows;
    const int lines = along_rows ? height : width;
    const int length = along_rows ? width : height;
    const std::size_t stride = along_rows ? 1 : std::size_t(width);
    std::vector<float>& coordinate = result.coordinate[a];
    std::vector<float>& residual = result.residual_px[a];
    std::vector<std::uint8_t> axis_mask(n, 0);
    tbb::parallel_for(tbb::blocked_range<int>(0, lines, along_rows ? 4 : 32), [&](const tbb::blocked_range<int>& block) {
      std::vector<Edge> edges;
      std::vector<int> first_edge(std::size_t(length) + 1);
      std::vector<double> ft, fc;
      for (int line = block.begin(); line != block.end(); ++line) {
        const std::size_t start = along_rows ? std::size_t(line) * std::size_t(width) : std::size_t(line);
        auto index = [&](int k) { return start + std::size_t(k) * stride; };
        // Edges between positions k and k + 1, in order of k.
        edges.clear();
        for (int k = 0; k + 1 < length; ++k) {
          first_edge[std::size_t(k)] = int(edges.size());
          const std::size_t i0 = index(k), i1 = index(k + 1);
          if (result.mask[i0] || result.mask[i1]) continue;
          const std::int32_t g0 = code[i0], g1 = code[i1];
          const std::int32_t changed = g0 ^ g1;
          if (!changed) continue;
          const double min_step = options.edge_min_step * 0.5 * double(contrast_d[i0] + contrast_d[i1]);
          for (int bit = 0; bit < bits; ++bit) {
            if (!((changed >> bit) & 1)) continue;
            if ((changed >> (bit + 1)) != 0) continue;  // a coarser bit changes too: not one boundary
            const double v0 = d[std::size_t(bit)][i0], v1 = d[std::size_t(bit)][i1];
            if (std::abs(v0 - v1) < min_step) continue;
            const long block_index = plan.gray ? GrayToBinary(g0 >> (bit + 1), bits - bit - 1) : long(g0 >> (bit + 1));
            const long boundary = (block_index << (bit + 1)) + (1L << bit);
            const int bit_at_k = int((g0 >> bit) & 1);
            const int direction = bit_at_k == lower_side_bit(block_index) ? 1 : -1;
            if (direction != plan.scan.sign) continue;
            const double t = k + v0 / (v0 - v1);
            edges.push_back({float(t), float(plan.coding.offset_px + double(boundary) * w - 0.5)});
          }
        }
        first_edge[std::size_t(length - 1)] = int(edges.size());
        first_edge[std::size_t(length)] = int(edges.size());

        for (int k = 0; k < length; ++k) {
          const std::size_t i = index(k);
          if (result.mask[i]) continue;
          const long stripe = stripe_of_word(code[i]);
          if (stripe >= plan.possible_stripes) {
            axis_mask[i] = kDecodeImpossibleCode;
            continue;
          }
          const double coarse = StripeCentre(plan.coding, stripe);
          if (!options.sub_stripe) {
            coordinate[i] = float(coarse);
            continue;
          }
          // Edges with |t - k| <= window: those between positions k - window and k + window.
          const int lo = first_edge[std::size_t(std::max(0, k - options.window_px))];
          const int hi = first_edge[std::size_t(std::min(length - 1, k + options.window_px))];
          ft.clear();
          fc.clear();
          bool before = false, after = false;
          for (int e = lo; e < hi; ++e) {
            const double t = edges[std::size_t(e)].t - k;
            if (std::abs(t) > options.window_px) continue;
            ft.push_back(t);
            fc.push_back(edges[std::size_t(e)].c);
            before |= t <= 0;
            after |= t >= 0;
          }
          // Interpolate between edges on both sides; extrapolate only by up
          // to a pixel, at the ends of the scan line (the image border). At
          // the rims of a surface, where the pixels mix surface and
          // background, extrapolation is not trusted.
          const bool line_end = k < options.window_px || k >= length - options.window_px;
          auto bracketed = [&]() {
            if (ft.size() < 2) return false;
            if (before && after) return true;
            if (!line_end) return false;
            double nearest = 1e30;
            for (double t : ft) nearest = std::min(nearest, std::abs(t));
            return nearest <= 1.0;
          };
          if (!bracketed()) {
            axis_mask[i] = kDecodeUnreliable;
            continue;
          }
          // Least-squares line c = alpha + beta * t; drop the worst edge while the fit is poor.
          double alpha = 0, beta = 0, rms = 0;
          for (int attempt = 0;; ++attempt) {
            const double m = double(ft.size());
            double st = 0, sc = 0, stt = 0, stc = 0;
            for (std::size_t e = 0; e < ft.size(); ++e) {
              st += ft[e];
              sc += fc[e];
              stt += ft[e] * ft[e];
              stc += ft[e] * fc[e];
            }
            const double det = m * stt - st * st;
            if (det <= 1e-9) {
              alpha = sc / m;
              beta = 0;
            } else {
              beta = (m * stc - st * sc) / det;
              alpha = (sc - beta * st) / m;
            }
            double sum2 = 0, worst = -1;
            std::size_t worst_index = 0;
            for (std::size_t e = 0; e < ft.size(); ++e) {
              const double r = fc[e] - alpha - beta * ft[e];
              sum2 += r * r;
              if (std::abs(r) > worst) {
                worst = std::abs(r);
                worst_index = e;
              }
            }
            rms = std::sqrt(sum2 / m);
            if (rms <= options.max_residual_stripes * w || ft.size() <= 3 || attempt >= 2) break;
            ft.erase(ft.begin() + std::ptrdiff_t(worst_index));
            fc.erase(fc.begin() + std::ptrdiff_t(worst_index));
            before = after = false;
            for (double t : ft) {
              before |= t <= 0;
              after |= t >= 0;
            }
            if (!bracketed()) break;
          }
          bool consistent = bracketed() && rms <= options.max_residual_stripes * w && beta * plan.scan.sign > 0 &&
                            std::abs(alpha - coarse) <= options.max_coarse_disagreement_stripes * w;
          if (consistent) {
            // Every bit the pixel decodes with confidence must agree, up to
            // half a stripe either side (the pixel's own footprint).
            const double confident = options.bit_confidence * double(contrast_d[i]);
            const long s_lo = StripeOfCoordinate(plan.coding, alpha - 0.5 * w);
            const long s_hi = StripeOfCoordinate(plan.coding, alpha + 0.5 * w);
            const long word_lo = plan.gray ? (s_lo ^ (s_lo >> 1)) : s_lo;
            const long word_hi = plan.gray ? (s_hi ^ (s_hi >> 1)) : s_hi;
            for (int bit = 0; bit < bits && consistent; ++bit) {
              const double v = d[std::size_t(bit)][i];
              if (std::abs(v) < confident) continue;
              const long b = v > 0 ? 1 : 0;
              consistent = ((word_lo >> bit) & 1) == b || ((word_hi >> bit) & 1) == b;
            }
          }
          if (!consistent) {
            axis_mask[i] = kDecodeInconsistent;
            continue;
          }
          coordinate[i] = float(alpha);
          residual[i] = float(rms);
        }
      }
    });
    for (std::size_t i = 0; i < n; ++i) result.mask[i] |= axis_mask[i];
  }

  for (std::size_t i = 0; i < n; ++i) {
    std::uint8_t& m = result.mask[i];
    if (m) {
      // A pixel is invalid on every axis when it is invalid on one.
      for (std::size_t a = 0; a < axes.size(); ++a) {
        result.coordinate[a][i] = kNaN;
        result.residual_px[a][i] = kNaN;
      }
      for (int bit = 0; bit < 6; ++bit) result.reason_count[bit] += (m >> bit) & 1;
    } else {
      m = kDecodeValid;
      ++result.valid_pixels;
    }
  }
  result.reason_count[0] = result.valid_pixels;
  return result;
}

template SpaceCodeResult DecodeSpaceCode<std::uint8_t>(const std::uint8_t*, int, int, const PatternSequence&, double,
                                                       const std::vector<ScanGeometry>&, const SpaceCodeOptions&);
template SpaceCodeResult DecodeSpaceCode<std::uint16_t>(const std::uint16_t*, int, int, const PatternSequence&, double,
                                                        const std::vector<ScanGeometry>&, const SpaceCodeOptions&);

}  // namespace polescan
