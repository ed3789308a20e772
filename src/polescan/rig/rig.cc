#include "polescan/rig/rig.h"

#include <cmath>
#include <map>
#include <set>

#include "polescan/util/error.h"

namespace polescan {
namespace {

constexpr double kDegToRad = M_PI / 180.0;

CameraModel ParseLens(const JsonField& f, int max_size) {
  CameraModel c;
  c.width = int(f["width"].IntegerIn(1, max_size));
  c.height = int(f["height"].IntegerIn(1, max_size));
  c.fx = f["fx"].NumberIn(1e-3, 1e7);
  c.fy = f["fy"].NumberIn(1e-3, 1e7);
  c.cx = f["cx"].Number();
  c.cy = f["cy"].Number();
  if (auto s = f.Optional("skew")) c.skew = s->Number();
  if (auto d = f.Optional("distortion")) {
    const std::vector<double> k = d->Numbers(5);
    std::copy(k.begin(), k.end(), c.distortion.begin());
  }
  return c;
}

struct CameraEntry {
  CameraModel model;
  int bit_depth = 8;
};

CameraEntry ParseCameraEntry(const JsonField& f) {
  f.RejectUnknownKeys({"width", "height", "fx", "fy", "cx", "cy", "skew", "distortion", "bit_depth", "comment"});
  CameraEntry e;
  e.model = ParseLens(f, 16384);
  if (auto b = f.Optional("bit_depth")) e.bit_depth = int(b->IntegerIn(1, 16));
  return e;
}

ProjectorModel ParseProjectorEntry(const JsonField& f) {
  f.RejectUnknownKeys({"kind", "coded_axes", "width", "height", "fx", "fy", "cx", "cy", "skew", "distortion", "comment"});
  ProjectorModel p;
  ProjectorKindFromString(f["kind"].OneOf({"laser-slit-scanner", "projector"}), &p.kind);
  CodedAxesFromString(f["coded_axes"].OneOf({"u", "v", "uv"}), &p.coded_axes);
  p.lens = ParseLens(f, 65536);
  return p;
}

// Rangefinder fields may come from "rangefinder_defaults" or the entry itself.
class MergedField {
 public:
  MergedField(const JsonField& entry, const std::optional<JsonField>& defaults) : entry_(entry), defaults_(defaults) {}
  std::optional<JsonField> Get(const std::string& key) const {
    if (entry_.Has(key)) return entry_[key];
    if (defaults_ && defaults_->Has(key)) return (*defaults_)[key];
    return std::nullopt;
  }
  JsonField Required(const std::string& key) const {
    if (auto f = Get(key)) return *f;
    return entry_[key];  // throws "required field is missing" naming the entry
  }

