// Internal to the decoder: one tile of rows of DecodeSpaceCode, compiled once
// per instruction set (space_code_tile_*.cc include this file with
// POLESCAN_DECODE_ISA naming the set). The dispatcher in space_code.cc owns
// every allocation and the threads; this code sees only plain structs and raw
// pointers, and calls no out-of-line C++ library function, so that nothing
// compiled here for a wider instruction set can stand in for a generic copy
// at link time (test decode/isa_symbols checks the objects).
//
// Floating point is evaluated as written (no contraction into fused
// multiply-adds, no reassociation), so every instruction set gives the same
// bytes (test decode/space_code, SameBytesWithEveryInstructionSet). The
// AVX-512 and AVX2 copies run the hottest loops in intrinsics
// (space_code_tile_intrinsics.inl), the same operations on the same values
// as the portable loops beside them.
#ifndef POLESCAN_DECODE_ISA
#error "space_code_tile.inl is included by space_code_tile_<isa>.cc (and bench/decode_kernel_loops_avx512.cc) only"
#endif

#include <cstdint>
#include <cstring>
#include <limits>
#include <type_traits>

#include "polescan/decode/space_code_kernel.h"

#if defined(__AVX2__)
#include <immintrin.h>
#endif

namespace polescan::space_code_detail::POLESCAN_DECODE_ISA {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

// Local, internally linked stand-ins for std::min, std::max, std::fill,
// std::abs and std::sqrt (see the top of the file).
template <typename V>
inline V Min(V a, V b) {
  return b < a ? b : a;
}
template <typename V>
inline V Max(V a, V b) {
  return a < b ? b : a;
}
template <typename P, typename V>
inline void Fill(P begin, P end, V value) {
  for (; begin != end; ++begin) *begin = value;
}
inline std::int32_t Abs(std::int32_t v) { return v < 0 ? -v : v; }
inline float Abs(float v) { return __builtin_fabsf(v); }
inline double Abs(double v) { return __builtin_fabs(v); }
inline float Sqrt(float v) { return __builtin_sqrtf(v); }
inline double Sqrt(double v) { return __builtin_sqrt(v); }

inline std::uint32_t GrayToBinary(std::uint32_t gray) {
  gray ^= gray >> 1;
  gray ^= gray >> 2;
  gray ^= gray >> 4;
  gray ^= gray >> 8;
  return gray;
}

// The row scratch of the per-bit loops in their lane type.
template <typename L>
inline L* LanePointer(std::int32_t* wide, std::int16_t* narrow) {
  if constexpr (sizeof(L) == 2) {
    return narrow;
  } else {
    return wide;
  }
}

// Sets the padding (pad rows above and below, pad columns either side) of a
// tile buffer of `rows` x `cols` interior pixels.
template <typename V>
void FillPadding(V* buffer, int rows, int cols, int pad, V value) {
  const std::size_t pitch = std::size_t(cols + 2 * pad);
  const std::size_t total = std::size_t(rows + 2 * pad) * pitch;
  Fill(buffer, buffer + std::size_t(pad) * pitch, value);
  Fill(buffer + total - std::size_t(pad) * pitch, buffer + total, value);
  for (int r = 0; r < rows; ++r) {
    V* row = buffer + std::size_t(r + pad) * pitch;
    Fill(row, row + pad, value);
    Fill(row + pad + cols, row + pitch, value);
  }
}

#include "polescan/decode/space_code_tile_intrinsics.inl"

#include "polescan/decode/space_code_pixel.inl"

template <typename T>
void DecodeTileImpl(const KernelPlan& k, const SpaceCodeOptions& options, const T* stack, int tile,
                    const TileScratch& b, const KernelOutput& out, std::int64_t* counts) {
  // Local copies: values reached through references could alias the buffers
  // being written, which stops the loops from vectorising.
  const int cols = k.width, image_rows = k.height;
  const bool reject_saturated = options.reject_saturated;
  const bool l_sub_stripe = options.sub_stripe;
  const int l_wide_window = options.wide_window_px;
  const std::size_t plane = std::size_t(k.width) * std::size_t(k.height);
  const int l_min_contrast = k.min_contrast;
  const double l_full_scale = k.full_scale;
  const std::int32_t l_confidence_256 = k.confidence_256;
  const std::int32_t l_ratio_256 = k.ratio_256;
  const std::int32_t l_coarse_ratio_256 = k.coarse_ratio_256;
  const float l_step_factor = k.step_factor;
  const int l_window = options.window_px, l_pitch = k.pitch, l_pad = k.pad, l_halo = k.halo;
  const T* const l_frames = stack;
  const int l_white = k.white, l_black = k.black;
  const bool l_has_white_black = k.has_white_black;
  const std::size_t l_num_axes = std::size_t(k.num_axes);
  const float l_inverse_full_scale = k.inverse_full_scale;
  const KernelAxis* const axes = k.axes;
  const bool l_fallback = k.fallback && l_sub_stripe;
  const float l_interference_sigmas = k.interference_sigmas;
  // The lane type of the per-bit loops: differences of 8-bit samples fit 16
  // bits (twice the lanes per vector), those of 16-bit samples need 32.
  using Lane = std::conditional_t<sizeof(T) == 1, std::int16_t, std::int32_t>;
  const int r0 = tile * kTileRows, r1 = Min(image_rows, r0 + kTileRows);
  // The halo serves the sub-stripe fits only (whole stripes need no neighbours).
  const int l_rows_halo = l_sub_stripe ? l_halo : 0;
  const int h0 = Max(0, r0 - l_rows_halo), h1 = Min(image_rows, r1 + l_rows_halo);
  const int rows = h1 - h0;
  auto at = [&](int r, int x) { return std::size_t(r + l_pad) * std::size_t(l_pitch) + std::size_t(x + l_pad); };
  for (std::size_t a = 0; a < l_num_axes; ++a) {
    // Only the padding needs values up front; the passes write every
    // interior element (code words and edges row by row, the outputs per pixel).
    FillPadding(b.code[a], rows, cols, l_pad, std::uint16_t(0));
    FillPadding(b.confident[a], rows, cols, l_pad, std::uint16_t(0));
    FillPadding(b.strong[a], rows, cols, l_pad, std::uint16_t(0));
    FillPadding(b.edge_t[a], rows, cols, l_pad, -1.0f);
    FillPadding(b.edge_c[a], rows, cols, l_pad, 0.0f);
    FillPadding(b.edge_var[a], rows, cols, l_pad, 0.0f);
  }
  FillPadding(b.contrast, rows, cols, l_pad, 0);
  FillPadding(b.level, rows, cols, l_pad, 0);
  FillPadding(b.mask, rows, cols, l_pad, std::uint8_t(kRangeLowContrast));

  // Which axes run pass 1's sweep in 8-bit lanes (8-bit samples, every bit
  // with an inverse).
  bool byte_lanes[kMaxAxes] = {};
  for (std::size_t a = 0; a < l_num_axes; ++a) {
    bool all_inverses = sizeof(T) == 1 && l_sub_stripe;
    for (int bit = 0; bit < axes[a].coding.code_bits; ++bit) all_inverses = all_inverses && axes[a].inverse[bit] >= 0;
    byte_lanes[a] = all_inverses;
  }

  // Pass 1, row by row over the tile and its l_halo: contrast, pixel
  // masks, code words and the bits trusted on their own.
  for (int row = h0; row < h1; ++row) {
    const std::size_t global = std::size_t(row) * std::size_t(cols);
    const std::size_t local = at(row - h0, 0);
    std::int32_t* __restrict contrast = b.contrast + local;
    std::int32_t* __restrict level = b.level + local;
    Lane* __restrict threshold = LanePointer<Lane>(b.row_threshold, b.row_threshold16);
    std::uint8_t* __restrict mask = b.mask + local;
    if (l_has_white_black) {
      const T* __restrict wr = l_frames + std::size_t(l_white) * plane + global;
      const T* __restrict br = l_frames + std::size_t(l_black) * plane + global;
      const std::int32_t full = std::int32_t(l_full_scale);
      #pragma omp simd
      for (int x = 0; x < cols; ++x) {
        const std::int32_t c = std::int32_t(wr[x]) - std::int32_t(br[x]);
        contrast[x] = c;
        level[x] = std::int32_t(wr[x]) + std::int32_t(br[x]);
        const std::int32_t saturated = std::int32_t(reject_saturated) & std::int32_t(std::int32_t(wr[x]) >= full);
        mask[x] = std::uint8_t((c < l_min_contrast ? kRangeLowContrast : 0) | (saturated ? kRangeSaturated : 0));
      }
    } else {
      for (int x = 0; x < cols; ++x) contrast[x] = 0;
      for (std::size_t a = 0; a < l_num_axes; ++a) {
        const KernelAxis& plan = axes[a];
        for (std::size_t bit = 0; bit < std::size_t(plan.coding.code_bits); ++bit) {
          const T* __restrict p = l_frames + std::size_t(plan.plain[bit]) * plane + global;
          const T* __restrict q = l_frames + std::size_t(plan.inverse[bit]) * plane + global;
          #pragma omp simd
          for (int x = 0; x < cols; ++x) {
            contrast[x] = Max(contrast[x], Abs(std::int32_t(p[x]) - std::int32_t(q[x])));
          }
        }
      }
      #pragma omp simd
      for (int x = 0; x < cols; ++x) mask[x] = contrast[x] < l_min_contrast ? kRangeLowContrast : 0;
      // Without white and black frames every bit has an inverse, and
      // pattern + inverse is the level white + black would be.
      const T* __restrict p0 = l_frames + std::size_t(axes[0].plain[0]) * plane + global;
      const T* __restrict q0 = l_frames + std::size_t(axes[0].inverse[0]) * plane + global;
      #pragma omp simd
      for (int x = 0; x < cols; ++x) level[x] = std::int32_t(p0[x]) + std::int32_t(q0[x]);
    }
    // |d| >= threshold: d trusted on its own.
    #pragma omp simd
    for (int x = 0; x < cols; ++x) threshold[x] = Lane((l_confidence_256 * contrast[x] + 255) >> 8);
    const bool halo_row = row < r0 || row >= r1;
    for (std::size_t a = 0; a < l_num_axes; ++a) {
      const KernelAxis& plan = axes[a];
      // The halo rows serve only the fits of an axis scanned along columns:
      // one scanned along rows reads nothing of them.
      if (halo_row && plan.scan.along_rows) continue;
      std::uint16_t* __restrict code = b.code[a] + local;
      std::uint16_t* __restrict confident = b.confident[a] + local;
      std::uint16_t* __restrict strong = b.strong[a] + local;
      Lane* __restrict strong_threshold = LanePointer<Lane>(b.row_strong, b.row_strong16);
      if (!l_sub_stripe) {
        // Whole stripes need the code words only.
        Fill(code, code + cols, std::uint16_t(0));
        for (std::size_t bit = 0; bit < std::size_t(plan.coding.code_bits); ++bit) {
          const std::uint16_t one = std::uint16_t(1u << bit);
          const T* __restrict p = l_frames + std::size_t(plan.plain[bit]) * plane + global;
          if (plan.inverse[bit] >= 0) {
            const T* __restrict q = l_frames + std::size_t(plan.inverse[bit]) * plane + global;
            #pragma omp simd
            for (int x = 0; x < cols; ++x) code[x] |= std::uint16_t(one & std::uint16_t(-std::int32_t(p[x] > q[x])));
          } else {
            const T* __restrict wr = l_frames + std::size_t(l_white) * plane + global;
            const T* __restrict br = l_frames + std::size_t(l_black) * plane + global;
            #pragma omp simd
            for (int x = 0; x < cols; ++x) {
              code[x] |= std::uint16_t(one & std::uint16_t(-std::int32_t(2 * Lane(p[x]) > Lane(wr[x]) + Lane(br[x]))));
            }
          }
        }
        continue;
      }
      // The bits above the reference's (runs beyond
      // interference_reference_max_run_stripes), bound by the contrast.
      const std::int32_t coarsest_bits = plan.coarse_bits & ~plan.reference_bits;
      // A swing falls short only by more than interference_noise_sigmas of
      // the noise of its d (SpaceCodeOptions::interference_noise_sigmas):
      // the bounds are lowered by that margin (in samples; doubled for the
      // coarsest bits' bound of a sequence without inverses, whose
      // magnitudes are 2 p - white - black).
      std::int32_t* __restrict margin = b.row_fit_flags;
      {
        const float c0 = plan.noise_c0, c1 = plan.noise_c1, k_sigma = l_interference_sigmas;
        #pragma omp simd
        for (int x = 0; x < cols; ++x) {
          const float variance = c0 + c1 * float(level[x]);
          margin[x] = std::int32_t(k_sigma * Sqrt(variance > 0.0f ? variance : 0.0f) + 0.5f);
        }
      }
      const std::int32_t coarse_margin_factor = plan.all_inverses ? 1 : 2;
      // Each pixel's next one along the scan line; the last pixel of a scan
      // line (and the tile's last row for a column scan) has none, so the
      // edges' raw material is tracked for pixels [0, tracked).
      const bool along_rows = plan.scan.along_rows;
      const std::size_t next = along_rows ? 1 : std::size_t(cols);
      const int tracked = along_rows ? cols - 1 : (row + 1 < h1 ? cols : 0);
      if constexpr (sizeof(T) == 1) {
        if (byte_lanes[a]) {
          // 8-bit samples whose bits all have inverses: the sweep in 8-bit
          // lanes (twice the lanes of the 16-bit one below, and the same
          // words, edges and bits). p > q is the code bit, |p - q| = max -
          // min the magnitude, and every bound is at most 255 (the ratios
          // are at most 1); the words are built in two byte planes, bits
          // 0-7 and 8-15, and the edges keep the coarsest changed bit (as a
          // power of two, in the planes of its byte) and both magnitudes:
          // the signs follow from the code bit, since they differ.
          // The row planes (kBytePlanes of them).
          auto plane_row = [&](int index) { return b.row_bytes + std::size_t(index) * std::size_t(cols); };
          std::uint8_t *__restrict code_lo = plane_row(0), *__restrict code_hi = plane_row(1);
          std::uint8_t *__restrict trust_lo = plane_row(2), *__restrict trust_hi = plane_row(3);
          std::uint8_t *__restrict full_lo = plane_row(4), *__restrict full_hi = plane_row(5);
          std::uint8_t *__restrict change_lo = plane_row(6), *__restrict change_hi = plane_row(7);
          std::uint8_t *__restrict m0_row = plane_row(8), *__restrict m1_row = plane_row(9);
          std::uint8_t* __restrict trust_bound = plane_row(10);
          std::uint8_t* __restrict medium_bound = plane_row(11);
          std::uint8_t* __restrict coarse_bound = plane_row(kBytePlanes - 1);
          const int bits = plan.coding.code_bits;
          #pragma omp simd
          for (int x = 0; x < cols; ++x) {
            const Lane t = threshold[x];
            trust_bound[x] = std::uint8_t(t < 0 ? 0 : t);
            const std::int32_t c = contrast[x] < 0 ? 0 : contrast[x];
            const std::int32_t coarse = l_coarse_ratio_256 > 0 ? ((l_coarse_ratio_256 * c + 255) >> 8) - margin[x] : 0;
            coarse_bound[x] = std::uint8_t(coarse < 0 ? 0 : coarse);
            medium_bound[x] = 0;
          }
          for (int bit = 0; bit < bits; ++bit) {
            if (!((plan.reference_bits >> bit) & 1)) continue;
            const std::uint8_t* __restrict p = l_frames + std::size_t(plan.plain[bit]) * plane + global;
            const std::uint8_t* __restrict q = l_frames + std::size_t(plan.inverse[bit]) * plane + global;
            #pragma omp simd
            for (int x = 0; x < cols; ++x) {
              const std::uint8_t magnitude = std::uint8_t(Max(p[x], q[x]) - Min(p[x], q[x]));
              medium_bound[x] = Max(magnitude, medium_bound[x]);
            }
          }
          #pragma omp simd
          for (int x = 0; x < cols; ++x) {
            const std::int32_t medium = ((l_ratio_256 * std::int32_t(medium_bound[x]) + 255) >> 8) - margin[x];
            medium_bound[x] = std::uint8_t(medium < 0 ? 0 : medium);
          }
          auto bound8_of = [&](int bit) -> const std::uint8_t* {
            return ((coarsest_bits >> bit) & 1) ? coarse_bound : medium_bound;
          };
          // One sweep per bit or pair of bits (a pair never straddles the
          // byte planes: it starts at an even bit).
          for (int bit = 0; bit < bits;) {
            const int width = bit + 1 < bits ? 2 : 1;
            const bool high = bit >= 8;
            const int shift = bit & 7;
            const std::uint8_t one_a = std::uint8_t(1u << shift), one_b = std::uint8_t(width == 2 ? 2u << shift : 0u);
            std::uint8_t* __restrict code8 = high ? code_hi : code_lo;
            std::uint8_t* __restrict trust8 = high ? trust_hi : trust_lo;
            std::uint8_t* __restrict full8 = high ? full_hi : full_lo;
            // What the planes keep of what they hold: nothing on their first sweep.
            const std::uint8_t keep = (bit == 0 || bit == 8) ? 0 : 0xff;
            const std::uint8_t keep_edge = bit == 0 ? 0 : 0xff;
            const std::uint8_t* __restrict pa = l_frames + std::size_t(plan.plain[bit]) * plane + global;
            const std::uint8_t* __restrict qa = l_frames + std::size_t(plan.inverse[bit]) * plane + global;
            const int bit_b = width == 2 ? bit + 1 : bit;
            const std::uint8_t* __restrict pb = l_frames + std::size_t(plan.plain[bit_b]) * plane + global;
            const std::uint8_t* __restrict qb = l_frames + std::size_t(plan.inverse[bit_b]) * plane + global;
            const std::uint8_t* __restrict bound_a = bound8_of(bit);
            const std::uint8_t* __restrict bound_b = bound8_of(bit_b);
            const std::uint8_t *pa_row = pa, *qa_row = qa, *pb_row = pb, *qb_row = qb, *trust_row = trust_bound;
            std::uint8_t *code_row = code8, *trust_row8 = trust8, *full_row = full8, *m0_plane = m0_row, *m1_plane = m1_row;
            // (A single bit runs as a pair whose second bit has no weight.)
            const std::uint8_t use_b = width == 2 ? 0xff : 0;
            // The sweep, for a pair in the low plane or in the high one (which
            // also clears the low plane's changes: the coarsest wins).
            // (Every pointer a local restrict copy: captured ones are not.)
            auto sweep = [&](auto high_constant) {
              constexpr bool kHigh = decltype(high_constant)::value;
              const std::uint8_t *__restrict pa = pa_row, *__restrict qa = qa_row, *__restrict pb = pb_row,
                                 *__restrict qb = qb_row, *__restrict pna = pa_row + next, *__restrict qna = qa_row + next,
                                 *__restrict pnb = pb_row + next, *__restrict qnb = qb_row + next;
              const std::uint8_t *__restrict bound_a = bound8_of(bit), *__restrict bound_b = bound8_of(bit_b),
                                 *__restrict trust_bound = trust_row;
              std::uint8_t *__restrict code8 = code_row, *__restrict trust8 = trust_row8, *__restrict full8 = full_row;
              std::uint8_t *__restrict m0_row = m0_plane, *__restrict m1_row = m1_plane;
              std::uint8_t* __restrict change8 = kHigh ? change_hi : change_lo;
              std::uint8_t* __restrict cleared = kHigh ? change_lo : nullptr;
              int x_sweep = 0;
#if defined(__AVX2__)
              const SweepArgs sweep_args{pa, qa, pb, qb, next, trust_bound, bound_a, bound_b, code8, trust8,
                                         full8, change8, cleared, m0_row, m1_row, one_a, one_b, keep,
                                         keep_edge, use_b != 0};
#if defined(__AVX512F__)
              x_sweep = SweepPairAvx512<kHigh>(sweep_args, tracked);
#else
              x_sweep = SweepPairAvx2<kHigh>(sweep_args, tracked);
#endif
#endif
              #pragma omp simd
              for (int x = x_sweep; x < tracked; ++x) {
                const std::uint8_t ga = std::uint8_t(-std::int32_t(pa[x] > qa[x]));
                const std::uint8_t gb = std::uint8_t(-std::int32_t(pb[x] > qb[x]) & use_b);
                const std::uint8_t gna = std::uint8_t(-std::int32_t(pna[x] > qna[x]));
                const std::uint8_t gnb = std::uint8_t(-std::int32_t(pnb[x] > qnb[x]) & use_b);
                const std::uint8_t ma = std::uint8_t(Max(pa[x], qa[x]) - Min(pa[x], qa[x]));
                const std::uint8_t mb = std::uint8_t(Max(pb[x], qb[x]) - Min(pb[x], qb[x]));
                const std::uint8_t mna = std::uint8_t(Max(pna[x], qna[x]) - Min(pna[x], qna[x]));
                const std::uint8_t mnb = std::uint8_t(Max(pnb[x], qnb[x]) - Min(pnb[x], qnb[x]));
                code8[x] = std::uint8_t((code8[x] & keep) | (one_a & ga) | (one_b & gb));
                trust8[x] = std::uint8_t((trust8[x] & keep) | (one_a & -std::int32_t(ma >= trust_bound[x])) |
                                         (one_b & -std::int32_t(mb >= trust_bound[x])));
                full8[x] = std::uint8_t((full8[x] & keep) | (one_a & -std::int32_t(ma >= bound_a[x])) |
                                        (one_b & -std::int32_t(mb >= bound_b[x])));
                const std::uint8_t ca = std::uint8_t(ga ^ gna), cb = std::uint8_t(gb ^ gnb);
                std::uint8_t changed = std::uint8_t(change8[x] & keep);
                changed = std::uint8_t((one_a & ca) | (changed & ~ca));
                changed = std::uint8_t((one_b & cb) | (changed & ~cb));
                change8[x] = changed;
                if constexpr (kHigh) cleared[x] = std::uint8_t(cleared[x] & ~(ca | cb));
                std::uint8_t v0 = std::uint8_t(m0_row[x] & keep_edge), v1 = std::uint8_t(m1_row[x] & keep_edge);
                v0 = std::uint8_t((ma & ca) | (v0 & ~ca));
                v0 = std::uint8_t((mb & cb) | (v0 & ~cb));
                v1 = std::uint8_t((mna & ca) | (v1 & ~ca));
                v1 = std::uint8_t((mnb & cb) | (v1 & ~cb));
                m0_row[x] = v0;
                m1_row[x] = v1;
              }
            };
            if (high) {
              sweep(std::true_type());
            } else {
              sweep(std::false_type());
            }
            #pragma omp simd
            for (int x = tracked; x < cols; ++x) {
              const std::uint8_t ga = std::uint8_t(-std::int32_t(pa[x] > qa[x]));
              const std::uint8_t gb = std::uint8_t(-std::int32_t(pb[x] > qb[x]) & use_b);
              const std::uint8_t ma = std::uint8_t(Max(pa[x], qa[x]) - Min(pa[x], qa[x]));
              const std::uint8_t mb = std::uint8_t(Max(pb[x], qb[x]) - Min(pb[x], qb[x]));
              code8[x] = std::uint8_t((code8[x] & keep) | (one_a & ga) | (one_b & gb));
              trust8[x] = std::uint8_t((trust8[x] & keep) | (one_a & -std::int32_t(ma >= trust_bound[x])) |
                                       (one_b & -std::int32_t(mb >= trust_bound[x])));
              full8[x] = std::uint8_t((full8[x] & keep) | (one_a & -std::int32_t(ma >= bound_a[x])) |
                                      (one_b & -std::int32_t(mb >= bound_b[x])));
            }
            bit += width;
          }
          // The words, edges and magnitudes in the 16-bit and float arrays
          // of the passes after this one (the high planes hold nothing for
          // eight bits or fewer).
          const std::uint8_t high_used = bits > 8 ? 0xff : 0;
          std::uint16_t* __restrict change_bit = b.edge_bit[a] + local;
          float* __restrict v0_out = b.edge_t[a] + local;
          float* __restrict v1_out = b.edge_c[a] + local;
          #pragma omp simd
          for (int x = 0; x < cols; ++x) {
            code[x] = std::uint16_t(code_lo[x] | ((code_hi[x] & high_used) << 8));
            confident[x] = std::uint16_t(trust_lo[x] | ((trust_hi[x] & high_used) << 8));
            strong[x] = std::uint16_t(full_lo[x] | ((full_hi[x] & high_used) << 8));
          }
          #pragma omp simd
          for (int x = 0; x < tracked; ++x) {
            const std::int32_t h = change_lo[x] | ((change_hi[x] & high_used) << 8);
            const std::int32_t positive = (code[x] & h) != 0;  // d > 0 at the pixel, so dn <= 0
            const std::int32_t m0 = m0_row[x], m1 = m1_row[x];
            change_bit[x] = std::uint16_t(h);
            v0_out[x] = float(positive ? m0 : -m0);
            v1_out[x] = float(positive ? -m1 : m1);
          }
          continue;
        }
      }
      // When bits 0 and 1 both have inverses the first two-bit sweep below
      // writes the row's arrays instead of adding to them (no clearing pass).
      const bool pair_first = plan.coding.code_bits >= 2 && plan.inverse[0] >= 0 && plan.inverse[1] >= 0;
      if (!pair_first) {
        Fill(code, code + cols, std::uint16_t(0));
        Fill(confident, confident + cols, std::uint16_t(0));
        Fill(strong, strong + cols, std::uint16_t(0));
      }
      // The interference test's reference: the largest swing among the
      // medium bits (see SpaceCodeOptions::interference_ratio).
      Fill(strong_threshold, strong_threshold + cols, Lane(0));
      for (std::size_t bit = 0; bit < std::size_t(plan.coding.code_bits); ++bit) {
        if (!((plan.reference_bits >> bit) & 1)) continue;
        const T* __restrict p = l_frames + std::size_t(plan.plain[bit]) * plane + global;
        const T* __restrict q = plan.inverse[bit] >= 0 ? l_frames + std::size_t(plan.inverse[bit]) * plane + global : nullptr;
        const T* __restrict wr = l_has_white_black ? l_frames + std::size_t(l_white) * plane + global : nullptr;
        const T* __restrict br = l_has_white_black ? l_frames + std::size_t(l_black) * plane + global : nullptr;
        if (q) {
          #pragma omp simd
          for (int x = 0; x < cols; ++x) {
            const Lane d = Lane(Lane(p[x]) - Lane(q[x]));
            const Lane magnitude = Max(d, Lane(-d));
            strong_threshold[x] = Max(magnitude, strong_threshold[x]);
          }
        } else {
          #pragma omp simd
          for (int x = 0; x < cols; ++x) {
            const Lane d2 = Lane(2 * Lane(p[x]) - Lane(wr[x]) - Lane(br[x]));
            const Lane magnitude = Lane(Max(d2, Lane(-d2)) / 2);
            strong_threshold[x] = Max(magnitude, strong_threshold[x]);
          }
        }
      }
      #pragma omp simd
      for (int x = 0; x < cols; ++x) {
        const std::int32_t medium = ((l_ratio_256 * std::int32_t(strong_threshold[x]) + 255) >> 8) - margin[x];
        strong_threshold[x] = Lane(medium < 0 ? 0 : medium);
      }
      // The coarsest bits' bound: a fraction of the contrast.
      Lane* __restrict coarse_threshold = LanePointer<Lane>(b.row_coarse, b.row_coarse16);
      #pragma omp simd
      for (int x = 0; x < cols; ++x) {
        const std::int32_t coarse = l_coarse_ratio_256 > 0
                                        ? ((l_coarse_ratio_256 * contrast[x] + 255) >> 8) - coarse_margin_factor * margin[x]
                                        : 0;
        coarse_threshold[x] = Lane(coarse < 0 ? 0 : coarse);
      }
      // Each bit's bound (the medium and finer bits: strong_threshold).
      auto bound_of = [&](std::size_t bit) -> const Lane* {
        return ((coarsest_bits >> bit) & 1) ? coarse_threshold : strong_threshold;
      };
      // The edges' raw material, in the same sweep (while the pixel's and
      // its scan-line neighbour's samples are in cache): per pixel, the
      // coarsest bit whose sign differs from the next pixel's along the scan
      // line, and both pixels' doubled differences for it (2 (p - q), or
      // 2 p - white - black), bits taken finest first so that the coarsest
      // changed one is left. Pass 2 turns them into edges.
      std::uint16_t* __restrict change_bit = b.edge_bit[a] + local;
      Lane* __restrict d0_row = LanePointer<Lane>(b.row_d0, b.row_d016);
      Lane* __restrict d1_row = LanePointer<Lane>(b.row_d1, b.row_d116);
      if (!pair_first) {
        Fill(change_bit, change_bit + cols, std::uint16_t(0));
        Fill(d0_row, d0_row + cols, Lane(0));
        Fill(d1_row, d1_row + cols, Lane(0));
      }
      std::size_t bit = 0;
      // Two bits with inverses per sweep over the row's arrays (half their
      // loads and stores), the lower one applied first.
      for (; bit + 1 < std::size_t(plan.coding.code_bits) && plan.inverse[bit] >= 0 && plan.inverse[bit + 1] >= 0; bit += 2) {
        const std::uint16_t one_a = std::uint16_t(1u << bit), one_b = std::uint16_t(2u << bit);
        const T* __restrict pa = l_frames + std::size_t(plan.plain[bit]) * plane + global;
        const T* __restrict qa = l_frames + std::size_t(plan.inverse[bit]) * plane + global;
        const T* __restrict pb = l_frames + std::size_t(plan.plain[bit + 1]) * plane + global;
        const T* __restrict qb = l_frames + std::size_t(plan.inverse[bit + 1]) * plane + global;
        const T* __restrict pna = pa + next;
        const T* __restrict qna = qa + next;
        const T* __restrict pnb = pb + next;
        const T* __restrict qnb = qb + next;
        const Lane* __restrict bound_a = bound_of(bit);
        const Lane* __restrict bound_b = bound_of(bit + 1);
        // What the arrays keep of what they hold: nothing on the first sweep.
        const std::uint16_t keep = bit == 0 ? std::uint16_t(0) : std::uint16_t(0xffff);
        const Lane keep_lane = bit == 0 ? Lane(0) : Lane(-1);
        #pragma omp simd
        for (int x = 0; x < tracked; ++x) {
          const Lane da = Lane(Lane(pa[x]) - Lane(qa[x])), db = Lane(Lane(pb[x]) - Lane(qb[x]));
          const Lane dna = Lane(Lane(pna[x]) - Lane(qna[x])), dnb = Lane(Lane(pnb[x]) - Lane(qnb[x]));
          const Lane ma = Max(da, Lane(-da)), mb = Max(db, Lane(-db));
          code[x] = std::uint16_t((code[x] & keep) | (one_a & std::uint16_t(-std::int32_t(da > 0))) |
                                  (one_b & std::uint16_t(-std::int32_t(db > 0))));
          confident[x] = std::uint16_t((confident[x] & keep) | (one_a & std::uint16_t(-std::int32_t(ma >= threshold[x]))) |
                                       (one_b & std::uint16_t(-std::int32_t(mb >= threshold[x]))));
          strong[x] = std::uint16_t((strong[x] & keep) | (one_a & std::uint16_t(-std::int32_t(ma >= bound_a[x]))) |
                                    (one_b & std::uint16_t(-std::int32_t(mb >= bound_b[x]))));
          const Lane ca = Lane(-Lane((da > 0) != (dna > 0))), cb = Lane(-Lane((db > 0) != (dnb > 0)));
          std::uint16_t changed = std::uint16_t(change_bit[x] & keep);
          changed = std::uint16_t((one_a & std::uint16_t(ca)) | (changed & ~std::uint16_t(ca)));
          changed = std::uint16_t((one_b & std::uint16_t(cb)) | (changed & ~std::uint16_t(cb)));
          change_bit[x] = changed;
          Lane v0 = Lane(d0_row[x] & keep_lane), v1 = Lane(d1_row[x] & keep_lane);
          v0 = Lane((Lane(2 * da) & ca) | (v0 & ~ca));
          v0 = Lane((Lane(2 * db) & cb) | (v0 & ~cb));
          v1 = Lane((Lane(2 * dna) & ca) | (v1 & ~ca));
          v1 = Lane((Lane(2 * dnb) & cb) | (v1 & ~cb));
          d0_row[x] = v0;
          d1_row[x] = v1;
        }
        #pragma omp simd
        for (int x = tracked; x < cols; ++x) {
          const Lane da = Lane(Lane(pa[x]) - Lane(qa[x])), db = Lane(Lane(pb[x]) - Lane(qb[x]));
          const Lane ma = Max(da, Lane(-da)), mb = Max(db, Lane(-db));
          code[x] = std::uint16_t((code[x] & keep) | (one_a & std::uint16_t(-std::int32_t(da > 0))) |
                                  (one_b & std::uint16_t(-std::int32_t(db > 0))));
          confident[x] = std::uint16_t((confident[x] & keep) | (one_a & std::uint16_t(-std::int32_t(ma >= threshold[x]))) |
                                       (one_b & std::uint16_t(-std::int32_t(mb >= threshold[x]))));
          strong[x] = std::uint16_t((strong[x] & keep) | (one_a & std::uint16_t(-std::int32_t(ma >= bound_a[x]))) |
                                    (one_b & std::uint16_t(-std::int32_t(mb >= bound_b[x]))));
        }
      }
      for (; bit < std::size_t(plan.coding.code_bits); ++bit) {
        const std::uint16_t one = std::uint16_t(1u << bit);
        const T* __restrict p = l_frames + std::size_t(plan.plain[bit]) * plane + global;
        const Lane* __restrict bound = bound_of(bit);
        // Without an inverse the doubled difference 2 p - white - black
        // swings by the contrast, |d| with one by the contrast too: the
        // doubled magnitude is held against twice a bound in |d| units
        // (strong_threshold), and against the contrast's fraction itself.
        const Lane bound_factor = Lane(((coarsest_bits >> bit) & 1) ? 1 : 2);
        if (plan.inverse[bit] >= 0) {
          const T* __restrict q = l_frames + std::size_t(plan.inverse[bit]) * plane + global;
          const T* __restrict pn = p + next;
          const T* __restrict qn = q + next;
          #pragma omp simd
          for (int x = 0; x < tracked; ++x) {
            const Lane d = Lane(Lane(p[x]) - Lane(q[x]));
            const Lane dn = Lane(Lane(pn[x]) - Lane(qn[x]));
            const Lane magnitude = Max(d, Lane(-d));
            code[x] |= std::uint16_t(one & std::uint16_t(-std::int32_t(d > 0)));
            confident[x] |= std::uint16_t(one & std::uint16_t(-std::int32_t(magnitude >= threshold[x])));
            strong[x] |= std::uint16_t(one & std::uint16_t(-std::int32_t(magnitude >= bound[x])));
            // (Bit masks, not selects: selects stop vectorisation without AVX-512.)
            const Lane changes = Lane(-Lane((d > 0) != (dn > 0)));
            change_bit[x] = std::uint16_t((one & std::uint16_t(changes)) | (change_bit[x] & ~std::uint16_t(changes)));
            d0_row[x] = Lane((Lane(2 * d) & changes) | (d0_row[x] & ~changes));
            d1_row[x] = Lane((Lane(2 * dn) & changes) | (d1_row[x] & ~changes));
          }
          #pragma omp simd
          for (int x = tracked; x < cols; ++x) {
            const Lane d = Lane(Lane(p[x]) - Lane(q[x]));
            const Lane magnitude = Max(d, Lane(-d));
            code[x] |= std::uint16_t(one & std::uint16_t(-std::int32_t(d > 0)));
            confident[x] |= std::uint16_t(one & std::uint16_t(-std::int32_t(magnitude >= threshold[x])));
            strong[x] |= std::uint16_t(one & std::uint16_t(-std::int32_t(magnitude >= bound[x])));
          }
        } else {
          const T* __restrict wr = l_frames + std::size_t(l_white) * plane + global;
          const T* __restrict br = l_frames + std::size_t(l_black) * plane + global;
          const T* __restrict pn = p + next;
          const T* __restrict wn = wr + next;
          const T* __restrict bn = br + next;
          #pragma omp simd
          for (int x = 0; x < tracked; ++x) {
            const Lane d2 = Lane(2 * Lane(p[x]) - Lane(wr[x]) - Lane(br[x]));
            const Lane d2n = Lane(2 * Lane(pn[x]) - Lane(wn[x]) - Lane(bn[x]));
            const Lane magnitude = Max(d2, Lane(-d2));
            code[x] |= std::uint16_t(one & std::uint16_t(-std::int32_t(d2 > 0)));
            confident[x] |= std::uint16_t(one & std::uint16_t(-std::int32_t(magnitude >= 2 * threshold[x])));
            strong[x] |= std::uint16_t(one & std::uint16_t(-std::int32_t(magnitude >= bound_factor * bound[x])));
            const Lane changes = Lane(-Lane((d2 > 0) != (d2n > 0)));
            change_bit[x] = std::uint16_t((one & std::uint16_t(changes)) | (change_bit[x] & ~std::uint16_t(changes)));
            d0_row[x] = Lane((d2 & changes) | (d0_row[x] & ~changes));
            d1_row[x] = Lane((d2n & changes) | (d1_row[x] & ~changes));
          }
          #pragma omp simd
          for (int x = tracked; x < cols; ++x) {
            const Lane d2 = Lane(2 * Lane(p[x]) - Lane(wr[x]) - Lane(br[x]));
            const Lane magnitude = Max(d2, Lane(-d2));
            code[x] |= std::uint16_t(one & std::uint16_t(-std::int32_t(d2 > 0)));
            confident[x] |= std::uint16_t(one & std::uint16_t(-std::int32_t(magnitude >= 2 * threshold[x])));
            strong[x] |= std::uint16_t(one & std::uint16_t(-std::int32_t(magnitude >= bound_factor * bound[x])));
          }
        }
      }
      // Halved back (exactly: the values are integers below 2^18).
      float* __restrict v0 = b.edge_t[a] + local;
      float* __restrict v1 = b.edge_c[a] + local;
      #pragma omp simd
      for (int x = 0; x < tracked; ++x) {
        v0[x] = 0.5f * float(d0_row[x]);
        v1[x] = 0.5f * float(d1_row[x]);
      }
    }
  }

  for (std::size_t a = 0; a < l_num_axes; ++a) {
    const KernelAxis& plan = axes[a];
    const float w = float(plan.coding.stripe_width_px);
    const float offset_px = float(plan.coding.offset_px);
    const std::int32_t possible = std::int32_t((plan.possible_stripes < (1L << 30) ? plan.possible_stripes : (1L << 30)));
    const bool along_rows = plan.scan.along_rows;
    const std::size_t step = along_rows ? 1 : std::size_t(l_pitch);           // to the next pixel in the tile
    const std::uint16_t* __restrict code = b.code[a];
    const std::uint16_t* __restrict confident = b.confident[a];
    float* __restrict edge_t = b.edge_t[a];
    float* __restrict edge_c = b.edge_c[a];
    float* __restrict edge_var = b.edge_var[a];
    // Branch-free Gray-or-binary: all ones for Gray code, else zero.
    const std::uint32_t gray_mask = plan.gray ? 0xffffffffu : 0u;
    const std::int32_t gray_mask_signed = plan.gray ? -1 : 0;
    const std::int32_t gray_bit = plan.gray ? 1 : 0;
    const std::int32_t rising_wanted = plan.scan.sign > 0 ? 1 : 0;
    if (!options.sub_stripe) {
      for (int row = r0; row < r1; ++row) {
        const std::size_t base = at(row - h0, 0);
        const std::size_t out_base = std::size_t(row - r0) * std::size_t(cols);
        const std::uint8_t* __restrict pixel_mask = b.mask + base;
        const std::uint16_t* __restrict word = code + base;
        std::uint8_t* __restrict axis_mask = b.axis_mask[a] + out_base;
        std::uint8_t* __restrict axis_estimate = b.axis_estimate[a] + out_base;
        std::uint8_t* __restrict axis_reason = b.axis_reason[a] + out_base;
        float* __restrict coordinate = out.coordinate[a] + std::size_t(row) * std::size_t(cols);
        float* __restrict residual = out.residual[a] + std::size_t(row) * std::size_t(cols);
        #pragma omp simd
        for (int x = 0; x < cols; ++x) {
          const std::uint32_t g = std::uint32_t(word[x]);
          const std::int32_t stripe = std::int32_t(g ^ (gray_mask & (GrayToBinary(g) ^ g)));
          const std::int32_t masked = pixel_mask[x] != 0;
          const std::int32_t impossible = stripe >= possible;
          axis_mask[x] = std::uint8_t(kRangeImpossibleCode & -(impossible & (masked ^ 1)));
          coordinate[x] = (masked | impossible) ? kNaN : offset_px + (float(stripe) + 0.5f) * w - 0.5f;
          residual[x] = kNaN;
          axis_estimate[x] = std::uint8_t((masked | impossible) ? 0 : std::uint8_t(RangeEstimate::kStripeCode));
          axis_reason[x] = std::uint8_t(impossible & (masked ^ 1) ? std::uint8_t(RangeReason::kImpossibleCode) : 0);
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
      Fill(edge_t + at(rows - 1, 0), edge_t + at(rows - 1, 0) + cols, -1.0f);
    }
    const std::uint16_t* __restrict change_bit = b.edge_bit[a];
    // (Along rows, only the tile's own rows: pass 1 skipped the halo's.)
    const int first_edge_row = along_rows ? r0 - h0 : 0;
    const int end_edge_row = along_rows ? r1 - h0 : edge_rows;
    // The noise of d (SpaceCodeOptions::fallback's weak edges and weights).
    const float noise_c0 = plan.noise_c0, noise_c1 = plan.noise_c1;
    const float weak_k2 = l_fallback ? k.weak_k2 : 1e30f;
    for (int r = first_edge_row; r < end_edge_row; ++r) {
      const std::size_t base = at(r, 0);
      const std::uint8_t* __restrict pixel_mask = b.mask;
      const std::int32_t* __restrict contrast = b.contrast;
      const std::int32_t* __restrict level = b.level;
      #pragma omp simd
      for (int x = 0; x < edge_columns; ++x) {
        const std::size_t i = base + std::size_t(x);
        const std::int32_t g0 = code[i];
        const std::int32_t usable = std::int32_t(pixel_mask[i] | pixel_mask[i + step]) == 0;
        // The coarsest changed bit, as a power of two (0: none or unusable).
        const std::int32_t h = change_bit[i] & -usable;
        const std::int32_t s0 = std::int32_t(std::uint32_t(g0) ^ (gray_mask & (GrayToBinary(std::uint32_t(g0)) ^ std::uint32_t(g0))));
        const float v0 = edge_t[i], v1 = edge_c[i];
        const float difference = v0 - v1;
        const float contrast_sum = float(contrast[i] + contrast[i + step]);
        const bool strong = Abs(difference) >= l_step_factor * contrast_sum;
        // Boundary index: the bits above h from the binary code, then h.
        const std::int32_t boundary = (s0 & ~(2 * h - 1)) | h;
        const std::int32_t lower = std::int32_t((s0 & (2 * h)) != 0) & gray_bit;
        const std::int32_t at_k = (code[i] & h) != 0;
        const std::int32_t rising = at_k == lower;  // the projector coordinate grows along the line
        // A weak edge: a step short of edge_min_step, but certain from the
        // noise of both pixels' d (the noise fit's only).
        const float var0 = noise_c0 + noise_c1 * float(level[i]);
        const float var1 = noise_c0 + noise_c1 * float(level[i + step]);
        const float var_step = var0 + var1;
        const bool weak = difference * difference >= weak_k2 * var_step;
        const bool candidate = (int(h != 0) & int(rising == rising_wanted)) != 0;
        const bool edge = candidate & strong;
        const bool weak_edge = candidate & !strong & weak;
        const float t = v0 / (difference != 0.0f ? difference : 1.0f);
        // The crossing's variance, t = d0 / (d0 - d1): ((1 - t)^2 var0 + t^2 var1) / (d0 - d1)^2.
        const float variance = ((1.0f - t) * (1.0f - t) * var0 + t * t * var1) /
                               (difference != 0.0f ? difference * difference : 1.0f);
        edge_t[i] = edge ? t : (weak_edge ? -2.0f - t : -1.0f);
        edge_c[i] = (edge | weak_edge) ? offset_px + float(boundary) * w - 0.5f : 0.0f;
        edge_var[i] = (edge | weak_edge) ? variance : 0.0f;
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
    const std::int32_t coarse_bits = plan.coarse_bits;
    // The fallbacks' constants for this axis.
    FallbackAxis fallback;
    fallback.axis = &plan;
    fallback.w = w;
    fallback.offset_px = offset_px;
    fallback.sign = sign;
    fallback.gray_mask = gray_mask_signed;
    fallback.noise_a = k.noise_a;
    fallback.noise_g = k.noise_g;
    fallback.certain_k2 = k.certain_k2;
    fallback.systematic_fraction = k.systematic_fraction;
    fallback.max_block_bits = k.max_block_bits;
    fallback.window = k.fallback_window;
    fallback.floor_var = double(k.noise_fit_floor_var);
    fallback.max_chi2 = double(k.noise_fit_max_chi2);
    fallback.max_sigma_px = double(k.noise_fit_max_sigma) * double(w);
    const int l_fallback_window = k.fallback_window;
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
      float* __restrict reference = b.row_reference;
      const std::size_t out_base = std::size_t(row - r0) * std::size_t(cols);
      std::uint8_t* __restrict axis_mask = b.axis_mask[a] + out_base;
      float* __restrict coordinate = out.coordinate[a] + std::size_t(row) * std::size_t(cols);
      float* __restrict residual = out.residual[a] + std::size_t(row) * std::size_t(cols);
      const std::uint8_t* __restrict pixel_mask = b.mask + base;
      const std::uint16_t* __restrict word = code + base;
      const std::uint16_t* __restrict trusted = confident + base;
      const std::uint16_t* __restrict strong_row = b.strong[a] + base;
      const float* __restrict et0 = edge_t + base;
      const float* __restrict ec0 = edge_c + base;
      const std::ptrdiff_t line_step = std::ptrdiff_t(step);
      const bool row_end = !along_rows && (row < kWindow || row >= image_rows - kWindow);
      // Pixels within a window of the scan line's ends may extrapolate.
      const std::int32_t row_end_flag = row_end ? 1 : 0;
      const int first_inner = along_rows ? kWindow : 0;
      const int last_inner = along_rows ? line_length - kWindow : cols;
      float* __restrict fit_alpha = b.row_alpha;
      float* __restrict fit_mean_square = b.row_mean_square;
      std::int32_t* __restrict fit_flags = b.row_fit_flags;
      // Three loops, so that the float one touches only 32-bit data and
      // vectorises at the float width (with the 8- and 16-bit words in it the
      // vector factor follows the narrowest type and the moments spill).
      // Every value is computed by the same expression as in one loop.
      int x_float = x_begin;
#if defined(__AVX512F__)
      x_float = FitMomentsAvx512<kWindow>(
          FitRowArgs{word, plan.gray, offset_px, w, possible, reference, et0, ec0, line_step, row_end_flag,
                     first_inner, last_inner, sign, max_coarse, fit_mean_square, fit_alpha, fit_flags},
          x_begin, x_end);
#endif
      #pragma omp simd
      for (int x = x_float; x < x_end; ++x) {
        const std::uint32_t g = std::uint32_t(word[x]);
        const std::int32_t stripe_x = std::int32_t(g ^ (gray_mask & (GrayToBinary(g) ^ g)));
        reference[x] = offset_px + (float(stripe_x) + 0.5f) * w - 0.5f;
        fit_flags[x] = std::int32_t(stripe_x >= possible) << 3;
      }
      #pragma omp simd
      for (int x = x_float; x < x_end; ++x) {
        // Every load unconditional (conditional loads stop vectorisation).
        const float ref = reference[x];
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
          // An edge's f is in [0, 1], so only the intervals next to the pixel
          // (j = -1, 0) can lie on either side, and only j = -2..1 within a
          // pixel of it (the loop is unrolled: j is a constant here).
          n_before += j < -1 ? has : (j > 0 ? 0 : has & std::int32_t(u <= 0));
          n_after += j > 0 ? has : (j < -1 ? 0 : has & std::int32_t(u >= 0));
          if (j >= -2 && j <= 1) {
            const float distance = Abs(u) + (1.0f - weight) * 1e30f;
            near = distance < near ? distance : near;
          }
        }
        const std::int32_t line_end = row_end_flag | std::int32_t(x < first_inner) | std::int32_t(x >= last_inner);
        const std::int32_t enough = mx >= 2;
        const std::int32_t both_sides = std::int32_t(n_before > 0) & std::int32_t(n_after > 0);
        const std::int32_t bracketed = enough & (both_sides | (line_end & std::int32_t(near <= 1.0f)));
        const float det = mx * suux - sux * sux;
        const float safe_det = det > 1e-6f ? det : 1.0f;
        const float beta = det > 1e-6f ? (mx * suvx - sux * svx) / safe_det : 0.0f;
        const float inverse_m = 1.0f / (mx > 1.0f ? mx : 1.0f);
        const float alpha_rel = (svx - beta * sux) * inverse_m;
        const float raw_square = (svvx - alpha_rel * svx - beta * suvx) * inverse_m;
        fit_mean_square[x] = raw_square > 0.0f ? raw_square : 0.0f;
        fit_alpha[x] = ref + alpha_rel;
        const std::int32_t shape_ok = std::int32_t(beta * sign > 0) & std::int32_t(alpha_rel <= max_coarse) &
                                      std::int32_t(alpha_rel >= -max_coarse);
        fit_flags[x] |= bracketed | (shape_ok << 1) | (std::int32_t(mx > 3) << 2);
      }
      int x_tests = x_begin;
#if defined(__AVX2__)
      const TestRowArgs test_args{word, trusted, strong_row, pixel_mask, fit_flags, fit_mean_square, fit_alpha,
                                  offset_px, inverse_w, margin, max_mean_square, gray_mask_signed, coarse_bits,
                                  axis_mask, coordinate, residual};
#if defined(__AVX512F__)
      x_tests = wide ? FitTestsAvx512<true>(test_args, x_begin, x_end) : FitTestsAvx512<false>(test_args, x_begin, x_end);
#else
      x_tests = wide ? FitTestsAvx2<true>(test_args, x_begin, x_end) : FitTestsAvx2<false>(test_args, x_begin, x_end);
#endif
#endif
      #pragma omp simd
      for (int x = x_tests; x < x_end; ++x) {
        const std::int32_t word_x = word[x], trusted_x = trusted[x], strong_x = strong_row[x];
        const std::int32_t masked = pixel_mask[x] != 0;
        const std::int32_t flags = fit_flags[x];
        const std::int32_t bracketed = flags & 1, shape_ok = (flags >> 1) & 1, over_three = (flags >> 2) & 1;
        const std::int32_t impossible = (flags >> 3) & 1;
        const float mean_square = fit_mean_square[x], alpha = fit_alpha[x];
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
        const std::int32_t consistent = fit_ok & shape_ok & bits_agree;
        const std::int32_t refit = (fit_ok ^ 1) & over_three & std::int32_t(!wide);
        // Reason, in order of precedence; 255: the robust refit decides (below).
        // (Written with bit masks, -flag = all ones, which vectorise where selects do not.)
        std::int32_t reason = kRangeInconsistent & ~(-consistent);
        reason = (kRangeInterfered & -(interfered & consistent)) | (reason & ~(-(interfered & consistent)));
        reason = (255 & -refit) | (reason & ~(-refit));
        reason = (kRangeUnreliableBit & ~(-bracketed)) | (reason & -bracketed);
        reason = (kRangeImpossibleCode & -impossible) | (reason & ~(-impossible));
        reason &= ~(-masked);
        const std::int32_t valid = (masked ^ 1) & (impossible ^ 1) & bracketed & consistent & (interfered ^ 1);
        const float root = Sqrt(mean_square);
        // (The second pass keeps what the first decided, with bit masks.)
        const std::int32_t previous_reason = axis_mask[x];
        const float previous_coordinate = coordinate[x], previous_residual = residual[x];
        const std::int32_t write = std::int32_t(!wide) | std::int32_t(previous_reason == kRangeUnreliableBit);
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
      std::uint8_t* __restrict axis_mask = b.axis_mask[a] + out_base;
      std::uint8_t* __restrict axis_estimate = b.axis_estimate[a] + out_base;
      std::uint8_t* __restrict axis_reason = b.axis_reason[a] + out_base;
      // Which fit a pixel that ends valid has: the wide one where the first
      // found too few edges.
      #pragma omp simd
      for (int x = 0; x < cols; ++x) {
        axis_estimate[x] = axis_mask[x] == kRangeUnreliableBit ? std::uint8_t(RangeEstimate::kWideFit)
                                                                : std::uint8_t(RangeEstimate::kFineFit);
      }
      if (l_wide_window > l_window) {
        // The wider window, over the runs of unreliable pixels only (it
        // writes no other pixel; each pixel's fit is its own, so how the
        // pixels are grouped does not change their bytes).
        // Blocks of 64 pixels are screened with a vector test first.
        constexpr int kBlock = 64;
        for (int block = 0; block < cols; block += kBlock) {
          const int block_end = Min(cols, block + kBlock);
          int any = 0;
          for (int x = block; x < block_end; ++x) any |= axis_mask[x] == kRangeUnreliableBit;
          for (int x0 = block; any && x0 < block_end;) {
            if (axis_mask[x0] != kRangeUnreliableBit) {
              ++x0;
              continue;
            }
            int x1 = x0 + 1;
            while (x1 < block_end && axis_mask[x1] == kRangeUnreliableBit) ++x1;
            fit_row_with(row, l_wide_window, true, x0, x1);
            x0 = x1;
          }
        }
      }
      float* __restrict coordinate = out.coordinate[a] + std::size_t(row) * std::size_t(cols);
      float* __restrict residual = out.residual[a] + std::size_t(row) * std::size_t(cols);
      const std::uint16_t* __restrict word = code + base;
      const std::uint16_t* __restrict trusted = confident + base;
      const float* __restrict reference = b.row_reference;
      const bool row_end = !along_rows && (row < l_window || row >= image_rows - l_window);
      // The robust refit, for the few pixels whose l_window fits poorly (a
      // depth edge or a stray crossing inside it): drop the worst edge
      // while the fit stays poor.
      // (Screened 64 pixels at a time: few pixels need it.)
      constexpr int kRefitBlock = 64;
      for (int x = 0; x < cols; ++x) {
        if (x % kRefitBlock == 0) {
          const int block_end = Min(cols, x + kRefitBlock);
          int any = 0;
          for (int k = x; k < block_end; ++k) any |= axis_mask[k] == 255;
          if (!any) {
            x = block_end - 1;
            continue;
          }
        }
        if (axis_mask[x] != 255) continue;
        double ft[16], fc[16];  // at most 2 x window_px (<= 8) edges
        int nf = 0;
        for (int j = -l_window; j < l_window; ++j) {
          const std::size_t e = base + std::size_t(x) + std::size_t(std::ptrdiff_t(j) * std::ptrdiff_t(step));
          if (edge_t[e] < 0) continue;
          ft[nf] = j + double(edge_t[e]);
          fc[nf] = edge_c[e];
          ++nf;
        }
        const bool line_end = row_end || (along_rows && (x < l_window || x >= line_length - l_window));
        double alpha = 0, beta = 0, rms = 1e30;
        bool fitted = false;
        for (int attempt = 0; attempt < 3 && std::size_t(nf) >= 2; ++attempt) {
          const double count = double(std::size_t(nf));
          double s_t = 0, s_c = 0, s_tt = 0, s_tc = 0, near = 1e30;
          int nb = 0, na = 0;
          for (std::size_t e = 0; e < std::size_t(nf); ++e) {
            s_t += ft[e];
            s_c += fc[e];
            s_tt += ft[e] * ft[e];
            s_tc += ft[e] * fc[e];
            nb += ft[e] <= 0;
            na += ft[e] >= 0;
            near = Min(near, Abs(ft[e]));
          }
          const double det = count * s_tt - s_t * s_t;
          beta = det > 1e-9 ? (count * s_tc - s_t * s_c) / det : 0.0;
          alpha = (s_c - beta * s_t) / count;
          double sum2 = 0;
          std::size_t worst = 0;
          double worst_r = -1;
          for (std::size_t e = 0; e < std::size_t(nf); ++e) {
            const double res = fc[e] - alpha - beta * ft[e];
            sum2 += res * res;
            if (Abs(res) > worst_r) {
              worst_r = Abs(res);
              worst = e;
            }
          }
          rms = Sqrt(sum2 / count);
          fitted = (nb > 0 && na > 0) || (line_end && near <= 1.0);
          if (rms <= max_ms || !fitted || std::size_t(nf) <= 3) break;
          for (std::size_t e = worst; e + 1 < std::size_t(nf); ++e) {
            ft[e] = ft[e + 1];
            fc[e] = fc[e + 1];
          }
          --nf;
        }
        bool consistent = fitted && rms <= max_ms && beta * plan.scan.sign > 0 &&
                          Abs(alpha - reference[x]) <= max_coarse;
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
            axis_mask[x] = kRangeInterfered;
            continue;
          }
        }
        axis_mask[x] = consistent ? 0 : kRangeInconsistent;
        if (consistent) {
          coordinate[x] = float(alpha);
          residual[x] = float(rms);
        }
      }
      // Each pixel's estimate and reason as the fits left them.
      #pragma omp simd
      for (int x = 0; x < cols; ++x) {
        const std::int32_t m = axis_mask[x];
        const std::int32_t wide_fit = axis_estimate[x] == std::uint8_t(RangeEstimate::kWideFit);
        std::int32_t reason = m == kRangeImpossibleCode ? std::int32_t(RangeReason::kImpossibleCode) : 0;
        reason = m == kRangeInterfered ? std::int32_t(RangeReason::kInterfered) : reason;
        reason = m == kRangeUnreliableBit ? std::int32_t(RangeReason::kFewEdges) : reason;
        reason = m == kRangeInconsistent ? std::int32_t(RangeReason::kFitInconsistent) : reason;
        reason = m == 0 && wide_fit ? std::int32_t(RangeReason::kFewEdges) : reason;
        axis_reason[x] = std::uint8_t(reason);
        axis_estimate[x] = m == 0 ? axis_estimate[x] : std::uint8_t(0);
      }
      if (!l_fallback) continue;
      // The noise fit (SpaceCodeOptions::fallback, step 1), for the pixels
      // the fits left unreliable or inconsistent (few: screened 64 at a
      // time); the codes follow after the tiles.
      const std::uint8_t* __restrict pixel_mask = b.mask + base;
      for (int block = 0; block < cols; block += 64) {
        const int block_end = Min(cols, block + 64);
        int any = 0;
        for (int x = block; x < block_end; ++x) {
          any |= int(axis_mask[x] == kRangeUnreliableBit || axis_mask[x] == kRangeInconsistent) & int(pixel_mask[x] == 0);
        }
        if (!any) continue;
        for (int x = block; x < block_end; ++x) {
          if (pixel_mask[x] != 0 || !(axis_mask[x] == kRangeUnreliableBit || axis_mask[x] == kRangeInconsistent)) continue;
          const bool line_end = row_end || (along_rows && (x < l_fallback_window || x >= line_length - l_fallback_window));
          const std::size_t e = base + std::size_t(x);
          const NoiseFitResult fit = NoiseFitPixel(fallback, edge_t + e, edge_c + e, edge_var + e, std::ptrdiff_t(step),
                                                   double(reference[x]), line_end);
          // Near the plain decode (max_coarse_disagreement_stripes, as the
          // fine fit), and every confident bit agrees.
          if (!fit.ok || Abs(fit.coordinate - double(reference[x])) > double(max_coarse) ||
              !AgreesWithTrusted(fallback, fit.coordinate, std::int32_t(code[e]), std::int32_t(trusted[x]))) {
            continue;
          }
          // The fine fit's interference test, at the noise fit's coordinate.
          if (coarse_bits) {
            const double sh = (fit.coordinate + 0.5 - double(offset_px)) * double(inverse_w) + 65536.0;
            auto gray_of = [&](double v) {
              const std::int32_t st = std::int32_t(v) - 65536;
              return st ^ (gray_mask_signed & (st >> 1));
            };
            const std::int32_t g_mid = gray_of(sh);
            const std::int32_t far_bits =
                ~((gray_of(sh - double(margin)) ^ g_mid) | (gray_of(sh + double(margin)) ^ g_mid)) & coarse_bits;
            if (far_bits & ~std::int32_t(b.strong[a][e])) {
              axis_mask[x] = kRangeInterfered;
              axis_reason[x] = std::uint8_t(RangeReason::kInterfered);
              continue;
            }
          }
          axis_mask[x] = 0;
          coordinate[x] = float(fit.coordinate);
          residual[x] = float(fit.rms_px);
          axis_estimate[x] = std::uint8_t(RangeEstimate::kNoiseFit);
        }
      }
    }
  }

  // The tile's output: a pixel is valid only when every axis is. One pass
  // for the masks, the contrast and the reason counts, one to mask the
  // coordinates of pixels only one axis decoded.
  const std::size_t global0 = std::size_t(r0) * std::size_t(cols);
  std::uint8_t* __restrict mask_out = out.mask + global0;
  float* __restrict contrast_out = out.contrast + global0;
  const std::uint8_t* __restrict axis_mask0 = b.axis_mask[0];
  const std::uint8_t* __restrict axis_mask1 = l_num_axes > 1 ? b.axis_mask[1] : b.axis_mask[0];
  const std::uint8_t* __restrict axis_estimate0 = b.axis_estimate[0];
  const std::uint8_t* __restrict axis_estimate1 = l_num_axes > 1 ? b.axis_estimate[1] : b.axis_estimate[0];
  const std::uint8_t* __restrict axis_reason0 = b.axis_reason[0];
  const std::uint8_t* __restrict axis_reason1 = l_num_axes > 1 ? b.axis_reason[1] : b.axis_reason[0];
  std::uint8_t* __restrict estimate_out = out.estimate + global0;
  std::uint8_t* __restrict reason_out = out.reason + global0;
  // (With one axis the second pointer writes the same values again.)
  std::uint8_t* __restrict axis_estimate_out0 = out.axis_estimate[0] + global0;
  std::uint8_t* __restrict axis_estimate_out1 = (l_num_axes > 1 ? out.axis_estimate[1] : out.axis_estimate[0]) + global0;
  std::int64_t n0 = 0, n1 = 0, n2 = 0, n3 = 0, n4 = 0, n5 = 0, n6 = 0;
  for (int row = r0; row < r1; ++row) {
    const std::size_t local = at(row - h0, 0);
    const std::size_t out_row = std::size_t(row - r0) * std::size_t(cols);
    const std::uint8_t* __restrict pixel_mask = b.mask + local;
    const std::int32_t* __restrict contrast = b.contrast + local;
    #pragma omp simd
    for (int x = 0; x < cols; ++x) {
      const std::size_t j = out_row + std::size_t(x);
      const std::uint8_t pm = pixel_mask[x], m0 = axis_mask0[j], m1 = axis_mask1[j];
      const std::uint8_t reasons = std::uint8_t(pm | m0 | m1);
      mask_out[j] = reasons ? reasons : std::uint8_t(kRangeValid);
      contrast_out[j] = float(contrast[x]) * l_inverse_full_scale;
      // The coarser axis's estimate; the reason of the pixel, else of the
      // first axis that failed, else of the axis with the coarser estimate.
      const std::uint8_t e0 = axis_estimate0[j], e1 = axis_estimate1[j];
      estimate_out[j] = reasons ? std::uint8_t(0) : (e1 > e0 ? e1 : e0);
      std::uint8_t reason = e1 > e0 ? axis_reason1[j] : axis_reason0[j];
      reason = m1 ? axis_reason1[j] : reason;
      reason = m0 ? axis_reason0[j] : reason;
      reason = (pm & kRangeSaturated) ? std::uint8_t(RangeReason::kSaturated) : reason;
      reason = (pm & kRangeLowContrast) ? std::uint8_t(RangeReason::kLowContrast) : reason;
      reason_out[j] = reason;
      axis_estimate_out0[j] = m0 | pm ? std::uint8_t(0) : e0;
      axis_estimate_out1[j] = m1 | pm ? std::uint8_t(0) : e1;
    }
    // The reason counts, in 32-bit lanes within the row (64-bit ones
    // across 64 byte lanes took 56 registers).
    const std::uint8_t* __restrict written = mask_out + out_row;
    std::int32_t c0 = 0, c1 = 0, c2 = 0, c3 = 0, c4 = 0, c5 = 0, c6 = 0;
    #pragma omp simd reduction(+ : c0, c1, c2, c3, c4, c5, c6)
    for (int x = 0; x < cols; ++x) {
      const std::int32_t m = written[x];
      c0 += m & 1;
      c1 += (m >> 1) & 1;
      c2 += (m >> 2) & 1;
      c3 += (m >> 3) & 1;
      c4 += (m >> 4) & 1;
      c5 += (m >> 5) & 1;
      c6 += (m >> 6) & 1;
    }
    n0 += c0;
    n1 += c1;
    n2 += c2;
    n3 += c3;
    n4 += c4;
    n5 += c5;
    n6 += c6;
  }
  counts[0] += n0;
  counts[1] += n1;
  counts[2] += n2;
  counts[3] += n3;
  counts[4] += n4;
  counts[5] += n5;
  counts[6] += n6;
  // The passes wrote the coordinates and residuals straight into the
  // output, NaN wherever the pixel or the axis is masked; left to mask are
  // the pixels an axis decoded while the other did not (few: screened 64 at
  // a time).
  // (With fallbacks the codes after the tiles decide those pixels: an axis
  // that failed may still get a code, and the pixel keeps the other's fit.)
  if (l_num_axes > 1 && !l_fallback) {
    for (int row = r0; row < r1; ++row) {
      const std::uint8_t* __restrict pixel_mask = b.mask + at(row - h0, 0);
      const std::size_t out_row = std::size_t(row - r0) * std::size_t(cols);
      auto one_axis_only = [&](int x) {
        const std::size_t j = out_row + std::size_t(x);
        return int(pixel_mask[x] == 0) & int((axis_mask0[j] == 0) != (axis_mask1[j] == 0));
      };
      for (int block = 0; block < cols; block += 64) {
        const int block_end = Min(cols, block + 64);
        int any = 0;
        for (int x = block; x < block_end; ++x) any |= one_axis_only(x);
        if (!any) continue;
        for (int x = block; x < block_end; ++x) {
          if (!one_axis_only(x)) continue;
          for (std::size_t a = 0; a < l_num_axes; ++a) {
            out.coordinate[a][global0 + out_row + std::size_t(x)] = kNaN;
            out.residual[a][global0 + out_row + std::size_t(x)] = kNaN;
          }
        }
      }
    }
  }
}

}  // namespace

// (The benchmark of the loops on their own needs no tile kernel.)
#ifndef POLESCAN_DECODE_LOOPS_ONLY
template <typename T>
void DecodeTile(const KernelPlan& plan, const SpaceCodeOptions& options, const T* stack, int tile,
                const TileScratch& scratch, const KernelOutput& out, std::int64_t* counts) {
  DecodeTileImpl(plan, options, stack, tile, scratch, out, counts);
}

template void DecodeTile<std::uint8_t>(const KernelPlan&, const SpaceCodeOptions&, const std::uint8_t*, int,
                                       const TileScratch&, const KernelOutput&, std::int64_t*);
template void DecodeTile<std::uint16_t>(const KernelPlan&, const SpaceCodeOptions&, const std::uint16_t*, int,
                                        const TileScratch&, const KernelOutput&, std::int64_t*);
#endif

}  // namespace polescan::space_code_detail::POLESCAN_DECODE_ISA
