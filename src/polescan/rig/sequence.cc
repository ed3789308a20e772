#include "polescan/rig/sequence.h"

#include <cmath>
#include <set>

#include "polescan/util/error.h"

namespace polescan {

std::string ToString(FrameRole role) {
  switch (role) {
    case FrameRole::kWhite: return "white";
    case FrameRole::kBlack: return "black";
    case FrameRole::kGrayCode: return "gray_code";
    case FrameRole::kBinaryCode: return "binary_code";
    case FrameRole::kPhaseShift: return "phase_shift";
    case FrameRole::kOther: return "other";
  }
  return "?";
}

bool FrameRoleFromString(const std::string& text, FrameRole* role) {
  for (FrameRole r : {FrameRole::kWhite, FrameRole::kBlack, FrameRole::kGrayCode, FrameRole::kBinaryCode,
                      FrameRole::kPhaseShift, FrameRole::kOther}) {
    if (text == ToString(r)) {
      *role = r;
      return true;
    }
  }
  return false;
}

std::string ToString(PatternAxis axis) {
  switch (axis) {
    case PatternAxis::kNone: return "";
    case PatternAxis::kU: return "u";
    case PatternAxis::kV: return "v";
  }
  return "?";
}

bool PatternAxisFromString(const std::string& text, PatternAxis* axis) {
  if (text.empty()) *axis = PatternAxis::kNone;
  else if (text == "u") *axis = PatternAxis::kU;
  else if (text == "v") *axis = PatternAxis::kV;
  else return false;
  return true;
}

bool FrameSpec::operator==(const FrameSpec& o) const {
  return role == o.role && axis == o.axis && bit == o.bit && inverse == o.inverse && phase_rad == o.phase_rad &&
         period_px == o.period_px && name == o.name;
}

bool AxisCoding::operator==(const AxisCoding& o) const {
  return axis == o.axis && code_bits == o.code_bits && stripe_width_px == o.stripe_width_px &&
         offset_px == o.offset_px;
}

namespace {
bool IsCode(FrameRole role) { return role == FrameRole::kGrayCode || role == FrameRole::kBinaryCode; }
}  // namespace

const AxisCoding* PatternSequence::Axis(PatternAxis axis) const {
  for (const AxisCoding& a : axes) {
    if (a.axis == axis) return &a;
  }
  return nullptr;
}

int PatternSequence::FindCodeFrame(PatternAxis axis, int bit, bool inverse) const {
  for (int i = 0; i < num_frames(); ++i) {
    const FrameSpec& f = frames[i];
    if (IsCode(f.role) && f.axis == axis && f.bit == bit && f.inverse == inverse) return i;
  }
  return -1;
}

int PatternSequence::FindRole(FrameRole role) const {
  for (int i = 0; i < num_frames(); ++i) {
    if (frames[i].role == role) return i;
  }
  return -1;
}

std::string PatternSequence::Validate() const {
  if (frames.empty()) return "the sequence has no frames";
  if (axes.empty()) return "the sequence codes no axis";
  std::set<PatternAxis> seen_axes;
  for (const AxisCoding& a : axes) {
    const std::string name = "axis " + ToString(a.axis);
    if (a.axis == PatternAxis::kNone) return "an axis must be \"u\" or \"v\"";
    if (!seen_axes.insert(a.axis).second) return name + " is listed twice";
    if (a.code_bits < 1 || a.code_bits > 16) return name + ": code_bits must be in 1..16";
    if (!(std::isfinite(a.stripe_width_px) && a.stripe_width_px > 0)) return name + ": stripe_width_px must be > 0";
    if (!std::isfinite(a.offset_px)) return name + ": offset_px must be finite";
  }
  const bool has_white = FindRole(FrameRole::kWhite) >= 0, has_black = FindRole(FrameRole::kBlack) >= 0;
  for (int i = 0; i < num_frames(); ++i) {
    const FrameSpec& f = frames[i];
    const std::string where = "frame " + std::to_string(i);
    if (IsCode(f.role)) {
      const AxisCoding* a = Axis(f.axis);
      if (!a) return where + ": code pattern on axis \"" + ToString(f.axis) + "\", which the sequence does not code";
      if (f.bit < 0 || f.bit >= a->code_bits) {
        return where + ": bit " + std::to_string(f.bit) + " outside 0.." + std::to_string(a->code_bits - 1);
      }
      if (FindCodeFrame(f.axis, f.bit, f.inverse) != i) {
        return where + ": axis " + ToString(f.axis) + " bit " + std::to_string(f.bit) +
               (f.inverse ? " inverse" : " plain") + " appears more than once";
      }
    } else if (f.role == FrameRole::kPhaseShift) {
      if (f.axis == PatternAxis::kNone) return where + ": a phase-shift frame needs an axis";
      if (!(std::isfinite(f.period_px) && f.period_px > 0)) return where + ": period_px must be > 0";
      if (!std::isfinite(f.phase_rad)) return where + ": phase_rad must be finite";
    } else if (f.role == FrameRole::kOther && f.name.empty()) {
      return where + ": an \"other\" frame needs a name";
    }
  }
  for (const AxisCoding& a : axes) {
    FrameRole family = FrameRole::kOther;
    for (int bit = 0; bit < a.code_bits; ++bit) {
      const int plain = FindCodeFrame(a.axis, bit, false);
      if (plain < 0) return "axis " + ToString(a.axis) + ": bit " + std::to_string(bit) + " has no plain pattern";
      if (family != FrameRole::kOther && frames[plain].role != family) {
        return "axis " + ToString(a.axis) + ": mixes Gray and binary code";
      }
      family = frames[plain].role;
      const int inverse = FindCodeFrame(a.axis, bit, true);
      if (inverse >= 0 && frames[inverse].role != family) return "axis " + ToString(a.axis) + ": mixes Gray and binary code";
      if (inverse < 0 && !(has_white && has_black)) {
        return "axis " + ToString(a.axis) + ": bit " + std::to_string(bit) +
               " has no inverse, so the sequence needs white and black frames";
      }
    }
  }
  return "";
}

nlohmann::json PatternSequence::ToJson() const {
  nlohmann::json axes_json = nlohmann::json::array();
  for (const AxisCoding& a : axes) {
    axes_json.push_back({{"axis", ToString(a.axis)}, {"code_bits", a.code_bits},
                         {"stripe_width_px", a.stripe_width_px}, {"offset_px", a.offset_px}});
  }
  nlohmann::json frames_json = nlohmann::json::array();
  for (const FrameSpec& f : frames) {
    nlohmann::json j = {{"role", ToString(f.role)}};
    if (f.axis != PatternAxis::kNone) j["axis"] = ToString(f.axis);
    if (IsCode(f.role)) {
      j["bit"] = f.bit;
      j["inverse"] = f.inverse;
    }
    if (f.role == FrameRole::kPhaseShift) {
      j["phase_rad"] = f.phase_rad;
      j["period_px"] = f.period_px;
    }
    if (!f.name.empty()) j["name"] = f.name;
    frames_json.push_back(j);
  }
  return {{"axes", axes_json}, {"frames", frames_json}};
}

PatternSequence MakeGrayCodeSequence(const GrayCodeSequenceOptions& options) {
  PatternSequence s;
  s.axes = options.axes;
  auto add_white_black = [&] {
    s.frames.push_back({FrameRole::kWhite, PatternAxis::kNone, -1, false, 0, 0, ""});
    s.frames.push_back({FrameRole::kBlack, PatternAxis::kNone, -1, false, 0, 0, ""});
  };
  if (options.white_black == WhiteBlackPlacement::kFirst) add_white_black();
  const FrameRole role = options.gray ? FrameRole::kGrayCode : FrameRole::kBinaryCode;
  for (const AxisCoding& a : options.axes) {
    for (int k = 0; k < a.code_bits; ++k) {
      const int bit = options.msb_first ? a.code_bits - 1 - k : k;
      s.frames.push_back({role, a.axis, bit, false, 0, 0, ""});
      if (options.inverses) s.frames.push_back({role, a.axis, bit, true, 0, 0, ""});
    }
  }
  if (options.white_black == WhiteBlackPlacement::kLast) add_white_black();
  return s;
}

PatternSequence MakeOpenCvGrayCodeSequence(int projector_width, int projector_height) {
  auto bits_for = [](int size) {
    int bits = 0;
    while ((1 << bits) < size) ++bits;
    return std::max(bits, 1);
  };
  GrayCodeSequenceOptions options;
  options.axes = {{PatternAxis::kU, bits_for(projector_width), 1.0, 0.0},
                  {PatternAxis::kV, bits_for(projector_height), 1.0, 0.0}};
  options.inverses = true;
  options.white_black = WhiteBlackPlacement::kLast;
  options.msb_first = true;
  options.gray = true;
  return MakeGrayCodeSequence(options);
}

namespace {

// An axis whose frames lack its finest bits (0 .. m-1, every coarser one
// there): the same stripes as a code of code_bits - m bits on stripes 2^m
// times as wide, exactly, for Gray code (the Gray word of stripe s without
// its m lowest bits is the Gray word of s >> m) as for binary code. The
// frames' bits are renumbered.
void DropMissingFinestBits(PatternSequence* s) {
  for (AxisCoding& axis : s->axes) {
    int finest = axis.code_bits;
    for (const FrameSpec& f : s->frames) {
      if (IsCode(f.role) && f.axis == axis.axis && f.bit >= 0) finest = std::min(finest, f.bit);
    }
    if (finest == 0 || finest >= axis.code_bits) continue;
    axis.code_bits -= finest;
    axis.stripe_width_px *= double(1 << finest);
    for (FrameSpec& f : s->frames) {
      if (IsCode(f.role) && f.axis == axis.axis) f.bit -= finest;
    }
  }
}

AxisCoding ParseAxisCoding(const JsonField& field) {
  field.RejectUnknownKeys({"axis", "code_bits", "stripe_width_px", "offset_px"});
  AxisCoding a;
  PatternAxisFromString(field["axis"].OneOf({"u", "v"}), &a.axis);
  a.code_bits = int(field["code_bits"].IntegerIn(1, 16));
  if (auto w = field.Optional("stripe_width_px")) a.stripe_width_px = w->NumberIn(1e-6, 1e6);
  if (auto o = field.Optional("offset_px")) a.offset_px = o->Number();
  return a;
}

}  // namespace

PatternSequence ParsePatternSequence(const JsonField& field) {
  PatternSequence s;
  std::vector<AxisCoding> axes;
  for (const JsonField& a : field["axes"].Items()) axes.push_back(ParseAxisCoding(a));
  if (field.Has("generator")) {
    field.RejectUnknownKeys({"generator", "axes", "inverses", "white_black", "bit_order", "code"});
    field["generator"].OneOf({"gray-code"});
    GrayCodeSequenceOptions options;
    options.axes = axes;
    if (auto f = field.Optional("inverses")) options.inverses = f->Bool();
    if (auto f = field.Optional("white_black")) {
      const std::string p = f->OneOf({"first", "last", "none"});
      options.white_black = p == "first" ? WhiteBlackPlacement::kFirst
                            : p == "last" ? WhiteBlackPlacement::kLast : WhiteBlackPlacement::kNone;
    }
    if (auto f = field.Optional("bit_order")) options.msb_first = f->OneOf({"msb-first", "lsb-first"}) == "msb-first";
    if (auto f = field.Optional("code")) options.gray = f->OneOf({"gray", "binary"}) == "gray";
    s = MakeGrayCodeSequence(options);
  } else {
    field.RejectUnknownKeys({"axes", "frames"});
    s.axes = axes;
    for (const JsonField& f : field["frames"].Items()) {
      f.RejectUnknownKeys({"role", "axis", "bit", "inverse", "phase_rad", "period_px", "name"});
      FrameSpec spec;
      FrameRoleFromString(f["role"].OneOf({"white", "black", "gray_code", "binary_code", "phase_shift", "other"}),
                          &spec.role);
      if (auto a = f.Optional("axis")) PatternAxisFromString(a->OneOf({"u", "v"}), &spec.axis);
      if (IsCode(spec.role)) {
        spec.bit = int(f["bit"].IntegerIn(0, 15));
        if (auto inv = f.Optional("inverse")) spec.inverse = inv->Bool();
      }
      if (spec.role == FrameRole::kPhaseShift) {
        spec.phase_rad = f["phase_rad"].Number();
        spec.period_px = f["period_px"].NumberIn(1e-6, 1e9);
      }
      if (auto n = f.Optional("name")) spec.name = n->String();
      s.frames.push_back(spec);
    }
    DropMissingFinestBits(&s);
  }
  const std::string problem = s.Validate();
  if (!problem.empty()) field.Fail(problem);
  return s;
}

long StripeOfCoordinate(const AxisCoding& axis, double coordinate) {
  return long(std::floor((coordinate + 0.5 - axis.offset_px) / axis.stripe_width_px));
}

double StripeCentre(const AxisCoding& axis, long stripe) {
  return axis.offset_px + (double(stripe) + 0.5) * axis.stripe_width_px - 0.5;
}

}  // namespace polescan
