#include "polescan/farm/study.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <fmt/format.h>

#include "polescan/bundle/capture_bundle.h"
#include "polescan/farm/process.h"
#include "polescan/util/atomic_file.h"
#include "polescan/util/error.h"
#include "polescan/util/version.h"

namespace fs = std::filesystem;

namespace polescan::farm {
namespace {

std::string Trim(const std::string& s) {
  const auto begin = s.find_first_not_of(" \t\r");
  if (begin == std::string::npos) return "";
  return s.substr(begin, s.find_last_not_of(" \t\r") - begin + 1);
}

// A make variable's value: one line, no '$' or '#' (which make would expand
// or cut), so that any text from a capture arrives as it is.
std::string MakeValue(std::string text) {
  for (char& c : text) {
    if (c == '\n' || c == '\r') c = ' ';
    if (c == '$' || c == '#' || c == '\\' || c == '"' || c == '\'' || c == '`') c = '_';
  }
  return text;
}

std::string Work(const std::string& stem, const std::string& file) { return "work/" + stem + "/" + file; }

void RequireSafe(const std::string& name, const std::string& what) {
  if (!IsSafeName(name)) {
    throw InputError(fmt::format("{} \"{}\": not a name the farm can use (1-64 of A-Z a-z 0-9 . _ -, not starting "
                                 "with . or -)", what, name));
  }
}

}  // namespace

const std::vector<std::string>& StageNames() {
  static const std::vector<std::string> kNames = {"decode", "calibrate", "fuse", "poisson", "fit", "measure"};
  return kNames;
}

bool IsSafeName(const std::string& name) {
  if (name.empty() || name.size() > 64 || name[0] == '.' || name[0] == '-' || name == "sessions") return false;
  return std::all_of(name.begin(), name.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' || c == '_' ||
           c == '-';
  });
}

nlohmann::json CaptureInfo::ToJson() const {
  return {{"stem", stem}, {"error", error}, {"subject_id", subject_id}, {"session_id", session_id},
          {"kind", kind}, {"sex", sex}};
}

CaptureInfo CaptureInfo::FromJson(const nlohmann::json& json) {
  CaptureInfo info;
  info.stem = json.value("stem", "");
  info.error = json.value("error", "");
  info.subject_id = json.value("subject_id", "");
  info.session_id = json.value("session_id", "");
  info.kind = json.value("kind", "");
  info.sex = json.value("sex", "");
  return info;
}

std::string CaptureInfo::Makefile() const {
  std::string text = "# written by polescan-farm meta from captures/" + stem + ".h5 and subjects.csv\n";
  if (!error.empty()) return text + fmt::format("ERROR_{} := {}\n", stem, MakeValue(error));
  text += fmt::format("KIND_{} := {}\nSESSION_{} := {}\n", stem, kind, stem, session_id);
  if (!sex.empty()) text += fmt::format("SEX_{} := {}\n", stem, sex);
  return text;
}

CaptureInfo ReadCaptureInfo(const std::string& stem, const std::map<std::string, std::string>& subjects) {
  CaptureInfo info;
  info.stem = stem;
  const std::string path = "captures/" + stem + ".h5";
  if (!IsSafeName(stem)) {
    info.error = path + ": the file name is not one the farm can use (1-64 of A-Z a-z 0-9 . _ -)";
    return info;
  }
  std::string error;
  const std::string text = RunIsolated(
      [&] {
        const CaptureReader reader(path);
        const CaptureHeader& h = reader.metadata().header;
        return nlohmann::json{{"subject_id", h.subject_id}, {"session_id", h.session_id}, {"kind", ToString(h.kind)}}
            .dump();
      },
      &error);
  if (!error.empty()) {
    info.error = error.find(path) == std::string::npos ? path + ": " + error : error;
    return info;
  }
  const nlohmann::json json = nlohmann::json::parse(text);
  info.subject_id = json["subject_id"];
  info.session_id = json["session_id"];
  info.kind = json["kind"];
  if (!IsSafeName(info.session_id)) {
    info.error = fmt::format("{}: session_id \"{}\": not a name the farm can use (1-64 of A-Z a-z 0-9 . _ -)", path,
                             MakeValue(info.session_id));
    return info;
  }
  const auto row = subjects.find(info.subject_id);
  if (row != subjects.end()) info.sex = row->second;
  return info;
}

