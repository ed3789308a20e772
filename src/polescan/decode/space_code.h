// Space-code decoding with sub-stripe precision.
//
// A plain decoder (sub_stripe = false below, the way OpenCV's, SLStudio's and
// 3DUNDERWORLD's decoders work) gives each pixel the centre of its stripe,
// so its error is the stripe's width; worse, where the finest stripes are
// narrower than the camera resolves, their bit is blurred into a coin toss.
// This decoder keeps the plain decode as a coarse guess and a last resort,
// and measures the projector coordinate from the edges of the patterns:
//
//   1. Per pixel and bit: d = pattern - inverse (or pattern - the white/black
//      midpoint without inverses). Its sign is the bit; |d| against the
//      white - black contrast says how far the bit can be trusted.
//   2. Along the image direction in which the projector coordinate changes
//      (the scan direction, from the rig's geometry), d of bit b changes sign
//      exactly where bit b of the Gray code flips: at a stripe boundary whose
//      projector coordinate is known from the bits coarser than b (they are
//      constant across that boundary and far from their own edges, hence
//      reliable). The zero crossing is located at sub-pixel by interpolating
//      d between the two pixels. Pattern and inverse are scaled alike by the
//      surface's albedo and blurred alike by the optics, the laser's width and
//      subsurface scattering, so the crossing stays where the boundary is.
//   3. Per pixel, the edges within a few pixels along the scan line (on both
//      sides) give the projector coordinate as a function of position by a
//      least-squares line; its value at the pixel is the decoded coordinate,
//      its RMS residual the quality. The result must agree with every bit the
//      pixel itself decodes with confidence, and run in the direction the
//      geometry allows (the ordering constraint along epipolar lines).
//   4. Where these fits fail, a pixel falls back to the best estimate it has
//      (SpaceCodeOptions::fallback): a fit of the weak edges too, weighted by
//      their noise, or the whole-stripe code of the bits whose sign is
//      certain; the result says which (estimate) and why (reason).
//
// Works on any sequence the rig format describes (Gray or binary code, one
// or two axes, with or without inverses) and on 8- or 16-bit stacks. Pure
// function of its inputs: the same bytes at any thread count and with any of
// the instruction sets its kernel is compiled for (chosen by the CPU).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "polescan/bundle/range_mask.h"
#include "polescan/geometry/camera_model.h"
#include "polescan/geometry/rigid3.h"
#include "polescan/rig/sequence.h"

