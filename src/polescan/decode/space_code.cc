#include "polescan/decode/space_code.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "polescan/decode/space_code_kernel.h"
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
  std::vector<float> edge_t[kMaxAxes], edge_c[kMaxAxes];
  std::vector<std::uint16_t> edge_bit[kMaxAxes];
  std::vector<std::uint8_t> axis_mask[kMaxAxes];
  std::vector<std::int32_t> contrast;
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
      scratch.axis_mask[a] = grow(axis_mask[a], out_pixels);
    }
    scratch.contrast = grow(contrast, padded);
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

// Masks valid pixel i for `reason` after the tiles (the result's arrays and counts).
void MaskAfterTiles(SpaceCodeResult* result, std::size_t i, DecodeMask reason) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  result->mask[i] = reason;
  for (std::vector<float>& axis : result->coordinate) axis[i] = nan;
  for (std::vector<float>& axis : result->residual_px) axis[i] = nan;
  --result->reason_count[0];
  ++result->reason_count[__builtin_ctz(unsigned(reason))];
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
  const std::int32_t coarse_bound = (coarse_256 * contrast + 255) >> 8;
  for (int a = 0; a < plan.num_axes; ++a) {
    const KernelAxis& axis = plan.axes[a];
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
      const std::int32_t bound2 = medium                      ? 2 * ((medium_256 * (reference2 / 2) + 255) >> 8)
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
    ForEachMasked(mask, begin, end, kDecodeUnreliable | kDecodeInconsistent | kDecodeInterfered, [&](std::size_t i) {
      if (mask[i] & kDecodeInterfered) {
        seeds[std::size_t(block)].push_back(i);
        return;
      }
      // A seed of another reason matters only next to a valid pixel.
      bool next_to_valid = false;
      ForEachNeighbour(i, width, height, [&](std::size_t j) { next_to_valid |= mask[j] == kDecodeValid; });
      if (!next_to_valid) return;
      PlainCoordinates(stack, plan, i, coordinates);
      if (SwingsShort(stack, plan, options, i, coordinates, plan.ratio_256, plan.coarse_ratio_256)) {
        seeds[std::size_t(block)].push_back(i);
      }
    });
  });
  std::vector<std::size_t> open;
  for (const std::vector<std::size_t>& found : seeds) open.insert(open.end(), found.begin(), found.end());
  double coordinates[kMaxAxes];
  while (!open.empty()) {
    const std::size_t i = open.back();
    open.pop_back();
    ForEachNeighbour(i, width, height, [&](std::size_t j) {
      if (result->mask[j] != kDecodeValid) return;
      for (int a = 0; a < plan.num_axes; ++a) coordinates[a] = result->coordinate[std::size_t(a)][j];
      if (!SwingsShort(stack, plan, options, j, coordinates, grow_256, grow_256)) return;
      MaskAfterTiles(result, j, kDecodeInterfered);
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
  ForEachMasked(result->mask.data(), 0, result->mask.size(), kDecodeInterfered,
                [&](std::size_t i) { interfered.push_back(i); });
  for (int a = 0; a < plan.num_axes; ++a) {
    const bool along_rows = plan.axes[a].scan.along_rows;
    for (std::size_t i : interfered) {
      const int y = int(i / std::size_t(width)), x = int(i % std::size_t(width));
      for (int k = -window; k <= window; ++k) {
        const int ny = along_rows ? y : y + k, nx = along_rows ? x + k : x;
        if (ny < 0 || ny >= height || nx < 0 || nx >= width) continue;
        const std::size_t j = std::size_t(ny) * std::size_t(width) + std::size_t(nx);
        if (result->mask[j] != kDecodeValid) continue;
        MaskAfterTiles(result, j, kDecodeInterfered);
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
  static_assert((kDecodeUnreliable | kDecodeInconsistent | kDecodeInterfered) == 0x70, "failure bits are 4..6");
  auto failed = [](std::uint8_t m) { return std::uint8_t(((m >> 4) | (m >> 5) | (m >> 6)) & 1); };
  // Failed pixels of the three rows per column, then over three columns
  // (the pixel itself, being valid, adds nothing).
  sum[0] = 0;
  sum[width + 1] = 0;
  for (int x = 0; x < width; ++x) sum[x + 1] = std::uint8_t(failed(above[x]) + failed(row[x]) + failed(below[x]));
  for (int x = 0; x < width; ++x) {
    flag[x] = std::uint8_t((row[x] == kDecodeValid) & (std::uint8_t(sum[x] + sum[x + 1] + sum[x + 2]) >= limit));
  }
}

// SpaceCodeOptions::failed_neighbours: finds the pixels from the masks as
// the tiles left them, then masks them (so no pixel's verdict depends on
// another's).
void MaskAmongFailures(int failed_neighbours, SpaceCodeResult* result) {
  const int width = result->width, height = result->height;
  const std::uint8_t* mask = result->mask.data();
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
      MaskAfterTiles(result, i, kDecodeUnreliable);
    }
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

template <typename T>
void DecodeSpaceCodeInto(const T* stack, int width, int height, const PatternSequence& sequence, double full_scale,
                         const std::vector<ScanGeometry>& scan, const SpaceCodeOptions& options,
                         SpaceCodeResult* result_out, const std::string& instruction_set) {
  std::string why;
  if (!options.Check(&why)) throw InputError("space-code decode options: " + why);
  if (const std::string problem = sequence.Validate(); !problem.empty()) {
    throw InputError("space-code decode: sequence: " + problem);
  }
  if (scan.size() != sequence.axes.size()) throw InternalError("space-code decode: one scan geometry per axis needed");
  if (sequence.axes.size() > std::size_t(kMaxAxes)) throw InputError("space-code decode: more than two coded axes");
  if (width < 2 || height < 2) throw InputError("space-code decode: image smaller than 2 x 2");
  const InstructionSet* set = nullptr;
  for (const InstructionSet& candidate : InstructionSets()) {
    if (!candidate.runs_here()) continue;
    if (instruction_set.empty() || instruction_set == candidate.name) {
      set = &candidate;
      break;
    }
  }
  if (!set) throw InputError("space-code decode: instruction set \"" + instruction_set + "\" is not available here");
  const TileFunction<T> decode_tile = set->Get(static_cast<T*>(nullptr));

  const std::size_t n = std::size_t(width) * std::size_t(height);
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
  plan.coarse_ratio_256 =
      options.foreign_projectors ? std::int32_t(std::lround(options.interference_coarse_ratio * 256)) : 0;
  plan.step_factor = float(options.edge_min_step * 0.5);
  plan.halo = std::max(options.window_px, options.wide_window_px) + 1;
  plan.pad = plan.halo;
  plan.pitch = width + 2 * plan.pad;
  for (int a = 0; a < plan.num_axes; ++a) {
    KernelAxis& axis = plan.axes[a];
    axis.coding = sequence.axes[std::size_t(a)];
    axis.scan = scan[std::size_t(a)];
    if (axis.coding.code_bits > kMaxBits) throw InputError("space-code decode: more than 16 code bits on an axis");
    for (int bit = 0; bit < axis.coding.code_bits; ++bit) {
      axis.plain[bit] = sequence.FindCodeFrame(axis.coding.axis, bit, false);
      axis.inverse[bit] = sequence.FindCodeFrame(axis.coding.axis, bit, true);
    }
    axis.gray = sequence.frames[std::size_t(axis.plain[0])].role == FrameRole::kGrayCode;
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
  }

  SpaceCodeResult& result = *result_out;
  result.width = width;
  result.height = height;
  result.contrast.resize(n);
  result.mask.resize(n);
  result.coordinate.resize(std::size_t(plan.num_axes));
  result.residual_px.resize(std::size_t(plan.num_axes));
  KernelOutput out;
  for (int a = 0; a < plan.num_axes; ++a) {
    result.coordinate[std::size_t(a)].resize(n);
    result.residual_px[std::size_t(a)].resize(n);
    out.coordinate[a] = result.coordinate[std::size_t(a)].data();
    out.residual[a] = result.residual_px[std::size_t(a)].data();
  }
  out.contrast = result.contrast.data();
  out.mask = result.mask.data();

  const int tiles = (height + kTileRows - 1) / kTileRows;
  const int most_rows = std::min(height, kTileRows + 2 * plan.halo);
  const std::size_t padded = std::size_t(most_rows + 2 * plan.pad) * std::size_t(plan.pitch);
  const std::size_t out_pixels = std::size_t(kTileRows) * std::size_t(width);
  std::vector<std::array<std::int64_t, 7>> tile_counts(std::size_t(tiles), std::array<std::int64_t, 7>{});
  tbb::parallel_for(tbb::blocked_range<int>(0, tiles, 1), [&](const tbb::blocked_range<int>& tile_range) {
    // Each thread's buffers outlive the call (see ThreadBuffers::Prepare).
    static thread_local ThreadBuffers b;
    b.Prepare(plan.num_axes, padded, out_pixels, std::size_t(width));
    for (int tile = tile_range.begin(); tile != tile_range.end(); ++tile) {
      decode_tile(plan, options, stack, tile, b.scratch, out, tile_counts[std::size_t(tile)].data());
    }
  });
  for (int bit = 0; bit < 7; ++bit) result.reason_count[bit] = 0;
  for (const auto& counts : tile_counts) {
    for (int bit = 0; bit < 7; ++bit) result.reason_count[bit] += counts[std::size_t(bit)];
  }
  if (options.sub_stripe && options.foreign_projectors && options.interference_ratio > 0 &&
      options.interference_grow_ratio > 0) {
    GrowInterference(stack, plan, options, &result);
    SpreadInterferenceAlongScan(plan, options.window_px, &result);
  }
  if (options.sub_stripe && options.failed_neighbours > 0) MaskAmongFailures(options.failed_neighbours, &result);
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
  template SpaceCodeResult DecodeSpaceCode<T>(const T*, int, int, const PatternSequence&, double,                 \
                                              const std::vector<ScanGeometry>&, const SpaceCodeOptions&);         \
  template void DecodeSpaceCodeInto<T>(const T*, int, int, const PatternSequence&, double,                        \
                                       const std::vector<ScanGeometry>&, const SpaceCodeOptions&, SpaceCodeResult*, \
                                       const std::string&);
POLESCAN_INSTANTIATE_DECODE(std::uint8_t)
POLESCAN_INSTANTIATE_DECODE(std::uint16_t)
#undef POLESCAN_INSTANTIATE_DECODE

}  // namespace polescan