std::map<std::string, std::string> ReadSubjectsCsv(const std::string& path) {
  std::map<std::string, std::string> rows;
  std::ifstream in(path);
  if (!in) return rows;
  std::string line;
  int number = 0;
  bool header = true;
  while (std::getline(in, line)) {
    ++number;
    line = Trim(line);
    if (line.empty() || line[0] == '#') continue;
    const auto comma = line.find(',');
    const std::string id = Trim(line.substr(0, comma));
    const std::string sex = comma == std::string::npos ? "" : Trim(line.substr(comma + 1));
    if (header) {
      if (id != "subject_id" || sex != "sex") {
        throw InputError::At(path, fmt::format("line {}", number), "expected the header \"subject_id,sex\"");
      }
      header = false;
      continue;
    }
    if (id.empty()) throw InputError::At(path, fmt::format("line {}", number), "empty subject_id");
    if (sex != "male" && sex != "female") {
      throw InputError::At(path, fmt::format("line {}", number), "sex \"" + sex + "\": expected male or female");
    }
    if (!rows.emplace(id, sex).second) {
      throw InputError::At(path, fmt::format("line {}", number), "subject \"" + id + "\" has a second row");
    }
  }
  return rows;
}

StagePlan PlanStage(const StageRequest& r) {
  StagePlan p;
  p.stage = r.stage;
  std::vector<std::string> flags = r.flags;
  auto in = [&](const std::string& role, const std::string& path, bool from_stage) {
    p.inputs.push_back({role, path, from_stage});
  };
  // Every regular file of the subject's truth folder, when it has one.
  auto truth_inputs = [&](std::vector<std::string>* args) {
    const std::string dir = "truth/" + r.stem;
    if (!fs::is_regular_file(dir + "/truth.json")) return;
    std::vector<std::string> files;
    for (const auto& entry : fs::directory_iterator(dir)) {
      if (entry.is_regular_file() && !IsPartialOutputName(entry.path().filename().string())) {
        files.push_back(dir + "/" + entry.path().filename().string());
      }
    }
    std::sort(files.begin(), files.end());
    for (const std::string& f : files) in("truth", f, false);
    args->insert(args->end(), {"--truth", dir});
  };
  if (r.stage == "calibrate") {
    RequireSafe(r.session, "session");
    p.unit = "session " + r.session;
    p.tool = "polescan-calibrate";
    p.record_dir = "work/sessions/" + r.session + "/.farm";
    p.log_stem = "work/sessions/" + r.session + "/logs/calibrate";
    const std::string out = "calibration/" + r.session + ".json";
    p.outputs = {out};
    if (r.calibration_stems.size() != 1) {
      p.problem = r.calibration_stems.empty()
                      ? fmt::format("session {}: no calibration capture (kind calibration-target) in captures/",
                                    r.session)
                      : fmt::format("session {}: {} calibration captures ({}); keep one", r.session,
                                    r.calibration_stems.size(), fmt::join(r.calibration_stems, ", "));
      return p;
    }
    const std::string range = Work(r.calibration_stems[0], "range.h5");
    in("range", range, true);
    in("target", "target.json", false);
    p.arguments = {range, "--target", "target.json", "--out", out};
  } else {
    RequireSafe(r.stem, "capture");
    p.unit = r.stem;
    p.record_dir = Work(r.stem, ".farm");
    p.log_stem = Work(r.stem, "logs/" + r.stage);
    if (r.stage == "decode") {
      p.tool = "polescan-decode";
      in("capture", "captures/" + r.stem + ".h5", false);
      p.outputs = {Work(r.stem, "range.h5")};
      p.arguments = {p.inputs[0].path, "--out", p.outputs[0]};
    } else if (r.stage == "fuse") {
      p.tool = "polescan-fuse";
      RequireSafe(r.session, "session");
      const std::string calibration = "calibration/" + r.session + ".json";
      in("range", Work(r.stem, "range.h5"), true);
      in("calibration", calibration, true);
      p.outputs = {Work(r.stem, "cloud.ply")};
      p.arguments = {Work(r.stem, "range.h5"), "--calibration", calibration, "--out", p.outputs[0]};
    } else if (r.stage == "poisson") {
      p.tool = "polescan-poisson-mesh";
      in("cloud", Work(r.stem, "cloud.ply"), true);
      p.outputs = {Work(r.stem, "mesh.ply")};
      p.arguments = {Work(r.stem, "cloud.ply"), "--out", p.outputs[0]};
    } else if (r.stage == "fit") {
      p.tool = "polescan-fit-model";
      p.beside_mesh = true;
      in("cloud", Work(r.stem, "cloud.ply"), true);
      in("template", "template/body_template.ply", false);
      in("template", "template/body_template.json", false);
      p.outputs = {Work(r.stem, "fit.ply"), Work(r.stem, "fit.json")};
      p.arguments = {Work(r.stem, "cloud.ply"), "--template", "template/body_template.ply", "--out", p.outputs[0],
                     "--landmarks", p.outputs[1]};
      truth_inputs(&p.arguments);
    } else if (r.stage == "measure") {
      p.tool = "polescan-measure";
      p.beside_mesh = true;
      in("fit", Work(r.stem, "fit.ply"), true);
      in("landmarks", Work(r.stem, "fit.json"), true);
      in("scan", Work(r.stem, "cloud.ply"), true);
      p.outputs = {Work(r.stem, "measurements.json"), Work(r.stem, "measurements.csv")};
      p.arguments = {Work(r.stem, "fit.ply"), "--scan", Work(r.stem, "cloud.ply"), "--landmarks",
                     Work(r.stem, "fit.json"), "--out", p.outputs[0], "--csv", p.outputs[1]};
      if (r.sex.empty()) {
        p.problem = fmt::format("subjects.csv: no row for the subject of captures/{}.h5 (its sex chooses the "
                                "measurements)", r.stem);
      } else {
        p.arguments.insert(p.arguments.end(), {"--sex", r.sex});
      }
      truth_inputs(&p.arguments);
    } else {
      throw InputError(fmt::format("unknown stage \"{}\" (expected one of {})", r.stage,
                                   fmt::join(StageNames(), ", ")));
    }
  }
  p.arguments.insert(p.arguments.end(), flags.begin(), flags.end());
  return p;
}