namespace polescan {

struct SpaceCodeOptions {
  // Minimum white - black contrast as a fraction of full scale (0.03: 8 DN at
  // 8 bits). Below it a pixel is kRangeLowContrast. Without white and black
  // frames the contrast is the largest |pattern - inverse| of the pixel.
  double min_contrast = 0.03;
  // A pixel whose white sample is at full scale is kRangeSaturated.
  bool reject_saturated = true;
  // A bit is trusted on its own when |d| >= bit_confidence x contrast. Used to
  // check the measured coordinate against the pixel's own bits.
  double bit_confidence = 0.35;
  // A sign change of d is a pattern edge only when |d| steps by at least
  // edge_min_step x contrast across it (rejects noise in bits blurred flat).
  double edge_min_step = 0.15;
  // Half length, camera pixels (1..8), of the window along the scan line whose
  // edges fit the pixel's coordinate.
  int window_px = 3;
  // Pixels with too few edges within window_px (blurred fine bits, stripes
  // dense in the image) are fitted again with this wider window (0: never).
  int wide_window_px = 5;
  // Largest RMS residual of the fit, in finest stripes.
  double max_residual_stripes = 0.3;
  // Largest disagreement between the measured coordinate and the plain
  // decode, in finest stripes (the plain decode may miss the finest bits).
  double max_coarse_disagreement_stripes = 2.5;
  // Foreign light (another projector lighting the point in the same time
  // slot): one projector swings every coarse bit equally far from the bit's
  // edges; a second one adds to some bits' swings and cancels others'. The
  // test looks at the coarse bits (runs above twice
  // interference_margin_stripes), each at least interference_margin_stripes
  // from its own edges; a bit that swings short marks the pixel
  // kRangeInterfered. interference_ratio = 0 disables it.
  // - The medium bits (runs at most interference_reference_max_run_stripes)
  //   must swing at least interference_ratio x the largest medium swing of
  //   the pixel. (Their largest swing, not white - black: the white frame
  //   also holds the scene's global light, half of which pattern and
  //   inverse each get.)
  // - The coarsest bits must swing at least interference_coarse_ratio x
  //   white - black (or, without white and black frames, the largest swing).
  //   They light half the scene at once, and the light they scatter about it
  //   adds to or takes from their swings (on real captures they swing up to
  //   1.3x the medium bits under one projector), hence the separate, looser
  //   bound, scaled by how far the view's coarsest bits swing under their
  //   own light (the lens's glare takes a share of every pattern's
  //   contrast): below 0.5, a second projector lights the point with at
  //   least a third of the own projector's light ((A - B) / (A + B) <
  //   0.5). With the glare of the simulator's matched optics, 0.7 (a sixth)
  //   masked 1.1-1.2% of the own-lit surface of the paper's rig's subjects
  //   that the whole-stripe decode gets right, 0.6 (a quarter) 0.8-1.1%,
  //   0.5 0.7-0.9%; the fits on surface a slot-mate lights too stay within
  //   3% off by 5 mm.
  // - Foreign light fades out over some pixels, and where it is weak the
  //   bounds above miss it while it still shifts the pattern edges. So from
  //   every pixel marked kRangeInterfered the mark spreads to valid
  //   8-neighbours, and on from them, whose bits swing short of the same
  //   bounds with interference_grow_ratio in place of both ratios (the
  //   hysteresis of an edge detector). Seeds are also the pixels masked for
  //   another reason of the fit that the test, at their plain decode, finds
  //   interfered. Then every valid pixel with an interfered one within
  //   window_px along a scan line is marked too: its fit used that pixel's
  //   edges. 0: no spreading.
  // - The coarsest bits' bound and the spreading apply only when
  //   foreign_projectors is true: another rangefinder's projector fires in
  //   the same time slot (polescan-decode sets it per view from the
  //   bundle's slots; off by default here). Without one there is no foreign
  //   light to find, and on real captures under one projector the swings
  //   spread too widely for them (kamino410: 20-40% of the board's pixels
  //   have a coarse bit below 0.8 of the largest swing); the medium bits'
  //   test stays, as a check of the pixel's swings.
  double interference_ratio = 0.7;
  double interference_margin_stripes = 6;
  double interference_reference_max_run_stripes = 64;
  double interference_coarse_ratio = 0.5;
  double interference_grow_ratio = 0.8;
  bool foreign_projectors = false;
  // A pixel that passes every test but at least failed_neighbours of whose 8
  // neighbours failed the fit's own tests (unreliable, inconsistent,
  // interfered) is kRangeUnreliableBit too: its edges are those its neighbours
  // could not use, as where foreign light fades out or a surface turns away
  // from the projector. 0 disables; 1..8.
  int failed_neighbours = 4;
  // The noise of every sample is estimated from the stack itself (NoiseModel
  // below); the tests that follow use it. A swing falls short of an
  // interference bound (the first ones and the spreading's) only by more
  // than interference_noise_sigmas of its noise: a dark pixel's swings
  // scatter by their noise, not by foreign light (on the kamino410 captures
  // the medium bits' test without this margin masks 3-10% of the board, its
  // darkest squares; on the paper's rig with a real camera's noise the
  // spreading without it runs over a quarter of the body). 0: no margin.
  double interference_noise_sigmas = 3;
  // Fallbacks: a pixel whose sub-stripe fits fail (too few edges, or their
  // tests) keeps the best estimate it does have (RangeEstimate), and says
  // which; only pixels no estimate supports are masked.
  // 1. The noise fit: the edges within fallback_window_px (window_px..8)
  //    along the scan line, weak ones too (a sign change whose step is at
  //    least weak_edge_sigmas noise sigmas but short of edge_min_step), each
  //    weighted by its position's noise variance plus noise_fit_floor_px^2;
  //    accepted when edges lie on both sides, the line runs the geometry's
  //    way, its chi^2 per degree of freedom is at most noise_fit_max_chi2
  //    (after dropping up to 3 worst edges), its coordinate's predicted
  //    sigma is at most noise_fit_max_sigma_stripes and it agrees with the
  //    pixel's certain and confident bits.
  // 2. The code: each bit's d summed over the pixel and its neighbours
  //    within stripe_average_px along the stripes (across the scan
  //    direction, where the code changes least; those with enough contrast
  //    whose own plain stripe is within 2^(max_block_bits + 2) stripes),
  //    a bit uncertain when the sum is below certain_bit_sigmas of its
  //    error: its noise and a systematic part that does not average down
  //    (systematic_fraction of the contrast per pixel, plus half a sample
  //    for a threshold halfway between white and black; else a pixel half
  //    on either side of a binary code's boundary, where several bits flip
  //    at once, reads a code far from both);
  //    with the k finest bits uncertain (k <= max_block_bits) the centre of
  //    the block of 2^k stripes the others give (k = 0: the stripe's
  //    centre), else the pixel is masked (weak bits). On the kamino410
  //    captures' dark squares the sum over 11 pixels halves the plain
  //    code's median error. A pixel demoted by failed_neighbours falls back
  //    to it too.
  // fallback = false: such pixels are masked (unreliable, inconsistent).
  bool fallback = true;
  int fallback_window_px = 6;
  double weak_edge_sigmas = 3;
  double noise_fit_floor_px = 0.1;
  double noise_fit_max_chi2 = 4;
  double noise_fit_max_sigma_stripes = 0.5;
  double certain_bit_sigmas = 1;
  double systematic_fraction = 0.02;
  int max_block_bits = 2;
  int stripe_average_px = 5;
  // false: whole-stripe decode only (stripe centres), for comparison.
  bool sub_stripe = true;
  bool Check(std::string* why) const;
};

// How the projector coordinate of one coded axis runs across the camera image.
struct ScanGeometry {
  bool along_rows = true;  // true: it changes along image rows (scan in x); false: along columns (scan in y)
  int sign = 1;            // +1: it grows with x (or y); -1: it falls
  int projector_size = 0;  // projector pixels along the axis (codes of stripes beyond it are impossible); 0: no limit
};

// From the rig's geometry: the scan direction and sign of `axis` for a
// fronto-parallel surface at `distance_mm` in front of the camera, and the
// projector's extent along the axis.
ScanGeometry ScanGeometryFor(const CameraModel& camera, const CameraModel& projector,
                             const Rigid3d& camera_from_projector, PatternAxis axis, double distance_mm = 1000);

// The noise of one sample at level L (samples): variance read_dn2 + gain_dn L,
// in samples^2 (read noise and quantisation, and shot noise). Estimated from
// the stack: the second difference, along the stripes, of each coded bit's
// pattern - inverse (or pattern - white, pattern - black where the pixel is
// lit or dark), where three pixels in a row swing fully the same way; the
// stripes and the surface's albedo cancel, the sensor's noise stays.
struct NoiseModel {
  double read_dn2 = 0;   // >= 1/12 (quantisation)
  double gain_dn = 0;    // >= 0
  std::int64_t samples = 0;  // second differences it was fitted to (0: the floor alone)
  double Sigma(double level) const;
};
template <typename T>
NoiseModel EstimateNoise(const T* stack, int width, int height, const PatternSequence& sequence,
                         const std::vector<ScanGeometry>& scan, double full_scale);

struct SpaceCodeResult {
  int width = 0, height = 0;
  // Per coded axis (the sequence's order), per pixel [row][column]: projector
  // coordinate (pixel-centre convention), NaN where the pixel is not valid.
  std::vector<std::vector<float>> coordinate;
  // Per axis, per pixel: RMS residual of the sub-stripe fit, projector pixels; NaN where none.
  std::vector<std::vector<float>> residual_px;
  std::vector<float> contrast;      // white - black (or the largest |d|), fraction of full scale
  std::vector<std::uint8_t> mask;   // RangeMask bits
  std::vector<std::uint8_t> estimate;  // RangeEstimate per pixel (kNone where not valid)
  // Per axis, per pixel: that axis's own estimate (kNone where not valid).
  std::vector<std::vector<std::uint8_t>> axis_estimate;
  std::vector<std::uint8_t> reason;    // RangeReason per pixel
  NoiseModel noise;                 // the stack's, as the tests used it
  std::int64_t valid_pixels = 0;
  // Pixels per mask reason (index = bit position 0..6).
  std::int64_t reason_count[7] = {0, 0, 0, 0, 0, 0, 0};
};

// `stack` holds frames x height x width samples in the sequence's frame order
// (T = uint8_t or uint16_t); `full_scale` is the largest sample value;
// `scan` gives one ScanGeometry per coded axis (sequence order).
template <typename T>
SpaceCodeResult DecodeSpaceCode(const T* stack, int width, int height, const PatternSequence& sequence,
                                double full_scale, const std::vector<ScanGeometry>& scan,
                                const SpaceCodeOptions& options = {});

// The same into `result`, reusing the memory of its arrays (a caller decoding
// view after view saves the allocation and first touch of every output).
// `instruction_set`: one of DecodeInstructionSets(), or empty for the best.
template <typename T>
void DecodeSpaceCodeInto(const T* stack, int width, int height, const PatternSequence& sequence, double full_scale,
                         const std::vector<ScanGeometry>& scan, const SpaceCodeOptions& options,
                         SpaceCodeResult* result, const std::string& instruction_set = "");

// The instruction sets this build has decoding kernels for and this CPU
// runs, best first: "avx512" (x86-64-v4), "avx2" (x86-64-v3), "generic".
// DecodeSpaceCode uses the first; every one gives the same bytes.
std::vector<std::string> DecodeInstructionSets();

}  // namespace polescan
