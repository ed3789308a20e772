// polescan-decode as a library call: a capture bundle in, a range bundle out.
// Per rangefinder: the pattern stack is decoded (space_code.h) into projector
// coordinates and triangulated in the camera frame: the camera ray against
// the projector's light plane (one coded axis) or against the projector ray
// (two axes), with the capture's intrinsics, distortion and camera_from_projector.
//
//   DecodeOptions options;
//   DecodeSummary summary;
//   RangeBundle range = DecodeCapture("captures/S001.h5", options, &summary);
//   WriteRangeBundle("work/S001/range.h5", range);
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "polescan/bundle/range_bundle.h"
#include "polescan/decode/space_code.h"

namespace polescan {

struct DecodeOptions {
  SpaceCodeOptions space_code;
  // Distance, mm, of the fronto-parallel surface from which each axis's scan
  // direction and sign are taken (any distance in the working volume gives
  // the same answer for a rangefinder whose baseline is not along its axis).
  double scan_distance_mm = 1000;
  // Points nearer or farther than these along the camera's axis are rejected
  // as inconsistent (no rangefinder measures there), mm.
  double min_depth_mm = 100;
  double max_depth_mm = 20000;
  // Two coded axes: the largest gap, mm, between the camera ray and the
  // projector ray of the decoded projector pixel (their disagreement).
  double max_ray_gap_mm = 5;
  // Foreign codes (experimental, off by default): a rangefinder in the
  // shadow of its own projector but lit by another projector of its time
  // slot decodes that projector's code as its own, a consistent code, and a
  // point in the wrong place. With a tolerance > 0 (mm), each point's code is
  // also read as each slot-mate's (its light plane at the rig's nominal
  // poses, against the same camera ray); the point is masked as interfered
  // when that reading lands on surface the slot-mate's camera measured while
  // the own reading lands on surface no other camera measured. One coded axis
  // only (laser slit scanners). Measured (docs/decode.md): on the paper's rig
  // it masks 34 points, 32 of them such foreign codes (no good point); on quad1280 39,071,
  // nearly all good points seen by no other view; hence off.
  double foreign_code_tolerance_mm = 0;
  // Floating fragments: a depth-connected piece of a range image smaller
  // than this many pixels is masked as inconsistent when the other surface
  // around it (valid pixels within 3 px, not at its own depth) lies at least
  // floating_jump_mm behind it (two thirds of those pixels and at least 8),
  // or, with hardly any other surface around it, when its median depth is
  // that much nearer than the view's 5th percentile. That is what a slot-mate's light decoded in
  // the own projector's shadow looks like: a patch of consistent codes
  // floating in front of the body. 0: off.
  int floating_fragment_max_px = 1500;
  double floating_jump_mm = 150;
  bool Check(std::string* why) const;
};

struct RangefinderDecodeSummary {
  std::string id;
  std::int64_t pixels = 0;
  RangeMaskCounts counts;
  RangeReasonTable reasons;  // per reason, estimate and region of the image
  NoiseModel noise;          // the stack's noise as the decoder estimated it
  double read_s = 0, decode_s = 0, triangulate_s = 0;
  std::int64_t foreign_codes = 0;  // points masked as a slot-mate's code
  std::int64_t floating = 0;       // points masked as floating fragments
  std::int64_t decoded = 0;              // pixels with a decoded projector coordinate
  std::int64_t not_triangulated = 0;     // of them, rejected by triangulation
  double median_ray_gap_mm = 0;          // two axes: over the decoded pixels
};

struct DecodeSummary {
  std::vector<RangefinderDecodeSummary> rangefinders;
  double total_s = 0;
  double foreign_code_s = 0;
  std::int64_t valid_points = 0;
  RangeReasonTable reasons;  // every rangefinder's together
  // Rangefinders with no valid pixel at all (an all-dark stack, a lens cap).
  std::vector<std::string> empty_rangefinders;
  // Rangefinders where most decoded pixels do not triangulate: the
  // calibration (intrinsics, camera_from_projector) does not fit the codes.
  std::vector<std::string> calibration_mismatch;
};

// Decodes every rangefinder of the capture at `capture_path` (read-only).
// Throws InputError naming the file and dataset for a bad capture.
RangeBundle DecodeCapture(const std::string& capture_path, const DecodeOptions& options, DecodeSummary* summary);

// One rangefinder: a decoded stack triangulated into `image` (whose models
// and sizes are set): xyz_mm, projector_px, contrast, residual_px and mask.
// Fills *summary's decoded, not_triangulated and median_ray_gap_mm when given.
void TriangulateRangeImage(const SpaceCodeResult& decoded, const DecodeOptions& options, RangeImage* image,
                           RangefinderDecodeSummary* summary = nullptr);

// Masks (kRangeInterfered) the points whose code reads, as a slot-mate's, a
// point that slot-mate's camera measured (DecodeOptions::foreign_code_tolerance_mm);
// returns how many per rangefinder.
std::vector<std::int64_t> MaskForeignCodes(RangeBundle* range, double tolerance_mm);

// Masks (kRangeInconsistent) floating fragments of one range image
// (DecodeOptions::floating_fragment_max_px); returns how many points.
std::int64_t MaskFloatingFragments(RangeImage* image, int max_px, double jump_mm);

}  // namespace polescan