nlohmann::json StageKey(const StagePlan& plan, const std::string& bin_dir, const HashCache& cache) {
  nlohmann::json inputs = nlohmann::json::array();
  for (const StageInput& input : plan.inputs) {
    inputs.push_back({{"role", input.role}, {"path", input.path}, {"sha256", cache.Sha256(input.path)}});
  }
  return {{"stage", plan.stage}, {"unit", plan.unit}, {"tool", plan.tool},
          {"tool_version", cache.ToolVersion(bin_dir + "/" + plan.tool)}, {"arguments", plan.arguments},
          {"inputs", inputs}};
}

std::vector<std::string> ReadFlags(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> flags;
  std::string word;
  while (in >> word) flags.push_back(word);
  return flags;
}

bool ReadRecord(const std::string& path, nlohmann::json* json) {
  std::ifstream in(path);
  if (!in) return false;
  try {
    *json = nlohmann::json::parse(in);
    return true;
  } catch (const std::exception&) {
    return false;
  }
}

bool WriteIfChanged(const std::string& path, const std::string& contents) {
  {
    std::ifstream in(path, std::ios::binary);
    if (in) {
      std::ostringstream old;
      old << in.rdbuf();
      if (old.str() == contents) return false;
    }
  }
  const fs::path parent = fs::path(path).parent_path();
  if (!parent.empty()) fs::create_directories(parent);
  WriteFileAtomically(path, contents);
  return true;
}

}  // namespace polescan::farm
