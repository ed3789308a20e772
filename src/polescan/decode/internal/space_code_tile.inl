// Internal to the decoder: one tile of rows of DecodeSpaceCode, compiled once
// per instruction set (space_code_tile_*.cc include this file with
// POLESCAN_DECODE_ISA naming the set). The dispatcher in space_code.cc owns
// every allocation and the threads; this code sees only plain structs and raw
// pointers, and calls no out-of-line C++ library function, so that nothing
// compiled here for a wider instruction set can stand in for a generic copy
// at link time (test decode/kernel_symbols checks the objects).
//
// DecodeTileImpl, at the end of the file, runs the passes in order: pass 1
// codes every row (CodeRow), pass 2 finds the edges (FindEdges), pass 3 fits
// them (FitAxisRow), pass 4 combines the axes (WriteTileOutputs). Each pass
// is a function of its own, always inlined, so that the kernel compiles as
// one function per stack type, its loops vectorised as written.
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

#include "polescan/decode/internal/space_code_kernel.h"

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

#include "polescan/decode/internal/space_code_tile_intrinsics.inl"

#include "polescan/decode/internal/space_code_pixel.inl"

// Always inlined where they are called: the passes below are the blocks of
// one tile's decode, and inlined they compile as one function (the same
// vectorisation, the constants in registers, no call per row).
#define POLESCAN_TILE_PASS inline __attribute__((always_inline))

// Where one tile lies: its output rows, the rows decoded around them for the
// sub-stripe fits (the halo: a fit along columns reads rows either side),
// and the layout of the padded tile buffers (TileScratch).
struct TileRows {
  int cols = 0, image_rows = 0;
  int first = 0, end = 0;            // the output rows [first, end)
  int halo_first = 0, halo_end = 0;  // the rows decoded [halo_first, halo_end): output rows and halo
  int rows = 0;                      // halo_end - halo_first
  int pad = 0, pitch = 0;            // the buffers' padding either side and row pitch
  // The buffer element of pixel x of buffer row r (rows counted from halo_first).
  std::size_t At(int r, int x) const { return std::size_t(r + pad) * std::size_t(pitch) + std::size_t(x + pad); }
  // Image row `row`'s first element in the per-axis buffers of output rows
  // (TileScratch::axis_mask and the like), and in the image's outputs.
  std::size_t OutputRow(int row) const { return std::size_t(row - first) * std::size_t(cols); }
  std::size_t ImageRow(int row) const { return std::size_t(row) * std::size_t(cols); }
};

inline TileRows TileRowsOf(const KernelPlan& plan, bool sub_stripe, int tile) {
  TileRows rows;
  rows.cols = plan.width;
  rows.image_rows = plan.height;
  rows.first = tile * kTileRows;
  rows.end = Min(plan.height, rows.first + kTileRows);
  // The halo serves the sub-stripe fits only (whole stripes need no neighbours).
  const int halo = sub_stripe ? plan.halo : 0;
  rows.halo_first = Max(0, rows.first - halo);
  rows.halo_end = Min(plan.height, rows.end + halo);
  rows.rows = rows.halo_end - rows.halo_first;
  rows.pad = plan.pad;
  rows.pitch = plan.pitch;
  return rows;
}

// One image row in every frame of the stack.
template <typename T>
struct StackRow {
  const T* stack = nullptr;
  std::size_t plane = 0;   // pixels per frame
  std::size_t global = 0;  // the row's first pixel within a frame
  const T* Frame(int frame) const { return stack + std::size_t(frame) * plane + global; }
};

// Before pass 1, the padding of the tile's buffers: no code, no edge, low
// contrast (beyond the image as beyond the tile). Only the padding needs
// values up front; the passes write every interior element (code words and
// edges row by row, the outputs per pixel).
inline void PadTileBuffers(const TileRows& tile, int num_axes, const TileScratch& scratch) {
  const int rows = tile.rows, cols = tile.cols, pad = tile.pad;
  for (int a = 0; a < num_axes; ++a) {
    FillPadding(scratch.code[a], rows, cols, pad, std::uint16_t(0));
    FillPadding(scratch.confident[a], rows, cols, pad, std::uint16_t(0));
    FillPadding(scratch.strong[a], rows, cols, pad, std::uint16_t(0));
    FillPadding(scratch.edge_t[a], rows, cols, pad, -1.0f);
    FillPadding(scratch.edge_c[a], rows, cols, pad, 0.0f);
    FillPadding(scratch.edge_var[a], rows, cols, pad, 0.0f);
  }
  FillPadding(scratch.contrast, rows, cols, pad, 0);
  FillPadding(scratch.level, rows, cols, pad, 0);
  FillPadding(scratch.mask, rows, cols, pad, std::uint8_t(kRangeLowContrast));
}

// Whether pass 1 sweeps an axis in 8-bit lanes (ByteLaneSweepRow): 8-bit
// samples, sub-stripe fits, and every bit with an inverse.
template <typename T>
inline bool SweepsInBytes(const KernelAxis& axis, bool sub_stripe) {
  bool all_inverses = sizeof(T) == 1 && sub_stripe;
  for (int bit = 0; bit < axis.coding.code_bits; ++bit) all_inverses = all_inverses && axis.inverse[bit] >= 0;
  return all_inverses;
}

// Pass 1, first for each row: white - black (the contrast every bound scales
// with), white + black (the level the noise model is a function of) and the
// pixel's own mask reasons (too little contrast, a saturated white). Without
// white and black frames every bit has an inverse: the contrast is then the
// largest swing of any bit, and the first bit's pattern + inverse is the
// level white + black would be.
template <typename T>
POLESCAN_TILE_PASS void PixelContrastRow(const KernelPlan& plan, bool reject_saturated, const StackRow<T>& samples,
                                         std::int32_t* __restrict contrast, std::int32_t* __restrict level,
                                         std::uint8_t* __restrict mask) {
  const int cols = plan.width;
  const int min_contrast = plan.min_contrast;
  if (plan.has_white_black) {
    const T* __restrict wr = samples.Frame(plan.white);
    const T* __restrict br = samples.Frame(plan.black);
    const std::int32_t full = std::int32_t(plan.full_scale);
    #pragma omp simd
    for (int x = 0; x < cols; ++x) {
      const std::int32_t c = std::int32_t(wr[x]) - std::int32_t(br[x]);
      contrast[x] = c;
      level[x] = std::int32_t(wr[x]) + std::int32_t(br[x]);
      const std::int32_t saturated = std::int32_t(reject_saturated) & std::int32_t(std::int32_t(wr[x]) >= full);
      mask[x] = std::uint8_t((c < min_contrast ? kRangeLowContrast : 0) | (saturated ? kRangeSaturated : 0));
    }
    return;
  }
  for (int x = 0; x < cols; ++x) contrast[x] = 0;
  for (int a = 0; a < plan.num_axes; ++a) {
    const KernelAxis& axis = plan.axes[a];
    for (int bit = 0; bit < axis.coding.code_bits; ++bit) {
      const T* __restrict p = samples.Frame(axis.plain[bit]);
      const T* __restrict q = samples.Frame(axis.inverse[bit]);
      #pragma omp simd
      for (int x = 0; x < cols; ++x) {
        contrast[x] = Max(contrast[x], Abs(std::int32_t(p[x]) - std::int32_t(q[x])));
      }
    }
  }
  #pragma omp simd
  for (int x = 0; x < cols; ++x) mask[x] = contrast[x] < min_contrast ? kRangeLowContrast : 0;
  const T* __restrict p0 = samples.Frame(plan.axes[0].plain[0]);
  const T* __restrict q0 = samples.Frame(plan.axes[0].inverse[0]);
  #pragma omp simd
  for (int x = 0; x < cols; ++x) level[x] = std::int32_t(p0[x]) + std::int32_t(q0[x]);
}