 private:
  JsonField entry_;
  std::optional<JsonField> defaults_;
};

const std::initializer_list<const char*> kRangefinderKeys = {
    "id", "pole", "time_slot", "mount_height_mm", "tilt_deg", "pan_deg", "lateral_mm", "forward_offset_mm",
    "baseline_mm", "projector_position", "convergence_mm", "camera", "projector", "comment"};

// Oriented-rectangle overlap test (separating axes) for pole footprints.
bool FootprintsOverlap(const Pole& a, const Pole& b) {
  auto corners = [](const Pole& p) {
    const Eigen::Vector2d f(std::cos(p.heading_rad), std::sin(p.heading_rad));
    const Eigen::Vector2d r(f.y(), -f.x());
    std::vector<Eigen::Vector2d> c;
    for (int sx : {-1, 1}) {
      for (int sy : {-1, 1}) c.push_back(p.position_mm + sx * 0.5 * p.width_mm * r + sy * 0.5 * p.depth_mm * f);
    }
    return c;
  };
  const auto ca = corners(a), cb = corners(b);
  for (const Pole* p : {&a, &b}) {
    const Eigen::Vector2d f(std::cos(p->heading_rad), std::sin(p->heading_rad));
    for (const Eigen::Vector2d& axis : {f, Eigen::Vector2d(f.y(), -f.x())}) {
      double min_a = 1e300, max_a = -1e300, min_b = 1e300, max_b = -1e300;
      for (const auto& c : ca) { min_a = std::min(min_a, c.dot(axis)); max_a = std::max(max_a, c.dot(axis)); }
      for (const auto& c : cb) { min_b = std::min(min_b, c.dot(axis)); max_b = std::max(max_b, c.dot(axis)); }
      if (max_a <= min_b || max_b <= min_a) return false;
    }
  }
  return true;
}

}  // namespace

Rigid3d NominalWorldFromCamera(const Pole& pole, const Rangefinder& rf) {
  const double heading = pole.heading_rad + rf.pan_rad;
  const Eigen::Vector3d forward_level(std::cos(heading), std::sin(heading), 0);
  const Eigen::Vector3d up(0, 0, 1);
  // Camera axes in the world frame (OpenCV: x right, y down, z forward).
  const Eigen::Vector3d z = std::cos(rf.tilt_rad) * forward_level + std::sin(rf.tilt_rad) * up;
  const Eigen::Vector3d y = std::sin(rf.tilt_rad) * forward_level - std::cos(rf.tilt_rad) * up;
  const Eigen::Vector3d x = y.cross(z);
  Eigen::Matrix3d rotation;
  rotation.col(0) = x;
  rotation.col(1) = y;
  rotation.col(2) = z;
  const Eigen::Vector3d pole_forward(std::cos(pole.heading_rad), std::sin(pole.heading_rad), 0);
  const Eigen::Vector3d pole_right(pole_forward.y(), -pole_forward.x(), 0);
  const Eigen::Vector3d centre = Eigen::Vector3d(pole.position_mm.x(), pole.position_mm.y(), rf.mount_height_mm) +
                                 rf.lateral_mm * pole_right + rf.forward_offset_mm * pole_forward;
  return Rigid3d(rotation, centre);
}

Rigid3d MountedCameraFromProjector(const Rangefinder& rf) {
  // In the camera frame, "up" is -y. The projector looks at (0, 0, convergence).
  const double side = rf.projector_above ? -1.0 : 1.0;
  const Eigen::Vector3d centre(0, side * rf.baseline_mm, 0);
  const Eigen::Vector3d z = (Eigen::Vector3d(0, 0, rf.convergence_mm) - centre).normalized();
  const Eigen::Vector3d x(1, 0, 0);
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d rotation;
  rotation.col(0) = x;
  rotation.col(1) = y;
  rotation.col(2) = z;
  return Rigid3d(rotation, centre);
}

const Pole& Rig::pole(const std::string& id) const {
  for (const Pole& p : poles) {
    if (p.id == id) return p;
  }
  throw InputError("rig " + rig_id + ": no pole \"" + id + "\"");
}

int Rig::FindRangefinder(const std::string& id) const {
  for (int i = 0; i < int(rangefinders.size()); ++i) {
    if (rangefinders[i].id == id) return i;
  }
  return -1;
}

int ReferenceTimeSlot(const std::vector<int>& slot_of_rangefinder) {
  std::vector<int> count;
  for (int s : slot_of_rangefinder) {
    if (s < 0) continue;
    if (std::size_t(s) >= count.size()) count.resize(std::size_t(s) + 1, 0);
    ++count[std::size_t(s)];
  }
  int best = 0;
  for (std::size_t s = 0; s < count.size(); ++s) {
    if (count[s] > count[std::size_t(best)]) best = int(s);
  }
  return best;
}

double Rig::SlotStart(int slot) const {
  return slot * (sequence.num_frames() * timing.frame_period_s + timing.slot_gap_s);
}

Rig ParseRig(const JsonDocument& document) {
  const JsonField root = document.root();
  root.RejectUnknownKeys({"format_name", "format_version", "rig_id", "description", "poles", "cameras",
                          "projectors", "sequence", "timing", "time_slots", "rangefinder_defaults",
                          "rangefinders", "comment"});
  if (root["format_name"].String() != kRigFormatName) {
    root["format_name"].Fail("expected \"" + std::string(kRigFormatName) + "\"");
  }
  const std::string version = root["format_version"].String();
  if (version.empty() || std::atoi(version.c_str()) != kRigFormatMajor || version.find('.') == std::string::npos) {
    root["format_version"].Fail("unsupported version \"" + version + "\" (this reader knows major version " +
                                std::to_string(kRigFormatMajor) + ")");
  }
  Rig rig;
  rig.rig_id = root["rig_id"].String();
  if (rig.rig_id.empty()) root["rig_id"].Fail("must not be empty");
  if (auto d = root.Optional("description")) rig.description = d->String();
  rig.canonical_json = CanonicalJson(document.json());

  // Poles.
  const JsonField poles = root["poles"];
  if (poles.Size() == 0) poles.Fail("a rig needs at least one pole");
  std::set<std::string> pole_ids;
  for (const JsonField& f : poles.Items()) {
    f.RejectUnknownKeys({"id", "position_mm", "heading_deg", "width_mm", "depth_mm", "height_mm", "comment"});
    Pole p;
    p.id = f["id"].String();
    if (p.id.empty() || !pole_ids.insert(p.id).second) f["id"].Fail("pole ids must be non-empty and unique");
    const std::vector<double> xy = f["position_mm"].Numbers(2);
    p.position_mm = Eigen::Vector2d(xy[0], xy[1]);
    p.heading_rad = f["heading_deg"].NumberIn(-720, 720) * kDegToRad;
    if (auto w = f.Optional("width_mm")) p.width_mm = w->NumberIn(1, 5000);
    if (auto d = f.Optional("depth_mm")) p.depth_mm = d->NumberIn(1, 5000);
    if (auto h = f.Optional("height_mm")) p.height_mm = h->NumberIn(1, 10000);
    for (const Pole& other : rig.poles) {
      if (FootprintsOverlap(p, other)) {
        f.Fail("pole \"" + p.id + "\" overlaps pole \"" + other.id + "\" (footprints " + std::to_string(int(p.width_mm)) +
               " x " + std::to_string(int(p.depth_mm)) + " mm)");
      }
    }
    rig.poles.push_back(p);
  }

  // Models.
  std::map<std::string, CameraEntry> cameras;
  for (const std::string& name : root["cameras"].Keys()) cameras[name] = ParseCameraEntry(root["cameras"][name]);
  std::map<std::string, ProjectorModel> projectors;
  for (const std::string& name : root["projectors"].Keys()) {
    projectors[name] = ParseProjectorEntry(root["projectors"][name]);
  }

  rig.sequence = ParsePatternSequence(root["sequence"]);
  if (auto t = root.Optional("timing")) {
    t->RejectUnknownKeys({"frame_period_s", "exposure_s", "slot_gap_s", "comment"});
    rig.timing.frame_period_s = (*t)["frame_period_s"].NumberIn(1e-6, 10);
    rig.timing.exposure_s = (*t)["exposure_s"].NumberIn(1e-7, 10);
    if (auto g = t->Optional("slot_gap_s")) rig.timing.slot_gap_s = g->NumberIn(0, 60);
    if (rig.timing.exposure_s > rig.timing.frame_period_s) {
      (*t)["exposure_s"].Fail("exposure is longer than the frame period");
    }
  }
  rig.num_time_slots = int(root["time_slots"].IntegerIn(1, 256));

  // Rangefinders.
  std::optional<JsonField> defaults = root.Optional("rangefinder_defaults");
  if (defaults) defaults->RejectUnknownKeys(kRangefinderKeys);
  const JsonField list = root["rangefinders"];
  if (list.Size() == 0) list.Fail("a rig needs at least one rangefinder");
  if (list.Size() > 256) list.Fail("more than 256 rangefinders");
  std::set<std::string> rf_ids;
  for (const JsonField& entry : list.Items()) {
    entry.RejectUnknownKeys(kRangefinderKeys);
    const MergedField f(entry, defaults);
    Rangefinder rf;
    rf.id = entry["id"].String();
    if (rf.id.empty() || rf.id.find('/') != std::string::npos || rf.id == "." || !rf_ids.insert(rf.id).second) {
      entry["id"].Fail("rangefinder ids must be unique, non-empty and contain no '/'");
    }
    rf.pole = f.Required("pole").String();
    if (!pole_ids.count(rf.pole)) f.Required("pole").Fail("no pole \"" + rf.pole + "\" in poles");
    rf.time_slot = int(f.Required("time_slot").IntegerIn(0, rig.num_time_slots - 1));
    rf.mount_height_mm = f.Required("mount_height_mm").NumberIn(0, 10000);
    if (rf.mount_height_mm > rig.pole(rf.pole).height_mm) {
      f.Required("mount_height_mm").Fail("higher than pole \"" + rf.pole + "\"");
    }
    rf.tilt_rad = f.Required("tilt_deg").NumberIn(-89, 89) * kDegToRad;
    if (auto g = f.Get("pan_deg")) rf.pan_rad = g->NumberIn(-180, 180) * kDegToRad;
    if (auto g = f.Get("lateral_mm")) rf.lateral_mm = g->NumberIn(-5000, 5000);
    if (auto g = f.Get("forward_offset_mm")) rf.forward_offset_mm = g->NumberIn(-5000, 5000);
    rf.baseline_mm = f.Required("baseline_mm").NumberIn(1, 5000);
    if (auto g = f.Get("projector_position")) rf.projector_above = g->OneOf({"above", "below"}) == "above";
    rf.convergence_mm = f.Required("convergence_mm").NumberIn(10, 100000);
    const JsonField camera_name = f.Required("camera");
    rf.camera_model_name = camera_name.String();
    if (!cameras.count(rf.camera_model_name)) camera_name.Fail("no camera model \"" + rf.camera_model_name + "\"");
    const JsonField projector_name = f.Required("projector");
    rf.projector_model_name = projector_name.String();
    if (!projectors.count(rf.projector_model_name)) {
      projector_name.Fail("no projector model \"" + rf.projector_model_name + "\"");
    }
    rf.camera = cameras[rf.camera_model_name].model;
    rf.bit_depth = cameras[rf.camera_model_name].bit_depth;
    rf.projector = projectors[rf.projector_model_name];
    // The sequence must code exactly the projector's axes.
    const bool codes_u = rig.sequence.Axis(PatternAxis::kU) != nullptr;
    const bool codes_v = rig.sequence.Axis(PatternAxis::kV) != nullptr;
    const CodedAxes coded = rf.projector.coded_axes;
    if (codes_u != (coded != CodedAxes::kV) || codes_v != (coded != CodedAxes::kU)) {
      projector_name.Fail("projector \"" + rf.projector_model_name + "\" codes axes \"" + ToString(coded) +
                          "\" but the sequence codes others");
    }
    rf.camera_from_projector = MountedCameraFromProjector(rf);
    rf.world_from_camera = NominalWorldFromCamera(rig.pole(rf.pole), rf);
    rig.rangefinders.push_back(rf);
  }
  return rig;
}

Rig LoadRig(const std::string& path) { return ParseRig(JsonDocument::Load(path)); }

}  // namespace polescan
