#include "polescan/decode/space_code.h"

#include <algorithm>
#include <array>
#include <cmath>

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
  std::vector<float> edge_t[kMaxAxes], edge_c[kMaxAxes], coordinate[kMaxAxes], residual[kMaxAxes];
  std::vector<std::uint16_t> edge_bit[kMaxAxes];
  std::vector<std::uint8_t> axis_mask[kMaxAxes];
  std::vector<std::int32_t> contrast;
  std::vector<std::uint8_t> mask;
  std::vector<std::int32_t> row_threshold, row_strong, row_d0, row_d1;
  std::vector<std::int16_t> row_threshold16, row_strong16, row_d016, row_d116;
  std::vector<float> row_reference;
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
      scratch.coordinate[a] = grow(coordinate[a], out_pixels);
      scratch.residual[a] = grow(residual[a], out_pixels);
      scratch.axis_mask[a] = grow(axis_mask[a], out_pixels);
    }
    scratch.contrast = grow(contrast, padded);
    scratch.mask = grow(mask, padded);
    scratch.row_threshold = grow(row_threshold, row);
    scratch.row_strong = grow(row_strong, row);
    scratch.row_d0 = grow(row_d0, row);
    scratch.row_d1 = grow(row_d1, row);
    scratch.row_threshold16 = grow(row_threshold16, row);
    scratch.row_strong16 = grow(row_strong16, row);
    scratch.row_d016 = grow(row_d016, row);
    scratch.row_d116 = grow(row_d116, row);
    scratch.row_reference = grow(row_reference, row);
  }
};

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
    // exceed twice its margin.
    axis.coarse_bits = 0;
    for (int bit = 0; options.interference_ratio > 0 && bit < axis.coding.code_bits; ++bit) {
      const double run = double(2L << bit);
      if (run > 2 * options.interference_margin_stripes && run <= options.interference_max_run_stripes) {
        axis.coarse_bits |= 1 << bit;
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