// Pass 1 without sub-stripe fits: the code words alone, each bit the sign of
// pattern - inverse, or of 2 pattern - white - black for a bit without an
// inverse (whole stripes need nothing else).
template <typename T, typename Lane>
POLESCAN_TILE_PASS void WholeStripeCodeRow(const KernelPlan& plan, const KernelAxis& axis, const StackRow<T>& samples,
                                           std::uint16_t* __restrict code) {
  const int cols = plan.width;
  Fill(code, code + cols, std::uint16_t(0));
  for (std::size_t bit = 0; bit < std::size_t(axis.coding.code_bits); ++bit) {
    const std::uint16_t one = std::uint16_t(1u << bit);
    const T* __restrict p = samples.Frame(axis.plain[bit]);
    if (axis.inverse[bit] >= 0) {
      const T* __restrict q = samples.Frame(axis.inverse[bit]);
      #pragma omp simd
      for (int x = 0; x < cols; ++x) code[x] |= std::uint16_t(one & std::uint16_t(-std::int32_t(p[x] > q[x])));
    } else {
      const T* __restrict wr = samples.Frame(plan.white);
      const T* __restrict br = samples.Frame(plan.black);
      #pragma omp simd
      for (int x = 0; x < cols; ++x) {
        code[x] |= std::uint16_t(one & std::uint16_t(-std::int32_t(2 * Lane(p[x]) > Lane(wr[x]) + Lane(br[x]))));
      }
    }
  }
}

// The interference test's allowance for noise, per pixel, in samples: a
// swing falls short only by more than interference_noise_sigmas of the
// noise of its d (SpaceCodeOptions::interference_noise_sigmas), so the
// swing bounds are lowered by this margin (doubled for the coarsest bits'
// bound of a sequence without inverses, whose magnitudes are
// 2 p - white - black).
POLESCAN_TILE_PASS void InterferenceMarginRow(const KernelAxis& axis, float sigmas, int cols,
                                              const std::int32_t* __restrict level, std::int32_t* __restrict margin) {
  const float c0 = axis.noise_c0, c1 = axis.noise_c1, k_sigma = sigmas;
  #pragma omp simd
  for (int x = 0; x < cols; ++x) {
    const float variance = c0 + c1 * float(level[x]);
    margin[x] = std::int32_t(k_sigma * Sqrt(variance > 0.0f ? variance : 0.0f) + 0.5f);
  }
}

// What pass 1's sweeps read and write for one row of one axis: the row's
// elements of the tile buffers and of the row scratch.
template <typename Lane>
struct CodeRowBuffers {
  const std::int32_t* contrast;     // white - black
  const std::int32_t* margin;       // InterferenceMarginRow's
  const Lane* threshold;            // |d| at least this: the bit is trusted on its own
  std::uint16_t *code, *confident;  // the code word and its trusted bits
  std::uint16_t* strong;            // the bits at full swing (the interference test)
  // The edges' raw material: the coarsest bit whose sign changes towards
  // the next pixel, and both pixels' differences for it (pass 2 turns them
  // into edges, in the same arrays).
  std::uint16_t* change_bit;
  float *edge_t, *edge_c;
  std::size_t next;  // to the next pixel along the scan line
  int cols;
  int tracked;       // the pixels [0, tracked) have a next one
};

// The 8-bit sweep's bounds per pixel, each at most 255 (the ratios are at
// most 1): the trusted bits' threshold, the medium bits'
// (interference_ratio of the largest swing among the reference bits) and
// the coarsest bits' (a fraction of the contrast), the last two lowered by
// the noise margin.
POLESCAN_TILE_PASS void ByteLaneBoundsRow(const KernelPlan& plan, const KernelAxis& axis,
                                          const StackRow<std::uint8_t>& samples,
                                          const CodeRowBuffers<std::int16_t>& row, std::uint8_t* __restrict trust_bound,
                                          std::uint8_t* __restrict medium_bound, std::uint8_t* __restrict coarse_bound) {
  const int cols = row.cols;
  const std::int32_t ratio_256 = plan.ratio_256, coarse_ratio_256 = plan.coarse_ratio_256;
  const std::int16_t* __restrict threshold = row.threshold;
  const std::int32_t* __restrict contrast = row.contrast;
  const std::int32_t* __restrict margin = row.margin;
  #pragma omp simd
  for (int x = 0; x < cols; ++x) {
    const std::int16_t t = threshold[x];
    trust_bound[x] = std::uint8_t(t < 0 ? 0 : t);
    const std::int32_t c = contrast[x] < 0 ? 0 : contrast[x];
    const std::int32_t coarse = coarse_ratio_256 > 0 ? ((coarse_ratio_256 * c + 255) >> 8) - margin[x] : 0;
    coarse_bound[x] = std::uint8_t(coarse < 0 ? 0 : coarse);
    medium_bound[x] = 0;
  }
  for (int bit = 0; bit < axis.coding.code_bits; ++bit) {
    if (!((axis.reference_bits >> bit) & 1)) continue;
    const std::uint8_t* __restrict p = samples.Frame(axis.plain[bit]);
    const std::uint8_t* __restrict q = samples.Frame(axis.inverse[bit]);
    #pragma omp simd
    for (int x = 0; x < cols; ++x) {
      const std::uint8_t magnitude = std::uint8_t(Max(p[x], q[x]) - Min(p[x], q[x]));
      medium_bound[x] = Max(magnitude, medium_bound[x]);
    }
  }
  #pragma omp simd
  for (int x = 0; x < cols; ++x) {
    const std::int32_t medium = ((ratio_256 * std::int32_t(medium_bound[x]) + 255) >> 8) - margin[x];
    medium_bound[x] = std::uint8_t(medium < 0 ? 0 : medium);
  }
}

// One sweep of the 8-bit planes over the pixels with a next one along the
// scan line, for a pair of bits (a single bit runs as a pair whose second
// bit has no weight): the pair's code, trusted and full-swing bits, and
// where a sign changes towards the next pixel, the changed bit and both
// pixels' magnitudes, bits taken finest first so that the coarsest change
// is left (kHigh: a pair in the high plane, which also clears the low
// plane's changes). Every pointer is a local restrict copy: a struct's
// members are not restrict.
template <bool kHigh>
POLESCAN_TILE_PASS void SweepBytePair(const SweepArgs& args, int tracked) {
  const std::uint8_t *__restrict pa = args.pa, *__restrict qa = args.qa, *__restrict pb = args.pb,
                     *__restrict qb = args.qb, *__restrict pna = args.pa + args.next,
                     *__restrict qna = args.qa + args.next, *__restrict pnb = args.pb + args.next,
                     *__restrict qnb = args.qb + args.next;
  const std::uint8_t *__restrict bound_a = args.bound_a, *__restrict bound_b = args.bound_b,
                     *__restrict trust_bound = args.trust_bound;
  std::uint8_t *__restrict code8 = args.code8, *__restrict trust8 = args.trust8, *__restrict full8 = args.full8;
  std::uint8_t *__restrict m0_row = args.m0, *__restrict m1_row = args.m1;
  std::uint8_t* __restrict change8 = args.change8;
  std::uint8_t* __restrict cleared = args.cleared;
  const std::uint8_t one_a = args.one_a, one_b = args.one_b, keep = args.keep, keep_edge = args.keep_edge;
  const std::uint8_t use_b = args.use_b ? 0xff : 0;
  int x_sweep = 0;
#if defined(__AVX512F__)
  x_sweep = SweepPairAvx512<kHigh>(args, tracked);
#elif defined(__AVX2__)
  x_sweep = SweepPairAvx2<kHigh>(args, tracked);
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
}

// The same sweep for the pixels without a next one (the words and bits only).
POLESCAN_TILE_PASS void SweepBytePairLast(const SweepArgs& args, int tracked, int cols) {
  const std::uint8_t *__restrict pa = args.pa, *__restrict qa = args.qa, *__restrict pb = args.pb,
                     *__restrict qb = args.qb;
  const std::uint8_t *__restrict bound_a = args.bound_a, *__restrict bound_b = args.bound_b,
                     *__restrict trust_bound = args.trust_bound;
  std::uint8_t *__restrict code8 = args.code8, *__restrict trust8 = args.trust8, *__restrict full8 = args.full8;
  const std::uint8_t one_a = args.one_a, one_b = args.one_b, keep = args.keep;
  const std::uint8_t use_b = args.use_b ? 0xff : 0;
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
}

// The row planes of the 8-bit sweep (kBytePlanes of them, in TileScratch::row_bytes).
struct BytePlanes {
  std::uint8_t *code[2], *trust[2], *full[2];  // [0]: bits 0-7, [1]: bits 8-15
  std::uint8_t* change[2];                     // the coarsest changed bit, as a power of two in its byte
  std::uint8_t *magnitude0, *magnitude1;       // its magnitude at the pixel and at the next one
  std::uint8_t *trust_bound, *medium_bound, *coarse_bound;
};

