// polescan-inspect FILE [--validate] [--json]: a summary of a capture bundle,
// a range bundle or a rig description, or (--validate) every way it breaks
// its format. HDF5 files are told apart by their root format_name.
#include <cmath>
#include <filesystem>
#include <iostream>

#include <fmt/format.h>

#include "polescan/bundle/capture_bundle.h"
#include "polescan/bundle/range_bundle.h"
#include "polescan/decode/optics.h"
#include "polescan/rig/rig.h"
#include "polescan/util/atomic_file.h"
#include "polescan/util/error.h"
#include "polescan/util/json.h"
#include "tools/common/cli.h"
#include "tools/common/range_tables.h"

namespace polescan {
namespace {

constexpr double kRadToDeg = 180.0 / M_PI;

bool LooksLikeJson(const std::string& path) {
  const std::string ext = std::filesystem::path(path).extension().string();
  if (ext == ".json") return true;
  if (ext == ".h5" || ext == ".hdf5") return false;
  std::ifstream in(path);
  char c = 0;
  while (in.get(c) && std::isspace(static_cast<unsigned char>(c))) {}
  return c == '{';
}

std::string SequenceSummary(const PatternSequence& s) {
  std::string text = std::to_string(s.num_frames()) + " frames:";
  for (const AxisCoding& a : s.axes) {
    const int plain = s.FindCodeFrame(a.axis, a.code_bits - 1, false);
    const bool gray = plain >= 0 && s.frames[plain].role == FrameRole::kGrayCode;
    const bool inverses = s.FindCodeFrame(a.axis, a.code_bits - 1, true) >= 0;
    text += fmt::format("{} {}-bit {} code on {}{} (stripe {:g} px)", &a == &s.axes.front() ? "" : ",", a.code_bits, gray ? "Gray" : "binary",
                        ToString(a.axis), inverses ? " with inverses" : "", a.stripe_width_px);
  }
  if (s.FindRole(FrameRole::kWhite) >= 0) text += ", white";
  if (s.FindRole(FrameRole::kBlack) >= 0) text += ", black";
  return text;
}

nlohmann::json SequenceJson(const PatternSequence& s) { return s.ToJson(); }

int InspectRig(const std::string& path, bool validate, bool json, nlohmann::json* figures) {
  const Rig rig = LoadRig(path);  // throws InputError naming the field
  {
    nlohmann::json out = {{"file", path}, {"type", "rig"}, {"valid", true}, {"rig_id", rig.rig_id},
                          {"num_time_slots", rig.num_time_slots}, {"capture_duration_s", rig.CaptureDuration()},
                          {"sequence", SequenceJson(rig.sequence)}};
    for (const Pole& p : rig.poles) {
      out["poles"].push_back({{"id", p.id}, {"position_mm", {p.position_mm.x(), p.position_mm.y()}},
                              {"heading_deg", p.heading_rad * kRadToDeg}});
    }
    for (const Rangefinder& rf : rig.rangefinders) {
      const Eigen::Vector3d c = rf.world_from_camera.translation;
      out["rangefinders"].push_back({{"id", rf.id}, {"pole", rf.pole}, {"time_slot", rf.time_slot},
                                     {"camera", rf.camera_model_name}, {"projector", rf.projector_model_name},
                                     {"width", rf.camera.width}, {"height", rf.camera.height},
                                     {"camera_centre_mm", {c.x(), c.y(), c.z()}},
                                     {"tilt_deg", rf.tilt_rad * kRadToDeg}});
    }
    *figures = out;
    if (validate && !json) {
      std::cout << path << ": valid rig description (" << rig.rangefinders.size() << " rangefinders)\n";
      return 0;
    }
    if (json) {
      std::cout << out.dump(2) << "\n";
      return 0;
    }
  }
  std::cout << fmt::format("rig {}: {} poles, {} rangefinders, {} time slots, capture {:.2f} s\n", rig.rig_id,
                           rig.poles.size(), rig.rangefinders.size(), rig.num_time_slots, rig.CaptureDuration());
  if (!rig.description.empty()) std::cout << "  " << rig.description << "\n";
  std::cout << "  sequence: " << SequenceSummary(rig.sequence) << "\n";
  for (const Pole& p : rig.poles) {
    std::cout << fmt::format("  pole {:<4} at ({:7.1f}, {:7.1f}) mm, heading {:6.1f} deg\n", p.id, p.position_mm.x(),
                             p.position_mm.y(), p.heading_rad * kRadToDeg);
  }
  std::cout << "  rangefinder  pole  slot  camera            centre (mm)               tilt    projector\n";
  for (const Rangefinder& rf : rig.rangefinders) {
    const Eigen::Vector3d c = rf.world_from_camera.translation;
    std::cout << fmt::format("  {:<11}  {:<4}  {:>4}  {:>4} x {:<4} {:>2}b  ({:7.1f}, {:7.1f}, {:6.1f})  {:5.1f}   {} {}\n",
                             rf.id, rf.pole, rf.time_slot, rf.camera.width, rf.camera.height, rf.bit_depth, c.x(),
                             c.y(), c.z(), rf.tilt_rad * kRadToDeg, ToString(rf.projector.kind),
                             rf.projector_model_name);
  }
  return 0;
}

// Lists the violations; `type` is "capture-bundle" or "range-bundle".
int ReportViolations(const std::string& path, const std::vector<Violation>& violations, const std::string& type,
                     bool json, nlohmann::json* figures) {
  nlohmann::json out = {{"file", path}, {"type", type}, {"valid", violations.empty()},
                        {"violations", nlohmann::json::array()}};
  for (const Violation& v : violations) out["violations"].push_back({{"path", v.path}, {"message", v.message}});
  *figures = out;
  if (json) {
    std::cout << out.dump(2) << "\n";
  } else if (violations.empty()) {
    std::cout << path << ": valid polescan " << (type == "range-bundle" ? "range" : "capture") << " bundle\n";
  } else {
    for (const Violation& v : violations) std::cout << path << ": " << v.ToString() << "\n";
    std::cout << path << ": " << violations.size() << " violation" << (violations.size() == 1 ? "" : "s") << "\n";
  }
  return violations.empty() ? cli::kExitOk : cli::kExitBadInput;
}

int ValidateBundle(const std::string& path, bool json, nlohmann::json* figures) {
  return ReportViolations(path, ValidateCaptureBundle(path), "capture-bundle", json, figures);
}

int ValidateRange(const std::string& path, bool json, nlohmann::json* figures) {
  return ReportViolations(path, ValidateRangeBundle(path), "range-bundle", json, figures);
}

// Header, models, summary counts and the mask, estimate and reason maps (no
// points, coordinates or textures).
int InspectRange(const std::string& path, bool json, nlohmann::json* figures) {
  RangeReadOptions read;
  read.pixels = false;
  read.maps = true;
  const RangeBundle b = ReadRangeBundle(path, read);
  RangeReasonTable all;
  std::vector<cli::NamedReasonTable> tables;
  for (const RangeImage& r : b.rangefinders) {
    tables.emplace_back(r.id, RangeReasonTable::Of(r));
    all.Add(tables.back().second);
  }
  const std::uint64_t file_bytes = std::filesystem::file_size(path);
  std::int64_t valid = 0, pixels = 0;
  for (const RangeImage& r : b.rangefinders) {
    valid += r.counts.valid;
    pixels += std::int64_t(r.num_pixels());
  }
  auto axes_text = [](const RangeImage& r) {
    std::string text;
    for (const PatternAxis axis : r.coded_axes) text += ToString(axis);
    return text;
  };
  {
    nlohmann::json out = {{"file", path}, {"type", "range-bundle"}, {"format_version", b.format_version},
                          {"created_utc", b.created_utc}, {"writer", b.writer}, {"subject_id", b.subject_id},
                          {"session_id", b.session_id}, {"rig_id", b.rig_id}, {"kind", ToString(b.kind)},
                          {"source_capture", b.source_capture}, {"source_capture_sha256", b.source_capture_sha256},
                          {"file_bytes", file_bytes}, {"valid_pixels", valid}, {"pixels", pixels},
                          {"provenance", b.provenance.ToJson()}};
    for (const RangeImage& r : b.rangefinders) {
      const RangeMaskCounts& c = r.counts;
      out["rangefinders"].push_back(
          {{"id", r.id}, {"pole", r.pole}, {"time_slot", r.time_slot}, {"width", r.width}, {"height", r.height},
           {"coded_axes", axes_text(r)}, {"bit_depth", r.bit_depth}, {"texture_channels", r.texture_channels},
           {"valid_pixels", c.valid},
           {"invalid_reasons",
            {{"low_contrast", c.low_contrast}, {"saturated", c.saturated}, {"impossible_code", c.impossible_code},
             {"unreliable_bit", c.unreliable_bit}, {"inconsistent", c.inconsistent}, {"interfered", c.interfered}}}});
      const RangeReasonTable& t = tables[out["rangefinders"].size() - 1].second;
      if (t.pixels > 0) out["rangefinders"].back()["estimates_and_reasons"] = cli::ReasonTableJson(t);
    }
    if (all.pixels > 0) out["estimates_and_reasons"] = cli::ReasonTableJson(all);
    *figures = out;
    if (json) {
      std::cout << out.dump(2) << "\n";
      return 0;
    }
  }
  std::cout << fmt::format("{}: polescan range bundle v{}, {}\n", path, b.format_version, ToString(b.kind));
  std::cout << fmt::format("  subject {}  session {}  rig {}  created {}\n", b.subject_id, b.session_id, b.rig_id,
                           b.created_utc);
  std::cout << fmt::format("  written by {}; {} rangefinders; decoded from {} (sha256 {})\n", b.writer,
                           b.rangefinders.size(), b.source_capture, b.source_capture_sha256);
  std::cout << fmt::format("  file {:.2f} MB; {} points of {} pixels ({:.1f}%)\n", file_bytes / 1e6, valid, pixels,
                           pixels ? 100.0 * double(valid) / double(pixels) : 0.0);
  std::cout << "  pixels without a point, by reason (a pixel may have several):\n";
  std::cout << "  rangefinder  pole  slot  image        axes       valid       %  low-contrast  saturated  "
               "impossible  unreliable  inconsistent  interfered\n";
  for (const RangeImage& r : b.rangefinders) {
    const RangeMaskCounts& c = r.counts;
    std::cout << fmt::format("  {:<11}  {:<4}  {:>4}  {:>4} x {:<4}  {:<4}  {:>10}  {:>5.1f}  {:>12}  {:>9}  {:>10}  {:>10}  "
                             "{:>12}  {:>10}\n",
                             r.id, r.pole, r.time_slot, r.width, r.height, axes_text(r), c.valid,
                             r.num_pixels() ? 100.0 * double(c.valid) / double(r.num_pixels()) : 0.0, c.low_contrast,
                             c.saturated, c.impossible_code, c.unreliable_bit, c.inconsistent, c.interfered);
  }
  std::cout << cli::FormatEstimateAndReasonTables(tables) << cli::FormatRegionTable(all);
  std::cout << fmt::format("  provenance: {} {} ({})\n", b.provenance.tool, b.provenance.version,
                           b.provenance.git_revision);
  for (const InputRecord& input : b.provenance.inputs) {
    std::cout << fmt::format("    input {}: {} sha256 {}\n", input.role, input.path, input.sha256);
  }
  return 0;
}

int InspectBundle(const std::string& path, bool json, nlohmann::json* figures) {
  const CaptureReader reader(path);
  const CaptureMetadata& m = reader.metadata();
  std::uint64_t logical = 0, stored = 0;
  for (int r = 0; r < reader.num_rangefinders(); ++r) {
    logical += reader.stack_storage(r).logical_bytes;
    stored += reader.stack_storage(r).stored_bytes;
  }
  {
    nlohmann::json out = {{"file", path}, {"type", "capture-bundle"}, {"format_version", m.header.format_version},
                          {"created_utc", m.header.created_utc}, {"writer", m.header.writer},
                          {"subject_id", m.header.subject_id}, {"session_id", m.header.session_id},
                          {"rig_id", m.header.rig_id}, {"kind", ToString(m.header.kind)},
                          {"num_time_slots", m.num_time_slots}, {"file_bytes", reader.file_size()},
                          {"stack_bytes_logical", logical}, {"stack_bytes_stored", stored},
                          {"compression_ratio", stored ? double(logical) / double(stored) : 0.0},
                          {"provenance", m.provenance.ToJson()}};
    for (int r = 0; r < reader.num_rangefinders(); ++r) {
      const RangefinderCapture& rf = reader.rangefinder(r);
      const StackStorage s = reader.stack_storage(r);
      out["rangefinders"].push_back(
          {{"id", rf.id}, {"pole", rf.pole}, {"time_slot", rf.time_slot}, {"width", rf.camera.width},
           {"height", rf.camera.height}, {"frames", rf.num_frames()}, {"dtype", ToString(rf.pixel_type())},
           {"bit_depth", rf.bit_depth}, {"projector", ToString(rf.projector.kind)},
           {"coded_axes", ToString(rf.projector.coded_axes)}, {"stack_bytes_logical", s.logical_bytes},
           {"stack_bytes_stored", s.stored_bytes}, {"sequence", SequenceJson(rf.sequence)},
           {"first_timestamp_s", rf.timestamps_s.front()}, {"last_timestamp_s", rf.timestamps_s.back()}});
    }
    *figures = out;
    if (json) {
      std::cout << out.dump(2) << "\n";
      return 0;
    }
  }
  std::cout << fmt::format("{}: polescan capture bundle v{}, {}\n", path, m.header.format_version, ToString(m.header.kind));
  std::cout << fmt::format("  subject {}  session {}  rig {}  created {}\n", m.header.subject_id, m.header.session_id,
                           m.header.rig_id, m.header.created_utc);
  std::cout << fmt::format("  written by {}; {} rangefinders on {} poles, {} time slots\n", m.header.writer,
                           m.rangefinders.size(), m.poles.size(), m.num_time_slots);
  std::cout << fmt::format("  file {:.2f} MB; pattern stacks {:.2f} MB raw, {:.2f} MB stored ({:.2f}x)\n",
                           reader.file_size() / 1e6, logical / 1e6, stored / 1e6,
                           stored ? double(logical) / double(stored) : 0.0);
  if (!m.rangefinders.empty()) std::cout << "  sequence: " << SequenceSummary(m.rangefinders[0].sequence) << "\n";
  std::cout << "  rangefinder  pole  slot  image        frames  dtype   compression  time (s)\n";
  for (int r = 0; r < reader.num_rangefinders(); ++r) {
    const RangefinderCapture& rf = reader.rangefinder(r);
    const StackStorage s = reader.stack_storage(r);
    std::cout << fmt::format("  {:<11}  {:<4}  {:>4}  {:>4} x {:<4}  {:>6}  {:<6}  {:>10.2f}x  {:.3f}-{:.3f}\n", rf.id,
                             rf.pole, rf.time_slot, rf.camera.width, rf.camera.height, rf.num_frames(),
                             ToString(rf.pixel_type()), s.stored_bytes ? double(s.logical_bytes) / s.stored_bytes : 0.0,
                             rf.timestamps_s.front(), rf.timestamps_s.back());
  }
  std::cout << fmt::format("  provenance: {} {} ({})\n", m.provenance.tool, m.provenance.version, m.provenance.git_revision);
  for (const InputRecord& input : m.provenance.inputs) {
    std::cout << fmt::format("    input {}: {} sha256 {}\n", input.role, input.path, input.sha256);
  }
  return 0;
}

}  // namespace
// --optics: per rangefinder of a capture bundle, the statistics that decide
// decoding (decode/optics.h), from its default decode.
int InspectOptics(const std::string& path, bool json, nlohmann::json* figures) {
  const CaptureReader reader(path);
  nlohmann::json out = {{"file", path}, {"type", "optics"}};
  for (int r = 0; r < reader.num_rangefinders(); ++r) {
    const RangefinderCapture& rf = reader.rangefinder(r);
    std::vector<ScanGeometry> scan;
    for (const AxisCoding& axis : rf.sequence.axes) {
      scan.push_back(ScanGeometryFor(rf.camera, rf.projector.lens, rf.camera_from_projector, axis.axis));
    }
    const double full_scale = double((1 << rf.bit_depth) - 1);
    OpticsStatistics s;
    if (rf.pixel_type() == PixelType::kUint8) {
      const std::vector<std::uint8_t> stack = reader.ReadStack<std::uint8_t>(r);
      const SpaceCodeResult d = DecodeSpaceCode(stack.data(), rf.camera.width, rf.camera.height, rf.sequence, full_scale, scan);
      s = MeasureOptics(stack.data(), rf.camera.width, rf.camera.height, rf.sequence, full_scale, scan, d);
    } else {
      const std::vector<std::uint16_t> stack = reader.ReadStack<std::uint16_t>(r);
      const SpaceCodeResult d = DecodeSpaceCode(stack.data(), rf.camera.width, rf.camera.height, rf.sequence, full_scale, scan);
      s = MeasureOptics(stack.data(), rf.camera.width, rf.camera.height, rf.sequence, full_scale, scan, d);
    }
    if (json) {
      nlohmann::json entry = s.ToJson();
      entry["id"] = rf.id;
      out["rangefinders"].push_back(entry);
      continue;
    }
    std::cout << fmt::format("{} {}: {} pixels measured; white - black p5 / p50 / p95 {:.3f} / {:.3f} / {:.3f} of full "
                             "scale, black {:.3f}; finest stripe {:.2f} camera px (median)\n",
                             path, rf.id, s.pixels, s.contrast_p5, s.contrast_p50, s.contrast_p95, s.black_p50,
                             s.stripe_px_p50);
    std::cout << fmt::format("  noise of a sample: variance {:.3f} + {:.4f} x level (samples^2, from {} second "
                             "differences): sigma {:.4f} of full scale at 10%, {:.4f} at 50%\n",
                             s.noise.read_dn2, s.noise.gain_dn, s.noise.samples, s.NoiseAt(0.1), s.NoiseAt(0.5));
    std::cout << "  swing |pattern - inverse| / (white - black) per bit, by its run length in camera pixels "
                 "(median, p10 - p90; bright and dark pixels):\n";
    std::cout << "  run px          bright                        dark\n";
    for (int b = 0; b < 13; ++b) {
      const double px = std::ldexp(1.0, b);
      const SwingBin* bright = FindBin(s.bright, px);
      const SwingBin* dark = FindBin(s.dark, px);
      if (!bright && !dark) continue;
      auto text = [](const SwingBin* bin) {
        return bin ? fmt::format("{:.3f} ({:.3f} - {:.3f}) n {:<8}", bin->median, bin->p10, bin->p90, bin->samples)
                   : std::string(29, ' ');
      };
      std::cout << fmt::format("  {:>5g}-{:<5g}  {}  {}\n", px, 2 * px, text(bright), text(dark));
    }
  }
  *figures = out;
  if (json) std::cout << out.dump(2) << "\n";
  return 0;
}

}  // namespace polescan

