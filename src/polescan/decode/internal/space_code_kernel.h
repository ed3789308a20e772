// Internal to the decoder: what DecodeSpaceCode (space_code.cc) hands to its
// per-tile kernel, which is compiled once per instruction set
// (space_code_tile.inl) and chosen at run time by the CPU. Plain structs and
// raw pointers only: the kernel allocates nothing and owns no thread.
#pragma once

#include <cstddef>
#include <cstdint>

#include "polescan/decode/space_code.h"
#include "polescan/rig/sequence.h"

namespace polescan::space_code_detail {

constexpr int kMaxAxes = 2;
constexpr int kMaxBits = 16;
// Output rows per tile. 64 rather than 128: 3% faster on one thread and
// 5-10% on two (a thread's buffers 4.4 MB instead of 7.6 MB for rows of
// 1280 pixels and two axes, twice the tiles to share out); 32 is slower
// again (the halo rows' share). The bytes do not depend on it.
constexpr int kTileRows = 64;
constexpr int kBytePlanes = 13;  // row planes of the 8-bit sweep (TileScratch::row_bytes)

// One coded axis, prepared: where its frames are and how its stripes map.
struct KernelAxis {
  AxisCoding coding;
  ScanGeometry scan;
  bool gray = true;
  int plain[kMaxBits] = {}, inverse[kMaxBits] = {};  // frame per bit (inverse -1 when absent)
  long possible_stripes = 0;                 // stripes whose first pixel is inside the projector
  std::int32_t coarse_bits = 0;              // the bits the interference test looks at
  std::int32_t reference_bits = 0;           // the medium ones, whose largest swing is its reference
  bool all_inverses = false;                 // every bit has an inverse (d = p - q), else d = p - (white + black) / 2
  // Noise of this axis's d at a pixel of level L (white + black, in
  // samples): variance noise_c0 + noise_c1 L, samples^2 (space_code.h, NoiseModel).
  float noise_c0 = 0, noise_c1 = 0;
};

struct KernelPlan {
  int width = 0, height = 0;
  int white = -1, black = -1;
  bool has_white_black = false;
  int num_axes = 0;
  double full_scale = 0;
  int min_contrast = 0;                // in samples
  float inverse_full_scale = 0;
  std::int32_t confidence_256 = 0;     // bit_confidence x 256
  std::int32_t ratio_256 = 0;          // interference_ratio x 256
  std::int32_t coarse_ratio_256 = 0;   // interference_coarse_ratio x coarse_swing x 256
  double coarse_swing = 1;             // how far the coarsest bits swing against white - black in this view
  float step_factor = 0;               // edge_min_step / 2
  // Fallbacks (SpaceCodeOptions::fallback and what follows it).
  bool fallback = false;
  int fallback_window = 0;             // fallback_window_px
  float weak_k2 = 0;                   // weak_edge_sigmas^2
  float certain_k2 = 0;                // certain_bit_sigmas^2
  int max_block_bits = 0;
  double systematic_fraction = 0;
  int stripe_average = 0;              // stripe_average_px
  bool reject_saturated = true;
  float noise_fit_max_chi2 = 0;
  float noise_fit_floor_var = 0;       // noise_fit_floor_px^2
  float noise_fit_max_sigma = 0;       // noise_fit_max_sigma_stripes (stripes)
  float interference_sigmas = 0;       // interference_noise_sigmas
  double noise_a = 0, noise_g = 0;     // the stack's NoiseModel (read_dn2, gain_dn)
  int halo = 0, pad = 0, pitch = 0;    // tile rows added either side; buffer padding; buffer row pitch
  KernelAxis axes[kMaxAxes];
};

// One thread's buffers, each sized for the largest tile ((kTileRows + 2 halo
// + 2 pad) x pitch, or kTileRows x width for the per-axis masks, or width
// for the row scratch).
struct TileScratch {
  std::uint16_t* code[kMaxAxes] = {};       // code word (at most 16 bits)
  std::uint16_t* confident[kMaxAxes] = {};  // bits trusted on their own
  std::uint16_t* strong[kMaxAxes] = {};     // bits at full swing (interference test)
  // The edge between a pixel and the next along the scan line: its position
  // t in [0, 1] for an edge the fits use; -2 - t (in [-3, -2]) for a weak
  // edge (a sign change certain from the noise but a step short of
  // edge_min_step, which only the noise fit uses); -1: none.
  float* edge_t[kMaxAxes] = {};
  float* edge_c[kMaxAxes] = {};            // its projector coordinate
  std::uint16_t* edge_bit[kMaxAxes] = {};  // the coarsest bit changing towards the next pixel (pass 1 to pass 2)
  std::uint8_t* axis_mask[kMaxAxes] = {};  // per output row of the tile (unpadded)
  float* edge_var[kMaxAxes] = {};          // the edge position's noise variance, camera px^2 (where an edge)
  std::uint8_t* axis_estimate[kMaxAxes] = {};  // per output row of the tile: RangeEstimate
  std::uint8_t* axis_reason[kMaxAxes] = {};    // per output row of the tile: RangeReason
  std::int32_t* contrast = nullptr;        // white - black in samples
  std::int32_t* level = nullptr;           // white + black in samples (the noise model's level)
  std::uint8_t* mask = nullptr;            // pixel-level reasons
  std::int32_t *row_threshold = nullptr, *row_strong = nullptr, *row_coarse = nullptr, *row_d0 = nullptr,
               *row_d1 = nullptr;
  // The same rows for the 16-bit lanes of 8-bit stacks.
  std::int16_t *row_threshold16 = nullptr, *row_strong16 = nullptr, *row_coarse16 = nullptr, *row_d016 = nullptr,
               *row_d116 = nullptr;
  float* row_reference = nullptr;
  // The line fit's results per pixel of a row (its first two loops to its integer one).
  float *row_alpha = nullptr, *row_mean_square = nullptr;
  std::int32_t* row_fit_flags = nullptr;
  std::uint8_t* row_bytes = nullptr;  // kBytePlanes rows: pass 1's 8-bit planes and bounds
};

// The whole image's outputs (SpaceCodeResult's arrays).
struct KernelOutput {
  float* coordinate[kMaxAxes] = {};
  float* residual[kMaxAxes] = {};
  float* contrast = nullptr;
  std::uint8_t* mask = nullptr;
  std::uint8_t* estimate = nullptr;  // RangeEstimate
  std::uint8_t* reason = nullptr;    // RangeReason
  std::uint8_t* axis_estimate[kMaxAxes] = {};  // each axis's own RangeEstimate (kNone where it failed)
};

// Decodes output rows [tile x kTileRows, +kTileRows) into `out` and adds the
// pixels per mask reason to counts[0..6].
#define POLESCAN_DECLARE_DECODE_TILE(isa)                                                                        \
  namespace isa {                                                                                                \
  template <typename T>                                                                                          \
  void DecodeTile(const KernelPlan& plan, const SpaceCodeOptions& options, const T* stack, int tile,             \
                  const TileScratch& scratch, const KernelOutput& out, std::int64_t* counts);                    \
  }
POLESCAN_DECLARE_DECODE_TILE(generic)
POLESCAN_DECLARE_DECODE_TILE(avx2)
POLESCAN_DECLARE_DECODE_TILE(avx512)
#undef POLESCAN_DECLARE_DECODE_TILE

}  // namespace polescan::space_code_detail