inline BytePlanes BytePlanesOf(std::uint8_t* row_bytes, int cols) {
  auto plane_row = [&](int index) { return row_bytes + std::size_t(index) * std::size_t(cols); };
  BytePlanes planes;
  for (int high = 0; high < 2; ++high) {
    planes.code[high] = plane_row(high);
    planes.trust[high] = plane_row(2 + high);
    planes.full[high] = plane_row(4 + high);
    planes.change[high] = plane_row(6 + high);
  }
  planes.magnitude0 = plane_row(8);
  planes.magnitude1 = plane_row(9);
  planes.trust_bound = plane_row(10);
  planes.medium_bound = plane_row(11);
  planes.coarse_bound = plane_row(kBytePlanes - 1);
  return planes;
}

// The 8-bit sweep's planes widened into the arrays of the passes after
// pass 1: the words into 16 bits, the changed bit, and both magnitudes
// signed (the code bit gives the signs, since they differ: d > 0 at the
// pixel means dn <= 0). The high planes hold nothing for eight bits or fewer.
POLESCAN_TILE_PASS void WidenBytePlanesRow(const BytePlanes& planes, int bits, const CodeRowBuffers<std::int16_t>& row) {
  const int cols = row.cols, tracked = row.tracked;
  const std::uint8_t *__restrict code_lo = planes.code[0], *__restrict code_hi = planes.code[1];
  const std::uint8_t *__restrict trust_lo = planes.trust[0], *__restrict trust_hi = planes.trust[1];
  const std::uint8_t *__restrict full_lo = planes.full[0], *__restrict full_hi = planes.full[1];
  const std::uint8_t *__restrict change_lo = planes.change[0], *__restrict change_hi = planes.change[1];
  const std::uint8_t *__restrict m0_row = planes.magnitude0, *__restrict m1_row = planes.magnitude1;
  std::uint16_t *__restrict code = row.code, *__restrict confident = row.confident, *__restrict strong = row.strong;
  std::uint16_t* __restrict change_bit = row.change_bit;
  float* __restrict v0_out = row.edge_t;
  float* __restrict v1_out = row.edge_c;
  const std::uint8_t high_used = bits > 8 ? 0xff : 0;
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
}

// Pass 1's sweep in 8-bit lanes, for 8-bit samples whose bits all have
// inverses: twice the lanes of the 16-bit sweep, and the same words, edges
// and bits. p > q is the code bit and |p - q| = max - min its magnitude;
// the words are built in two byte planes, bits 0-7 and 8-15, one sweep per
// pair of bits (a pair never straddles the planes: it starts at an even bit).
POLESCAN_TILE_PASS void ByteLaneSweepRow(const KernelPlan& plan, const KernelAxis& axis,
                                         const StackRow<std::uint8_t>& samples, std::int32_t coarsest_bits,
                                         const CodeRowBuffers<std::int16_t>& row, std::uint8_t* row_bytes) {
  const BytePlanes planes = BytePlanesOf(row_bytes, row.cols);
  ByteLaneBoundsRow(plan, axis, samples, row, planes.trust_bound, planes.medium_bound, planes.coarse_bound);
  auto bound_of = [&](int bit) -> const std::uint8_t* {
    return ((coarsest_bits >> bit) & 1) ? planes.coarse_bound : planes.medium_bound;
  };
  const int bits = axis.coding.code_bits;
  for (int bit = 0; bit < bits;) {
    const int width = bit + 1 < bits ? 2 : 1;
    const bool high = bit >= 8;
    const int shift = bit & 7;
    const int bit_b = width == 2 ? bit + 1 : bit;
    SweepArgs args;
    args.pa = samples.Frame(axis.plain[bit]);
    args.qa = samples.Frame(axis.inverse[bit]);
    args.pb = samples.Frame(axis.plain[bit_b]);
    args.qb = samples.Frame(axis.inverse[bit_b]);
    args.next = row.next;
    args.trust_bound = planes.trust_bound;
    args.bound_a = bound_of(bit);
    args.bound_b = bound_of(bit_b);
    args.code8 = planes.code[high];
    args.trust8 = planes.trust[high];
    args.full8 = planes.full[high];
    args.change8 = planes.change[high];
    args.cleared = high ? planes.change[0] : nullptr;  // the coarsest change wins
    args.m0 = planes.magnitude0;
    args.m1 = planes.magnitude1;
    args.one_a = std::uint8_t(1u << shift);
    args.one_b = std::uint8_t(width == 2 ? 2u << shift : 0u);
    // What the planes keep of what they hold: nothing on their first sweep.
    args.keep = (bit == 0 || bit == 8) ? 0 : 0xff;
    args.keep_edge = bit == 0 ? 0 : 0xff;
    args.use_b = width == 2;
    if (high) {
      SweepBytePair<true>(args, row.tracked);
    } else {
      SweepBytePair<false>(args, row.tracked);
    }
    SweepBytePairLast(args, row.tracked, row.cols);
    bit += width;
  }
  WidenBytePlanesRow(planes, bits, row);
}

// The interference test's bounds for the sweep in 16- or 32-bit lanes, per
// pixel: the medium and finer bits' (interference_ratio of the largest swing
// among the reference bits, see SpaceCodeOptions::interference_ratio) and
// the coarsest bits' (a fraction of the contrast), both lowered by the
// noise margin.
template <typename T, typename Lane>
POLESCAN_TILE_PASS void SwingBoundsRow(const KernelPlan& plan, const KernelAxis& axis, const StackRow<T>& samples,
                                       const CodeRowBuffers<Lane>& row, Lane* __restrict strong_threshold,
                                       Lane* __restrict coarse_threshold) {
  const int cols = row.cols;
  const std::int32_t ratio_256 = plan.ratio_256, coarse_ratio_256 = plan.coarse_ratio_256;
  const std::int32_t* __restrict contrast = row.contrast;
  const std::int32_t* __restrict margin = row.margin;
  Fill(strong_threshold, strong_threshold + cols, Lane(0));
  for (std::size_t bit = 0; bit < std::size_t(axis.coding.code_bits); ++bit) {
    if (!((axis.reference_bits >> bit) & 1)) continue;
    const T* __restrict p = samples.Frame(axis.plain[bit]);
    const T* __restrict q = axis.inverse[bit] >= 0 ? samples.Frame(axis.inverse[bit]) : nullptr;
    const T* __restrict wr = plan.has_white_black ? samples.Frame(plan.white) : nullptr;
    const T* __restrict br = plan.has_white_black ? samples.Frame(plan.black) : nullptr;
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
    const std::int32_t medium = ((ratio_256 * std::int32_t(strong_threshold[x]) + 255) >> 8) - margin[x];
    strong_threshold[x] = Lane(medium < 0 ? 0 : medium);
  }
  const std::int32_t coarse_margin_factor = axis.all_inverses ? 1 : 2;
  #pragma omp simd
  for (int x = 0; x < cols; ++x) {
    const std::int32_t coarse = coarse_ratio_256 > 0
                                    ? ((coarse_ratio_256 * contrast[x] + 255) >> 8) - coarse_margin_factor * margin[x]
                                    : 0;
    coarse_threshold[x] = Lane(coarse < 0 ? 0 : coarse);
  }
}