int main(int argc, char** argv) {
  polescan::cli::Tool tool("inspect",
                           "Summarise a capture bundle or range bundle (.h5) or a rig description (.json), or validate it.");
  std::string file;
  bool validate = false, json = false, optics = false;
  tool.app().add_option("FILE", file, "capture bundle, range bundle or rig description")->required();
  tool.app().add_flag("--validate", validate,
                      "Check every rule of the format (reading all pixel data and checksums); list every violation. "
                      "Exit 0 when valid, 2 when not");
  tool.app().add_flag("--json", json, "Machine-readable output on stdout");
  tool.app().add_flag("--optics", optics,
                      "Capture bundles: per rangefinder, how far each code bit swings relative to white - black by its "
                      "run length in camera pixels, the contrast and the noise (from a default decode)");
  return tool.Run(argc, argv, [&] {
    if (!std::filesystem::exists(file)) throw polescan::InputError::At(file, "", "no such file");
    // --summary: the figures are the --json document (the file's own provenance stays inside it).
    tool.summary().AddInput("file", file);
    nlohmann::json* figures = &tool.summary().figures();
    if (polescan::LooksLikeJson(file)) return polescan::InspectRig(file, validate, json, figures);
    if (polescan::ReadFormatName(file) == polescan::kRangeFormatName) {
      return validate ? polescan::ValidateRange(file, json, figures) : polescan::InspectRange(file, json, figures);
    }
    if (validate) return polescan::ValidateBundle(file, json, figures);
    if (optics) return polescan::InspectOptics(file, json, figures);
    return polescan::InspectBundle(file, json, figures);
  });
}
