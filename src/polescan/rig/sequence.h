// The pattern sequence of a rangefinder: what each frame of its pattern stack
// shows. It can describe every common space-encoding convention: Gray or plain
// binary code on one or two projector axes, most or least significant bit
// first, with or without inverse patterns, white and black frames anywhere,
// fewer bits than the projector's resolution needs, and other named patterns
// (phase shifts, ...). JSON form: format/rig.md, "sequence".
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "polescan/util/json.h"

namespace polescan {

enum class FrameRole { kWhite, kBlack, kGrayCode, kBinaryCode, kPhaseShift, kOther };
std::string ToString(FrameRole role);
bool FrameRoleFromString(const std::string& text, FrameRole* role);

enum class PatternAxis { kNone, kU, kV };
std::string ToString(PatternAxis axis);  // "", "u", "v"
bool PatternAxisFromString(const std::string& text, PatternAxis* axis);

struct FrameSpec {
  FrameRole role = FrameRole::kOther;
  PatternAxis axis = PatternAxis::kNone;  // code and phase frames: the projector axis the pattern varies along
  int bit = -1;           // code frames: the bit's weight is 2^bit in the stripe's code word; 0 = finest stripes
  bool inverse = false;   // code frames: the complement of the plain pattern
  double phase_rad = 0;   // phase frames: phase offset of the sinusoid, radians
  double period_px = 0;   // phase frames: period in projector pixels
  std::string name;       // optional label; required for role "other"
  bool operator==(const FrameSpec& o) const;
};

// How the stripes of one coded axis map to projector coordinates: stripe s
// (0 <= s < 2^code_bits) lights projector coordinates
// [offset_px + s * stripe_width_px, offset_px + (s + 1) * stripe_width_px).
struct AxisCoding {
  PatternAxis axis = PatternAxis::kV;
  int code_bits = 0;            // bits projected on this axis (1..16)
  double stripe_width_px = 1;   // projector pixels per finest stripe (> 0)
  double offset_px = 0;         // projector coordinate of the first edge of stripe 0
  bool operator==(const AxisCoding& o) const;
};

// The stripe index of a projector coordinate on an axis (pixel-centre convention).
long StripeOfCoordinate(const AxisCoding& axis, double coordinate);
// The projector coordinate of a stripe's centre.
double StripeCentre(const AxisCoding& axis, long stripe);

struct PatternSequence {
  std::vector<FrameSpec> frames;
  std::vector<AxisCoding> axes;

  int num_frames() const { return int(frames.size()); }
  // "" when the sequence can be decoded, else the first reason, naming the
  // frame ("frame 7: ..."). Rules: every axis has each bit 0..code_bits-1 exactly
  // once as a plain pattern and at most once as an inverse; a bit without an
  // inverse needs white and black frames for its threshold; code frames use a
  // listed axis; one code family (Gray or binary) per axis.
  std::string Validate() const;
  const AxisCoding* Axis(PatternAxis axis) const;
  // Index of the frame with this role/axis/bit/inverse, or -1.
  int FindCodeFrame(PatternAxis axis, int bit, bool inverse) const;
  int FindRole(FrameRole role) const;
  bool operator==(const PatternSequence& o) const { return frames == o.frames && axes == o.axes; }

  nlohmann::json ToJson() const;  // the explicit "frames" form
};

// Where the white and black frames go in a generated sequence.
enum class WhiteBlackPlacement { kFirst, kLast, kNone };

struct GrayCodeSequenceOptions {
  std::vector<AxisCoding> axes;  // in projection order (OpenCV: u then v)
  bool inverses = true;          // each plain pattern followed by its inverse
  WhiteBlackPlacement white_black = WhiteBlackPlacement::kLast;
  bool msb_first = true;         // coarsest stripes first
  bool gray = true;              // Gray code, else plain binary code
};
PatternSequence MakeGrayCodeSequence(const GrayCodeSequenceOptions& options);

// The order of OpenCV's structured_light::GrayCodePattern for a projector of
// width x height: ceil(log2(width)) column bits, then ceil(log2(height)) row bits,
// most significant first, each (pattern, inverse); then white, then black.
PatternSequence MakeOpenCvGrayCodeSequence(int projector_width, int projector_height);

// From JSON: either {"generator": "gray-code", ...} or {"axes": [...], "frames": [...]}.
// Errors name the file and field. The result is validated.
PatternSequence ParsePatternSequence(const JsonField& field);

}  // namespace polescan