// Two bits with inverses in one sweep over the row's arrays (half their
// loads and stores), the lower one applied first; `keep` clears what the
// arrays hold on the first sweep. Also the edges' raw material (see
// CodeRowBuffers): d0 and d1 take both pixels' doubled differences
// 2 (p - q) for the coarsest bit that changes towards the next pixel.
template <typename T, typename Lane>
POLESCAN_TILE_PASS void SweepBitPairRow(const CodeRowBuffers<Lane>& row, const T* pa_row, const T* qa_row,
                                        const T* pb_row, const T* qb_row, const Lane* bound_a_row,
                                        const Lane* bound_b_row, int bit, Lane* __restrict d0_row,
                                        Lane* __restrict d1_row) {
  const int cols = row.cols, tracked = row.tracked;
  const std::size_t next = row.next;
  std::uint16_t *__restrict code = row.code, *__restrict confident = row.confident, *__restrict strong = row.strong;
  std::uint16_t* __restrict change_bit = row.change_bit;
  const Lane* __restrict threshold = row.threshold;
  const std::uint16_t one_a = std::uint16_t(1u << bit), one_b = std::uint16_t(2u << bit);
  const T *__restrict pa = pa_row, *__restrict qa = qa_row, *__restrict pb = pb_row, *__restrict qb = qb_row;
  const T* __restrict pna = pa + next;
  const T* __restrict qna = qa + next;
  const T* __restrict pnb = pb + next;
  const T* __restrict qnb = qb + next;
  const Lane* __restrict bound_a = bound_a_row;
  const Lane* __restrict bound_b = bound_b_row;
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

// One bit with an inverse: the sweep of SweepBitPairRow for a single bit,
// adding to what the arrays hold.
template <typename T, typename Lane>
POLESCAN_TILE_PASS void SweepBitWithInverseRow(const CodeRowBuffers<Lane>& row, const T* p_row, const T* q_row,
                                               const Lane* bound_row, std::size_t bit, Lane* __restrict d0_row,
                                               Lane* __restrict d1_row) {
  const int cols = row.cols, tracked = row.tracked;
  std::uint16_t *__restrict code = row.code, *__restrict confident = row.confident, *__restrict strong = row.strong;
  std::uint16_t* __restrict change_bit = row.change_bit;
  const Lane* __restrict threshold = row.threshold;
  const Lane* __restrict bound = bound_row;
  const std::uint16_t one = std::uint16_t(1u << bit);
  const T* __restrict p = p_row;
  const T* __restrict q = q_row;
  const T* __restrict pn = p + row.next;
  const T* __restrict qn = q + row.next;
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
}

// One bit without an inverse: its doubled difference 2 p - white - black
// swings by the contrast, as |d| with an inverse does, so the doubled
// magnitude is held against twice a bound in |d| units (the trusted
// threshold, the medium bound) and against the contrast's fraction itself
// (bound_factor 1 for the coarsest bits).
template <typename T, typename Lane>
POLESCAN_TILE_PASS void SweepBitWithoutInverseRow(const CodeRowBuffers<Lane>& row, const T* p_row, const T* white_row,
                                                  const T* black_row, const Lane* bound_row, Lane bound_factor,
                                                  std::size_t bit, Lane* __restrict d0_row, Lane* __restrict d1_row) {
  const int cols = row.cols, tracked = row.tracked;
  std::uint16_t *__restrict code = row.code, *__restrict confident = row.confident, *__restrict strong = row.strong;
  std::uint16_t* __restrict change_bit = row.change_bit;
  const Lane* __restrict threshold = row.threshold;
  const Lane* __restrict bound = bound_row;
  const std::uint16_t one = std::uint16_t(1u << bit);
  const T* __restrict p = p_row;
  const T* __restrict wr = white_row;
  const T* __restrict br = black_row;
  const T* __restrict pn = p + row.next;
  const T* __restrict wn = wr + row.next;
  const T* __restrict bn = br + row.next;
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

// Pass 1's sweep in 16-bit lanes (8-bit samples) or 32-bit ones (16-bit
// samples): per pixel the code word, its trusted and full-swing bits, and in
// the same sweep (while the pixel's and its scan-line neighbour's samples
// are in cache) the edges' raw material: the coarsest bit whose sign
// differs from the next pixel's, and both pixels' doubled differences for
// it (2 (p - q), or 2 p - white - black), bits taken finest first so that
// the coarsest changed one is left. Pass 2 turns them into edges.
template <typename T, typename Lane>
POLESCAN_TILE_PASS void LaneSweepRow(const KernelPlan& plan, const KernelAxis& axis, const StackRow<T>& samples,
                                     std::int32_t coarsest_bits, const CodeRowBuffers<Lane>& row,
                                     const TileScratch& scratch) {
  const int cols = row.cols, tracked = row.tracked;
  const int bits = axis.coding.code_bits;
  // When bits 0 and 1 both have inverses the first two-bit sweep writes the
  // row's arrays instead of adding to them (no clearing pass).
  const bool pair_first = bits >= 2 && axis.inverse[0] >= 0 && axis.inverse[1] >= 0;
  if (!pair_first) {
    Fill(row.code, row.code + cols, std::uint16_t(0));
    Fill(row.confident, row.confident + cols, std::uint16_t(0));
    Fill(row.strong, row.strong + cols, std::uint16_t(0));
  }
  Lane* __restrict strong_threshold = LanePointer<Lane>(scratch.row_strong, scratch.row_strong16);
  Lane* __restrict coarse_threshold = LanePointer<Lane>(scratch.row_coarse, scratch.row_coarse16);
  SwingBoundsRow(plan, axis, samples, row, strong_threshold, coarse_threshold);
  // Each bit's bound (the medium and finer bits: strong_threshold).
  auto bound_of = [&](std::size_t bit) -> const Lane* {
    return ((coarsest_bits >> bit) & 1) ? coarse_threshold : strong_threshold;
  };
  Lane* __restrict d0_row = LanePointer<Lane>(scratch.row_d0, scratch.row_d016);
  Lane* __restrict d1_row = LanePointer<Lane>(scratch.row_d1, scratch.row_d116);
  if (!pair_first) {
    Fill(row.change_bit, row.change_bit + cols, std::uint16_t(0));
    Fill(d0_row, d0_row + cols, Lane(0));
    Fill(d1_row, d1_row + cols, Lane(0));
  }
  std::size_t bit = 0;
  for (; bit + 1 < std::size_t(bits) && axis.inverse[bit] >= 0 && axis.inverse[bit + 1] >= 0; bit += 2) {
    SweepBitPairRow(row, samples.Frame(axis.plain[bit]), samples.Frame(axis.inverse[bit]),
                    samples.Frame(axis.plain[bit + 1]), samples.Frame(axis.inverse[bit + 1]), bound_of(bit),
                    bound_of(bit + 1), int(bit), d0_row, d1_row);
  }
  for (; bit < std::size_t(bits); ++bit) {
    if (axis.inverse[bit] >= 0) {
      SweepBitWithInverseRow(row, samples.Frame(axis.plain[bit]), samples.Frame(axis.inverse[bit]), bound_of(bit), bit,
                             d0_row, d1_row);
    } else {
      const Lane bound_factor = Lane(((coarsest_bits >> bit) & 1) ? 1 : 2);
      SweepBitWithoutInverseRow(row, samples.Frame(axis.plain[bit]), samples.Frame(plan.white),
                                samples.Frame(plan.black), bound_of(bit), bound_factor, bit, d0_row, d1_row);
    }
  }
  // Halved back (exactly: the values are integers below 2^18).
  float* __restrict v0 = row.edge_t;
  float* __restrict v1 = row.edge_c;
  #pragma omp simd
  for (int x = 0; x < tracked; ++x) {
    v0[x] = 0.5f * float(d0_row[x]);
    v1[x] = 0.5f * float(d1_row[x]);
  }
}

// Pass 1, one row of the tile or its halo: contrast, pixel masks and per
// axis the code words, the bits trusted on their own (|d| >= threshold),
// the bits at full swing (the interference test) and the edges' raw
// material, all from the samples of this row and the next one along the
// scan line.
template <typename T>
POLESCAN_TILE_PASS void CodeRow(const KernelPlan& plan, const SpaceCodeOptions& options, const T* stack,
                                const TileRows& tile, const TileScratch& scratch, const bool* byte_lanes, int row) {
  // The lane type of the per-bit loops: differences of 8-bit samples fit 16
  // bits (twice the lanes per vector), those of 16-bit samples need 32.
  using Lane = std::conditional_t<sizeof(T) == 1, std::int16_t, std::int32_t>;
  const int cols = tile.cols;
  const bool sub_stripe = options.sub_stripe;
  const std::int32_t confidence_256 = plan.confidence_256;
  const StackRow<T> samples{stack, std::size_t(plan.width) * std::size_t(plan.height), tile.ImageRow(row)};
  const std::size_t local = tile.At(row - tile.halo_first, 0);
  std::int32_t* __restrict contrast = scratch.contrast + local;
  std::int32_t* __restrict level = scratch.level + local;
  Lane* __restrict threshold = LanePointer<Lane>(scratch.row_threshold, scratch.row_threshold16);
  PixelContrastRow(plan, options.reject_saturated, samples, contrast, level, scratch.mask + local);
  #pragma omp simd
  for (int x = 0; x < cols; ++x) threshold[x] = Lane((confidence_256 * contrast[x] + 255) >> 8);
  const bool halo_row = row < tile.first || row >= tile.end;
  for (int a = 0; a < plan.num_axes; ++a) {
    const KernelAxis& axis = plan.axes[a];
    // The halo rows serve only the fits of an axis scanned along columns:
    // one scanned along rows reads nothing of them.
    if (halo_row && axis.scan.along_rows) continue;
    if (!sub_stripe) {
      WholeStripeCodeRow<T, Lane>(plan, axis, samples, scratch.code[a] + local);
      continue;
    }
    // The bits above the reference's (runs beyond
    // interference_reference_max_run_stripes), bound by the contrast.
    const std::int32_t coarsest_bits = axis.coarse_bits & ~axis.reference_bits;
    std::int32_t* margin = scratch.row_fit_flags;
    InterferenceMarginRow(axis, plan.interference_sigmas, cols, level, margin);
    // Each pixel's next one along the scan line; the last pixel of a scan
    // line (and the tile's last row for a column scan) has none, so the
    // edges' raw material is tracked for pixels [0, tracked).
    const bool along_rows = axis.scan.along_rows;
    CodeRowBuffers<Lane> buffers;
    buffers.contrast = contrast;
    buffers.margin = margin;
    buffers.threshold = threshold;
    buffers.code = scratch.code[a] + local;
    buffers.confident = scratch.confident[a] + local;
    buffers.strong = scratch.strong[a] + local;
    buffers.change_bit = scratch.edge_bit[a] + local;
    buffers.edge_t = scratch.edge_t[a] + local;
    buffers.edge_c = scratch.edge_c[a] + local;
    buffers.next = along_rows ? 1 : std::size_t(cols);
    buffers.cols = cols;
    buffers.tracked = along_rows ? cols - 1 : (row + 1 < tile.halo_end ? cols : 0);
    if constexpr (sizeof(T) == 1) {
      if (byte_lanes[a]) {
        ByteLaneSweepRow(plan, axis, samples, coarsest_bits, buffers, scratch.row_bytes);
        continue;
      }
    }
    LaneSweepRow(plan, axis, samples, coarsest_bits, buffers, scratch);
  }
}

// Without sub-stripe fits, each pixel's coordinate is its stripe's centre
// (no residual), where the pixel is unmasked and its code possible.
inline void WholeStripeOutputs(const KernelAxis& axis, const TileRows& tile, const TileScratch& scratch,
                               const KernelOutput& out, int a) {
  const int cols = tile.cols;
  const float w = float(axis.coding.stripe_width_px);
  const float offset_px = float(axis.coding.offset_px);
  const std::int32_t possible = std::int32_t((axis.possible_stripes < (1L << 30) ? axis.possible_stripes : (1L << 30)));
  // Branch-free Gray-or-binary: all ones for Gray code, else zero.
  const std::uint32_t gray_mask = axis.gray ? 0xffffffffu : 0u;
  for (int row = tile.first; row < tile.end; ++row) {
    const std::size_t base = tile.At(row - tile.halo_first, 0);
    const std::size_t out_base = tile.OutputRow(row);
    const std::uint8_t* __restrict pixel_mask = scratch.mask + base;
    const std::uint16_t* __restrict word = scratch.code[a] + base;
    std::uint8_t* __restrict axis_mask = scratch.axis_mask[a] + out_base;
    std::uint8_t* __restrict axis_estimate = scratch.axis_estimate[a] + out_base;
    std::uint8_t* __restrict axis_reason = scratch.axis_reason[a] + out_base;
    float* __restrict coordinate = out.coordinate[a] + tile.ImageRow(row);
    float* __restrict residual = out.residual[a] + tile.ImageRow(row);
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
}

// Pass 2, the edges: between each pixel and the next along the scan line,
// the coarsest changed bit's boundary when it is one (the code rises in the
// axis's direction there), where both pixels are unmasked. Its position t
// in [0, 1] is where d crosses zero, kept for a step of at least
// edge_min_step of the contrast; a step short of that but certain from the
// noise is a weak edge (-2 - t), which only the noise fit uses.
POLESCAN_TILE_PASS void FindEdges(const KernelPlan& plan, int a, bool fallback, const TileRows& tile,
                                  const TileScratch& scratch) {
  const KernelAxis& axis = plan.axes[a];
  const int cols = tile.cols, rows = tile.rows;
  const float w = float(axis.coding.stripe_width_px);
  const float offset_px = float(axis.coding.offset_px);
  const bool along_rows = axis.scan.along_rows;
  const std::size_t step = along_rows ? 1 : std::size_t(tile.pitch);  // to the next pixel in the tile
  const std::uint16_t* __restrict code = scratch.code[a];
  float* __restrict edge_t = scratch.edge_t[a];
  float* __restrict edge_c = scratch.edge_c[a];
  float* __restrict edge_var = scratch.edge_var[a];
  const std::uint32_t gray_mask = axis.gray ? 0xffffffffu : 0u;
  const std::int32_t gray_bit = axis.gray ? 1 : 0;
  const std::int32_t rising_wanted = axis.scan.sign > 0 ? 1 : 0;
  const float step_factor = plan.step_factor;
  const int edge_rows = along_rows ? rows : rows - 1;
  const int edge_columns = along_rows ? cols - 1 : cols;
  // The last pixel of each scan line has no next one.
  if (along_rows) {
    for (int r = 0; r < rows; ++r) edge_t[tile.At(r, cols - 1)] = -1.0f;
  } else {
    Fill(edge_t + tile.At(rows - 1, 0), edge_t + tile.At(rows - 1, 0) + cols, -1.0f);
  }
  const std::uint16_t* __restrict change_bit = scratch.edge_bit[a];
  // (Along rows, only the tile's own rows: pass 1 skipped the halo's.)
  const int first_edge_row = along_rows ? tile.first - tile.halo_first : 0;
  const int end_edge_row = along_rows ? tile.end - tile.halo_first : edge_rows;
  // The noise of d (SpaceCodeOptions::fallback's weak edges and weights).
  const float noise_c0 = axis.noise_c0, noise_c1 = axis.noise_c1;
  const float weak_k2 = fallback ? plan.weak_k2 : 1e30f;
  for (int r = first_edge_row; r < end_edge_row; ++r) {
    const std::size_t base = tile.At(r, 0);
    const std::uint8_t* __restrict pixel_mask = scratch.mask;
    const std::int32_t* __restrict contrast = scratch.contrast;
    const std::int32_t* __restrict level = scratch.level;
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
      const bool strong = Abs(difference) >= step_factor * contrast_sum;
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
}

// What pass 3 needs of one axis: its constants, and the tile buffers its
// fits read and write (at their first element).
struct AxisFit {
  const KernelAxis* axis = nullptr;
  float w = 1, offset_px = 0;          // stripe width and offset, projector px
  float inverse_w = 1;                 // 1 / w
  float sign = 1;                      // the scan's sign: the fitted line's slope must have it
  std::int32_t possible = 0;           // the stripes whose codes are possible
  std::uint32_t gray_mask = 0;         // all ones for Gray code, else zero
  std::int32_t gray_mask_signed = 0;   // the same as a signed word
  bool along_rows = true;
  std::size_t step = 1;                // to the next pixel along the scan line in the tile buffers
  int line_length = 0;                 // pixels along a scan line
  int image_rows = 0, cols = 0;
  int window = 0, wide_window = 0;     // window_px, wide_window_px
  bool fallback = false;               // run the noise fit (SpaceCodeOptions::fallback)
  int fallback_window = 0;             // fallback_window_px
  float max_ms = 0;                    // max_residual_stripes, projector px
  float max_mean_square = 0;           // its square
  float max_coarse = 0;                // max_coarse_disagreement_stripes, projector px
  float margin = 0;                    // interference_margin_stripes
  std::int32_t coarse_bits = 0;        // the bits the interference test looks at
  FallbackAxis noise_fit;              // the noise fit's constants
  // The tile buffers (TileScratch), padded.
  const std::uint16_t *code = nullptr, *confident = nullptr, *strong = nullptr;
  const float *edge_t = nullptr, *edge_c = nullptr, *edge_var = nullptr;
  const std::uint8_t* pixel_mask = nullptr;
  // The tile's output rows of this axis (TileScratch::axis_*).
  std::uint8_t *axis_mask = nullptr, *axis_estimate = nullptr, *axis_reason = nullptr;
  // The image's outputs of this axis.
  float *coordinate = nullptr, *residual = nullptr;
  // The row scratch: each pixel's plain decode, and the line fit's results.
  float *reference = nullptr, *alpha = nullptr, *mean_square = nullptr;
  std::int32_t* flags = nullptr;
};

inline AxisFit AxisFitOf(const KernelPlan& plan, const SpaceCodeOptions& options, int a, bool fallback,
                         const TileRows& tile, const TileScratch& scratch, const KernelOutput& out) {
  const KernelAxis& axis = plan.axes[a];
  AxisFit fit;
  fit.axis = &axis;
  fit.w = float(axis.coding.stripe_width_px);
  fit.offset_px = float(axis.coding.offset_px);
  fit.inverse_w = 1.0f / fit.w;
  fit.sign = float(axis.scan.sign);
  fit.possible = std::int32_t((axis.possible_stripes < (1L << 30) ? axis.possible_stripes : (1L << 30)));
  fit.gray_mask = axis.gray ? 0xffffffffu : 0u;
  fit.gray_mask_signed = axis.gray ? -1 : 0;
  fit.along_rows = axis.scan.along_rows;
  fit.step = fit.along_rows ? 1 : std::size_t(tile.pitch);
  fit.line_length = fit.along_rows ? tile.cols : tile.image_rows;
  fit.image_rows = tile.image_rows;
  fit.cols = tile.cols;
  fit.window = options.window_px;
  fit.wide_window = options.wide_window_px;
  fit.fallback = fallback;
  fit.fallback_window = plan.fallback_window;
  fit.max_ms = float(options.max_residual_stripes * axis.coding.stripe_width_px);
  fit.max_mean_square = fit.max_ms * fit.max_ms;
  fit.max_coarse = float(options.max_coarse_disagreement_stripes * axis.coding.stripe_width_px);
  // The interference test's margin (stripes) and the bits it looks at:
  // those whose runs (2^(bit+1) stripes) exceed twice the margin.
  fit.margin = float(options.interference_margin_stripes);
  fit.coarse_bits = axis.coarse_bits;
  fit.noise_fit = FallbackAxisOf(plan, axis);
  fit.code = scratch.code[a];
  fit.confident = scratch.confident[a];
  fit.strong = scratch.strong[a];
  fit.edge_t = scratch.edge_t[a];
  fit.edge_c = scratch.edge_c[a];
  fit.edge_var = scratch.edge_var[a];
  fit.pixel_mask = scratch.mask;
  fit.axis_mask = scratch.axis_mask[a];
  fit.axis_estimate = scratch.axis_estimate[a];
  fit.axis_reason = scratch.axis_reason[a];
  fit.coordinate = out.coordinate[a];
  fit.residual = out.residual[a];
  fit.reference = scratch.row_reference;
  fit.alpha = scratch.row_alpha;
  fit.mean_square = scratch.row_mean_square;
  fit.flags = scratch.row_fit_flags;
  return fit;
}

// Pass 3's fine fit, its first two loops, over pixels [x_begin, x_end) of a
// row: each pixel's plain decode (the reference the fit's coordinates are
// taken against), then the least-squares line through the edges of
// intervals k - kWindow .. k + kWindow - 1 along the scan line
// (|t - k| <= kWindow), in moments relative to the pixel (u = t - k) and to
// its plain decode (v = c - reference), and the flags of its tests: edges on
// both sides (or within a pixel at a scan line's end), the slope's sign and
// the disagreement with the plain decode, more than three edges (a refit
// can drop one), an impossible code. The window is a compile-time constant
// so that its loop unrolls and the pixel loop vectorises with the moments
// in registers. Two loops, so that the float one touches only 32-bit data
// and vectorises at the float width (with the 16-bit words in it the vector
// factor follows the narrowest type and the moments spill).
template <int kWindow>
POLESCAN_TILE_PASS void FitMomentsRow(const AxisFit& fit, const TileRows& tile, int row, int x_begin, int x_end) {
  const std::size_t base = tile.At(row - tile.halo_first, 0);
  const float w = fit.w, offset_px = fit.offset_px, sign = fit.sign, max_coarse = fit.max_coarse;
  const std::int32_t possible = fit.possible;
  const std::uint32_t gray_mask = fit.gray_mask;
  const bool along_rows = fit.along_rows;
  float* __restrict reference = fit.reference;
  const std::uint16_t* __restrict word = fit.code + base;
  const float* __restrict et0 = fit.edge_t + base;
  const float* __restrict ec0 = fit.edge_c + base;
  const std::ptrdiff_t line_step = std::ptrdiff_t(fit.step);
  const bool row_end = !along_rows && (row < kWindow || row >= fit.image_rows - kWindow);
  // Pixels within a window of the scan line's ends may extrapolate.
  const std::int32_t row_end_flag = row_end ? 1 : 0;
  const int first_inner = along_rows ? kWindow : 0;
  const int last_inner = along_rows ? fit.line_length - kWindow : fit.cols;
  float* __restrict fit_alpha = fit.alpha;
  float* __restrict fit_mean_square = fit.mean_square;
  std::int32_t* __restrict fit_flags = fit.flags;
  int x_float = x_begin;
#if defined(__AVX512F__)
  x_float = FitMomentsAvx512<kWindow>(
      FitRowArgs{word, fit.axis->gray, offset_px, w, possible, reference, et0, ec0, line_step, row_end_flag,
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
}

// Pass 3's fine fit, its tests, over pixels [x_begin, x_end) of a row: the
// fit passes when it is bracketed by edges, fits well, has the right shape,
// agrees with every bit the pixel decodes with confidence and shows no
// foreign light; a poor fit with more than three edges goes to the robust
// refit (reason 255 for now). wide: the second fit, with the wider window,
// which writes only the pixels the first left unreliable (few edges) and
// sends poor fits to inconsistent.
POLESCAN_TILE_PASS void FitTestsRow(const AxisFit& fit, const TileRows& tile, int row, bool wide, int x_begin,
                                    int x_end) {
  const std::size_t base = tile.At(row - tile.halo_first, 0);
  const std::size_t out_base = tile.OutputRow(row);
  const float offset_px = fit.offset_px, inverse_w = fit.inverse_w, margin = fit.margin;
  const float max_mean_square = fit.max_mean_square;
  const std::int32_t gray_mask_signed = fit.gray_mask_signed, coarse_bits = fit.coarse_bits;
  std::uint8_t* __restrict axis_mask = fit.axis_mask + out_base;
  float* __restrict coordinate = fit.coordinate + tile.ImageRow(row);
  float* __restrict residual = fit.residual + tile.ImageRow(row);
  const std::uint8_t* __restrict pixel_mask = fit.pixel_mask + base;
  const std::uint16_t* __restrict word = fit.code + base;
  const std::uint16_t* __restrict trusted = fit.confident + base;
  const std::uint16_t* __restrict strong_row = fit.strong + base;
  const float* __restrict fit_alpha = fit.alpha;
  const float* __restrict fit_mean_square = fit.mean_square;
  const std::int32_t* __restrict fit_flags = fit.flags;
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
}

// The fine fit of pixels [x_begin, x_end) of a row with a window of kWindow.
// (Out of line, one copy per window: inlined at both calls it would double
// the largest code of the kernel for nothing.)
template <int kWindow>
void FitRow(const AxisFit& fit, const TileRows& tile, int row, bool wide, int x_begin, int x_end) {
  FitMomentsRow<kWindow>(fit, tile, row, x_begin, x_end);
  FitTestsRow(fit, tile, row, wide, x_begin, x_end);
}

// FitRow with the window (1..8) as its compile-time constant.
inline void FitRowWithWindow(const AxisFit& fit, const TileRows& tile, int row, int window, bool wide, int x_begin,
                             int x_end) {
  switch (window) {
    case 1: FitRow<1>(fit, tile, row, wide, x_begin, x_end); break;
    case 2: FitRow<2>(fit, tile, row, wide, x_begin, x_end); break;
    case 3: FitRow<3>(fit, tile, row, wide, x_begin, x_end); break;
    case 4: FitRow<4>(fit, tile, row, wide, x_begin, x_end); break;
    case 5: FitRow<5>(fit, tile, row, wide, x_begin, x_end); break;
    case 6: FitRow<6>(fit, tile, row, wide, x_begin, x_end); break;
    case 7: FitRow<7>(fit, tile, row, wide, x_begin, x_end); break;
    default: FitRow<8>(fit, tile, row, wide, x_begin, x_end); break;
  }
}

// The wider window's fit (wide_window_px), over the runs of pixels the fine
// fit left unreliable only: too few edges, as at blurred fine bits or dense
// stripes. It writes no other pixel, and each pixel's fit is its own, so
// how the pixels are grouped does not change their bytes. Blocks of 64
// pixels are screened first (few pixels need it).
POLESCAN_TILE_PASS void WideFitRow(const AxisFit& fit, const TileRows& tile, int row) {
  const int cols = tile.cols;
  const std::uint8_t* axis_mask = fit.axis_mask + tile.OutputRow(row);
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
      FitRowWithWindow(fit, tile, row, fit.wide_window, true, x0, x1);
      x0 = x1;
    }
  }
}

// The fine fit's interference test (FitTestsRow) at a coordinate from one
// of the scalar refits: whether a coarse bit far from its own edges swings
// short (`strong`: the pixel's bits at full swing).
inline bool SwingsShortAt(const AxisFit& fit, double coordinate, std::int32_t strong) {
  const double shifted = (coordinate + 0.5 - double(fit.offset_px)) * double(fit.inverse_w) + 65536.0;
  const std::int32_t gray_mask_signed = fit.gray_mask_signed;
  auto word_at = [gray_mask_signed](double v) {
    const std::int32_t stripe = std::int32_t(v) - 65536;
    return stripe ^ (gray_mask_signed & (stripe >> 1));
  };
  const std::int32_t g_mid = word_at(shifted);
  const std::int32_t far_bits =
      ~((word_at(shifted - double(fit.margin)) ^ g_mid) | (word_at(shifted + double(fit.margin)) ^ g_mid)) &
      fit.coarse_bits;
  return (far_bits & ~strong) != 0;
}

// The robust refit of one pixel whose fine fit is poor (a depth edge or a
// stray crossing inside its window): the line through its window's edges in
// double precision, dropping the worst edge while the fit stays poor (at
// most twice, keeping three). Then the fine fit's tests. Returns the
// pixel's axis mask; where it is 0 the coordinate and residual are written.
// (`pixel`: the pixel's element of the tile buffers.)
inline std::uint8_t RobustRefitPixel(const AxisFit& fit, std::size_t pixel, bool line_end, float reference,
                                     float* coordinate, float* residual) {
  const int window = fit.window;
  double ft[16], fc[16];  // at most 2 x window_px (<= 8) edges
  int nf = 0;
  for (int j = -window; j < window; ++j) {
    const std::size_t e = pixel + std::size_t(std::ptrdiff_t(j) * std::ptrdiff_t(fit.step));
    if (fit.edge_t[e] < 0) continue;
    ft[nf] = j + double(fit.edge_t[e]);
    fc[nf] = fit.edge_c[e];
    ++nf;
  }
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
    if (rms <= fit.max_ms || !fitted || std::size_t(nf) <= 3) break;
    for (std::size_t e = worst; e + 1 < std::size_t(nf); ++e) {
      ft[e] = ft[e + 1];
      fc[e] = fc[e + 1];
    }
    --nf;
  }
  bool consistent = fitted && rms <= fit.max_ms && beta * fit.axis->scan.sign > 0 &&
                    Abs(alpha - reference) <= fit.max_coarse;
  if (consistent) {
    const std::int32_t word = fit.code[pixel], trusted = fit.confident[pixel];
    const double shifted = (alpha + 0.5 - fit.offset_px) * double(fit.inverse_w) + 65536.0;
    const std::int32_t s_lo = std::int32_t(shifted - 0.5) - 65536, s_hi = std::int32_t(shifted + 0.5) - 65536;
    const std::int32_t word_lo = fit.axis->gray ? (s_lo ^ (s_lo >> 1)) : s_lo;
    const std::int32_t word_hi = fit.axis->gray ? (s_hi ^ (s_hi >> 1)) : s_hi;
    consistent = (trusted & (word_lo ^ word) & (word_hi ^ word)) == 0;
  }
  if (consistent && fit.coarse_bits && SwingsShortAt(fit, alpha, std::int32_t(fit.strong[pixel]))) {
    return kRangeInterfered;
  }
  if (consistent) {
    *coordinate = float(alpha);
    *residual = float(rms);
  }
  return consistent ? 0 : kRangeInconsistent;
}

// The robust refit of the row's pixels the fine fit marked for it (255),
// screened 64 pixels at a time: few pixels need it.
POLESCAN_TILE_PASS void RobustRefitRow(const AxisFit& fit, const TileRows& tile, int row, bool row_end) {
  const int cols = tile.cols, window = fit.window;
  const std::size_t base = tile.At(row - tile.halo_first, 0);
  std::uint8_t* axis_mask = fit.axis_mask + tile.OutputRow(row);
  float* coordinate = fit.coordinate + tile.ImageRow(row);
  float* residual = fit.residual + tile.ImageRow(row);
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
    const bool line_end = row_end || (fit.along_rows && (x < window || x >= fit.line_length - window));
    axis_mask[x] = RobustRefitPixel(fit, base + std::size_t(x), line_end, fit.reference[x], coordinate + x,
                                    residual + x);
  }
}

// Each pixel's estimate and reason as the fits left them (a pixel the wide
// fit decided has kWideFit, and counts as few edges where it failed).
// (Out of line: inlined after the refits, GCC 12 no longer if-converts its
// selects, and the loop stays scalar.)
__attribute__((noinline)) void AxisReasonsRow(const AxisFit& fit, const TileRows& tile, int row) {
  const int cols = tile.cols;
  const std::size_t out_base = tile.OutputRow(row);
  const std::uint8_t* __restrict axis_mask = fit.axis_mask + out_base;
  std::uint8_t* __restrict axis_estimate = fit.axis_estimate + out_base;
  std::uint8_t* __restrict axis_reason = fit.axis_reason + out_base;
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
}

// The noise fit (SpaceCodeOptions::fallback, step 1) of the row's pixels the
// fits left unreliable or inconsistent, screened 64 at a time (few need
// it): weighted by each edge's noise, weak edges included. It must land
// near the plain decode (max_coarse_disagreement_stripes, as the fine fit),
// agree with every confident bit and pass the fine fit's interference test
// at its own coordinate. The codes (step 2) follow after the tiles.
POLESCAN_TILE_PASS void NoiseFitRow(const AxisFit& fit, const TileRows& tile, int row, bool row_end) {
  const int cols = tile.cols, fallback_window = fit.fallback_window;
  const std::size_t base = tile.At(row - tile.halo_first, 0);
  const std::size_t out_base = tile.OutputRow(row);
  std::uint8_t* axis_mask = fit.axis_mask + out_base;
  std::uint8_t* axis_estimate = fit.axis_estimate + out_base;
  std::uint8_t* axis_reason = fit.axis_reason + out_base;
  float* coordinate = fit.coordinate + tile.ImageRow(row);
  float* residual = fit.residual + tile.ImageRow(row);
  const std::uint8_t* pixel_mask = fit.pixel_mask + base;
  const float* reference = fit.reference;
  for (int block = 0; block < cols; block += 64) {
    const int block_end = Min(cols, block + 64);
    int any = 0;
    for (int x = block; x < block_end; ++x) {
      any |= int(axis_mask[x] == kRangeUnreliableBit || axis_mask[x] == kRangeInconsistent) & int(pixel_mask[x] == 0);
    }
    if (!any) continue;
    for (int x = block; x < block_end; ++x) {
      if (pixel_mask[x] != 0 || !(axis_mask[x] == kRangeUnreliableBit || axis_mask[x] == kRangeInconsistent)) continue;
      const bool line_end =
          row_end || (fit.along_rows && (x < fallback_window || x >= fit.line_length - fallback_window));
      const std::size_t e = base + std::size_t(x);
      const NoiseFitResult noise_fit = NoiseFitPixel(fit.noise_fit, fit.edge_t + e, fit.edge_c + e, fit.edge_var + e,
                                                     std::ptrdiff_t(fit.step), double(reference[x]), line_end);
      if (!noise_fit.ok || Abs(noise_fit.coordinate - double(reference[x])) > double(fit.max_coarse) ||
          !AgreesWithTrusted(fit.noise_fit, noise_fit.coordinate, std::int32_t(fit.code[e]),
                             std::int32_t(fit.confident[e]))) {
        continue;
      }
      if (fit.coarse_bits && SwingsShortAt(fit, noise_fit.coordinate, std::int32_t(fit.strong[e]))) {
        axis_mask[x] = kRangeInterfered;
        axis_reason[x] = std::uint8_t(RangeReason::kInterfered);
        continue;
      }
      axis_mask[x] = 0;
      coordinate[x] = float(noise_fit.coordinate);
      residual[x] = float(noise_fit.rms_px);
      axis_estimate[x] = std::uint8_t(RangeEstimate::kNoiseFit);
    }
  }
}

// Pass 3, one output row of one axis: the fine fit; the wide one where it
// found too few edges (wide_window_px); the robust refit where it fits
// poorly; each pixel's estimate and reason; then, with fallbacks, the noise
// fit where all of them failed.
POLESCAN_TILE_PASS void FitAxisRow(const AxisFit& fit, const TileRows& tile, int row) {
  const int cols = tile.cols;
  FitRowWithWindow(fit, tile, row, fit.window, false, 0, cols);
  {
    // Which fit a pixel that ends valid has: the wide one where the first
    // found too few edges.
    const std::size_t out_base = tile.OutputRow(row);
    const std::uint8_t* __restrict axis_mask = fit.axis_mask + out_base;
    std::uint8_t* __restrict axis_estimate = fit.axis_estimate + out_base;
    #pragma omp simd
    for (int x = 0; x < cols; ++x) {
      axis_estimate[x] = axis_mask[x] == kRangeUnreliableBit ? std::uint8_t(RangeEstimate::kWideFit)
                                                              : std::uint8_t(RangeEstimate::kFineFit);
    }
  }
  if (fit.wide_window > fit.window) WideFitRow(fit, tile, row);
  // A column scan's pixels within a window of the image's first or last row
  // may extrapolate (the refits' line_end).
  const bool row_end = !fit.along_rows && (row < fit.window || row >= fit.image_rows - fit.window);
  RobustRefitRow(fit, tile, row, row_end);
  AxisReasonsRow(fit, tile, row);
  if (fit.fallback) NoiseFitRow(fit, tile, row, row_end);
}

// The tile's per-axis buffers as pass 4 reads them (with one axis both
// entries are the same, and the second writes the same values again).
struct AxisPair {
  const std::uint8_t *mask[2], *estimate[2], *reason[2];
  std::uint8_t* estimate_out[2];
};

// Pass 4, one output row: a pixel is valid only when every axis is. Its
// mask is every reason of the pixel and its axes; its estimate the coarser
// axis's; its reason the pixel's own, else that of the first axis that
// failed, else that of the axis with the coarser estimate.
POLESCAN_TILE_PASS void CombineAxesRow(const TileRows& tile, const TileScratch& scratch, const KernelOutput& out,
                                       const AxisPair& axes, float inverse_full_scale, int row) {
  const int cols = tile.cols;
  const std::size_t global0 = tile.ImageRow(tile.first);
  const std::size_t local = tile.At(row - tile.halo_first, 0);
  const std::size_t out_row = tile.OutputRow(row);
  std::uint8_t* __restrict mask_out = out.mask + global0;
  float* __restrict contrast_out = out.contrast + global0;
  const std::uint8_t* __restrict axis_mask0 = axes.mask[0];
  const std::uint8_t* __restrict axis_mask1 = axes.mask[1];
  const std::uint8_t* __restrict axis_estimate0 = axes.estimate[0];
  const std::uint8_t* __restrict axis_estimate1 = axes.estimate[1];
  const std::uint8_t* __restrict axis_reason0 = axes.reason[0];
  const std::uint8_t* __restrict axis_reason1 = axes.reason[1];
  std::uint8_t* __restrict estimate_out = out.estimate + global0;
  std::uint8_t* __restrict reason_out = out.reason + global0;
  std::uint8_t* __restrict axis_estimate_out0 = axes.estimate_out[0] + global0;
  std::uint8_t* __restrict axis_estimate_out1 = axes.estimate_out[1] + global0;
  const std::uint8_t* __restrict pixel_mask = scratch.mask + local;
  const std::int32_t* __restrict contrast = scratch.contrast + local;
  #pragma omp simd
  for (int x = 0; x < cols; ++x) {
    const std::size_t j = out_row + std::size_t(x);
    const std::uint8_t pm = pixel_mask[x], m0 = axis_mask0[j], m1 = axis_mask1[j];
    const std::uint8_t reasons = std::uint8_t(pm | m0 | m1);
    mask_out[j] = reasons ? reasons : std::uint8_t(kRangeValid);
    contrast_out[j] = float(contrast[x]) * inverse_full_scale;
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
}

// The pixels of one row of the output mask per reason bit 0..6, added to
// `totals`, in 32-bit lanes within the row (64-bit ones across 64 byte lanes
// took 56 registers).
POLESCAN_TILE_PASS void CountReasonsRow(const std::uint8_t* __restrict written, int cols, std::int64_t* totals) {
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
  totals[0] += c0;
  totals[1] += c1;
  totals[2] += c2;
  totals[3] += c3;
  totals[4] += c4;
  totals[5] += c5;
  totals[6] += c6;
}

// Pass 4: the tile's output masks, estimates, reasons and contrast, and the
// pixels per reason added to counts[0..6].
POLESCAN_TILE_PASS void WriteTileOutputs(const KernelPlan& plan, const TileRows& tile, const TileScratch& scratch,
                                         const KernelOutput& out, std::int64_t* counts) {
  const int second = plan.num_axes > 1 ? 1 : 0;
  AxisPair axes;
  for (int a = 0; a < 2; ++a) {
    const int axis = a == 0 ? 0 : second;
    axes.mask[a] = scratch.axis_mask[axis];
    axes.estimate[a] = scratch.axis_estimate[axis];
    axes.reason[a] = scratch.axis_reason[axis];
    axes.estimate_out[a] = out.axis_estimate[axis];
  }
  const float inverse_full_scale = plan.inverse_full_scale;
  std::int64_t totals[7] = {};
  for (int row = tile.first; row < tile.end; ++row) {
    CombineAxesRow(tile, scratch, out, axes, inverse_full_scale, row);
    CountReasonsRow(out.mask + tile.ImageRow(tile.first) + tile.OutputRow(row), tile.cols, totals);
  }
  for (int bit = 0; bit < 7; ++bit) counts[bit] += totals[bit];
}

// The passes wrote the coordinates and residuals straight into the output,
// NaN wherever the pixel or the axis is masked; left to mask (without
// fallbacks) are the pixels one axis decoded while the other did not (few:
// screened 64 at a time). With fallbacks the codes after the tiles decide
// those pixels: an axis that failed may still get a code, and the pixel
// keeps the other's fit.
inline void MaskOneAxisPixels(const KernelPlan& plan, const TileRows& tile, const TileScratch& scratch,
                              const KernelOutput& out) {
  const int cols = tile.cols, num_axes = plan.num_axes;
  const std::size_t global0 = tile.ImageRow(tile.first);
  const std::uint8_t* axis_mask0 = scratch.axis_mask[0];
  const std::uint8_t* axis_mask1 = scratch.axis_mask[1];
  for (int row = tile.first; row < tile.end; ++row) {
    const std::uint8_t* pixel_mask = scratch.mask + tile.At(row - tile.halo_first, 0);
    const std::size_t out_row = tile.OutputRow(row);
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
        for (int a = 0; a < num_axes; ++a) {
          out.coordinate[a][global0 + out_row + std::size_t(x)] = kNaN;
          out.residual[a][global0 + out_row + std::size_t(x)] = kNaN;
        }
      }
    }
  }
}

// One tile of rows: pass 1 codes every row of the tile and its halo, then
// per axis pass 2 finds the edges and pass 3 fits them (or, for whole
// stripes, each pixel takes its stripe's centre), and pass 4 combines the
// axes into the tile's outputs.
template <typename T>
void DecodeTileImpl(const KernelPlan& plan, const SpaceCodeOptions& options, const T* stack, int tile_index,
                    const TileScratch& scratch, const KernelOutput& out, std::int64_t* counts) {
  const bool sub_stripe = options.sub_stripe;
  const TileRows tile = TileRowsOf(plan, sub_stripe, tile_index);
  const int num_axes = plan.num_axes;
  PadTileBuffers(tile, num_axes, scratch);
  bool byte_lanes[kMaxAxes] = {};
  for (int a = 0; a < num_axes; ++a) byte_lanes[a] = SweepsInBytes<T>(plan.axes[a], sub_stripe);
  for (int row = tile.halo_first; row < tile.halo_end; ++row) {
    CodeRow(plan, options, stack, tile, scratch, byte_lanes, row);
  }
  const bool fallback = plan.fallback && sub_stripe;
  for (int a = 0; a < num_axes; ++a) {
    if (!sub_stripe) {
      WholeStripeOutputs(plan.axes[a], tile, scratch, out, a);
      continue;
    }
    FindEdges(plan, a, fallback, tile, scratch);
    const AxisFit fit = AxisFitOf(plan, options, a, fallback, tile, scratch, out);
    for (int row = tile.first; row < tile.end; ++row) FitAxisRow(fit, tile, row);
  }
  WriteTileOutputs(plan, tile, scratch, out, counts);
  if (num_axes > 1 && !fallback) MaskOneAxisPixels(plan, tile, scratch, out);
}

#undef POLESCAN_TILE_PASS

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
