// Metadata helpers shared by the writer and the reader: building metadata
// from a rig, and the semantic checks both apply (the writer before it writes,
// the reader after it parsed a file).
#include "polescan/bundle/internal/metadata_check.h"

#include <cmath>
#include <set>

#include "polescan/util/json.h"
#include "polescan/util/time.h"

namespace polescan {

std::string ToString(CaptureKind kind) {
  return kind == CaptureKind::kSubject ? "subject" : "calibration-target";
}

std::string ToString(PixelType type) { return type == PixelType::kUint8 ? "uint8" : "uint16"; }

int CaptureMetadata::FindRangefinder(const std::string& id) const {
  for (int i = 0; i < int(rangefinders.size()); ++i) {
    if (rangefinders[i].id == id) return i;
  }
  return -1;
}

CaptureMetadata MakeCaptureMetadata(const Rig& rig, const CaptureHeader& header, const Provenance& provenance,
                                    int texture_channels) {
  CaptureMetadata m;
  m.header = header;
  m.header.rig_id = rig.rig_id;
  m.rig_description_json = rig.canonical_json;
  m.num_time_slots = rig.num_time_slots;
  m.poles = rig.poles;
  m.provenance = provenance;
  for (const Rangefinder& rf : rig.rangefinders) {
    RangefinderCapture c;
    c.id = rf.id;
    c.pole = rf.pole;
    c.time_slot = rf.time_slot;
    CopyRangefinderOptics(rf, &c);
    c.bit_depth = rf.bit_depth;
    c.nominal_world_from_camera = rf.world_from_camera;
    c.sequence = rig.sequence;
    c.texture_channels = texture_channels;
    for (int f = 0; f < rig.sequence.num_frames(); ++f) {
      // Timestamps are the middle of each exposure.
      c.timestamps_s.push_back(rig.FrameTime(rf.time_slot, f) + 0.5 * rig.timing.exposure_s);
      c.exposure_s.push_back(rig.timing.exposure_s);
    }
    m.rangefinders.push_back(std::move(c));
  }
  return m;
}

std::string RangefinderPath(const std::string& id) { return std::string(kRangefindersGroup) + "/" + id; }

bool IsRigid(const Rigid3d& t) {
  Rigid3d out;
  return Rigid3d::FromMatrix(t.ToMatrix(), &out, nullptr);
}

void CheckRangefinderCount(std::size_t count, ViolationSink& sink) {
  if (count == 0) sink.Fail(kRangefindersGroup, "a bundle needs at least one rangefinder");
  if (count > std::size_t(kMaxRangefinders)) {
    sink.Fail(kRangefindersGroup, "more than " + std::to_string(kMaxRangefinders) + " rangefinders");
  }
}

bool CheckRangefinderId(const std::string& id, std::set<std::string>* ids, ViolationSink& sink) {
  if (id.empty() || id.find('/') != std::string::npos || id == "." || !ids->insert(id).second) {
    sink.Fail(kRangefindersGroup, "rangefinder id \"" + id + "\" is empty, repeated or contains '/'");
    return false;
  }
  return true;
}

void CheckMetadataSemantics(const CaptureMetadata& m, ViolationSink& sink) {
  const CaptureHeader& h = m.header;
  if (!IsUtcIso8601(h.created_utc)) sink.Fail("/", "created_utc \"" + h.created_utc + "\" is not ISO 8601 UTC");
  if (h.writer.empty()) sink.Fail("/", "writer is empty");
  if (h.subject_id.empty()) sink.Fail("/", "subject_id is empty");
  if (h.session_id.empty()) sink.Fail("/", "session_id is empty");
  if (h.rig_id.empty()) sink.Fail("/", "rig_id is empty");
  if (m.num_time_slots < 1 || m.num_time_slots > 256) sink.Fail(kRigGroup, "num_time_slots must be in 1..256");
  if (!m.rig_description_json.empty()) {
    try {
      JsonDocument::Parse(m.rig_description_json, "description_json");
    } catch (const InputError&) {
      sink.Fail(kRigGroup, "description_json is not valid JSON");
    }
  }
  std::set<std::string> pole_ids;
  for (const Pole& p : m.poles) {
    const std::string path = std::string(kPolesGroup) + "/" + p.id;
    if (p.id.empty() || !pole_ids.insert(p.id).second) sink.Fail(kPolesGroup, "pole ids must be unique and non-empty");
    if (!p.position_mm.allFinite() || !std::isfinite(p.heading_rad)) sink.Fail(path, "position and heading must be finite");
    if (!(p.width_mm > 0 && p.depth_mm > 0 && p.height_mm > 0)) sink.Fail(path, "pole dimensions must be positive");
  }
  CheckRangefinderCount(m.rangefinders.size(), sink);
  std::set<std::string> ids;
  for (const RangefinderCapture& rf : m.rangefinders) {
    if (!CheckRangefinderId(rf.id, &ids, sink)) continue;
    const std::string path = RangefinderPath(rf.id);
    if (!pole_ids.count(rf.pole)) sink.Fail(path, "pole \"" + rf.pole + "\" is not in " + kPolesGroup);
    if (rf.time_slot < 0 || rf.time_slot >= m.num_time_slots) {
      sink.Fail(path, "time_slot " + std::to_string(rf.time_slot) + " outside 0.." + std::to_string(m.num_time_slots - 1));
    }
    const std::string camera_problem = rf.camera.Validate();
    if (!camera_problem.empty()) sink.Fail(path + "/camera", camera_problem);
    if (rf.camera.width > kMaxImageSide || rf.camera.height > kMaxImageSide) {
      sink.Fail(path + "/camera", "image size " + std::to_string(rf.camera.width) + " x " +
                                      std::to_string(rf.camera.height) + " exceeds the limit of " +
                                      std::to_string(kMaxImageSide));
    }
    if (rf.bit_depth < 1 || rf.bit_depth > 16) sink.Fail(path + "/camera", "bit_depth must be in 1..16");
    const std::string projector_problem = rf.projector.lens.Validate();
    if (!projector_problem.empty()) sink.Fail(path + "/projector", projector_problem);
    if (!IsRigid(rf.camera_from_projector)) sink.Fail(path + "/projector/camera_from_projector", "not a rigid transform");
    if (!IsRigid(rf.nominal_world_from_camera)) sink.Fail(path + "/nominal_world_from_camera", "not a rigid transform");
    const std::string sequence_problem = rf.sequence.Validate();
    if (!sequence_problem.empty()) sink.Fail(path + "/sequence", sequence_problem);
    const bool codes_u = rf.sequence.Axis(PatternAxis::kU) != nullptr;
    const bool codes_v = rf.sequence.Axis(PatternAxis::kV) != nullptr;
    const CodedAxes coded = rf.projector.coded_axes;
    if (sequence_problem.empty() && (codes_u != (coded != CodedAxes::kV) || codes_v != (coded != CodedAxes::kU))) {
      sink.Fail(path + "/sequence", "codes other axes than the projector's coded_axes \"" + ToString(coded) + "\"");
    }
    const int frames = rf.sequence.num_frames();
    if (frames > kMaxFrames) {
      sink.Fail(path + "/sequence", std::to_string(frames) + " frames, more than the limit of " + std::to_string(kMaxFrames));
    }
    if (int(rf.timestamps_s.size()) != frames) {
      sink.Fail(path + "/timestamps_s", std::to_string(rf.timestamps_s.size()) + " timestamps for " +
                                            std::to_string(frames) + " frames in the sequence");
    } else {
      for (int f = 0; f < frames; ++f) {
        const double t = rf.timestamps_s[f];
        if (!std::isfinite(t) || t < 0 || (f > 0 && t < rf.timestamps_s[f - 1])) {
          sink.Fail(path + "/timestamps_s", "frame " + std::to_string(f) +
                                                ": timestamps must be finite, >= 0 and non-decreasing");
          break;
        }
      }
    }
    if (int(rf.exposure_s.size()) != frames) {
      sink.Fail(path + "/exposure_s", std::to_string(rf.exposure_s.size()) + " exposures for " + std::to_string(frames) +
                                          " frames in the sequence");
    } else {
      for (int f = 0; f < frames; ++f) {
        if (!(std::isfinite(rf.exposure_s[f]) && rf.exposure_s[f] > 0)) {
          sink.Fail(path + "/exposure_s", "frame " + std::to_string(f) + ": exposure must be finite and > 0");
          break;
        }
      }
    }
    if (rf.texture_channels != 1 && rf.texture_channels != 3) sink.Fail(path + "/texture", "channels must be 1 or 3");
  }
  if (m.provenance.tool.empty()) sink.Fail(kProvenanceGroup, "tool is empty");
  if (m.provenance.version.empty()) sink.Fail(kProvenanceGroup, "version is empty");
}

}  // namespace polescan
