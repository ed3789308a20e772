#include "polescan/farm/verify.h"

#include <algorithm>
#include <filesystem>
#include <map>
#include <set>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "polescan/farm/study.h"
#include "polescan/util/atomic_file.h"
#include "polescan/util/error.h"

namespace fs = std::filesystem;

namespace polescan::farm {
namespace {

// Product file name in work/<unit>/ -> the stage that makes it, from the
// stages' own plans (study.h), so that the two never disagree.
const std::map<std::string, std::string>& StageOfWorkFile() {
  static const std::map<std::string, std::string> kStages = [] {
    std::map<std::string, std::string> stages;
    for (const std::string& stage : StageNames()) {
      if (stage == "calibrate") continue;
      StageRequest request;
      request.stage = stage;
      request.stem = "S";
      request.session = "s";
      request.sex = "male";
      for (const std::string& output : PlanStage(request).outputs) {
        stages[fs::path(output).filename().string()] = stage;
      }
    }
    return stages;
  }();
  return kStages;
}

// The bytes that must agree: summary.json without its timing.
std::string ComparableBytes(const fs::path& path, const std::string& relative) {
  if (relative == "results/summary.json") {
    nlohmann::json json;
    if (ReadRecord(path.string(), &json)) {
      json.erase("timing");
      return json.dump();
    }
  }
  return ReadFileToString(path.string());
}

// The stage, unit and key path of a product.
void Locate(const std::string& relative, std::string* stage, std::string* unit, std::string* key) {
  const fs::path p(relative);
  const std::string top = p.begin()->string();
  if (top == "calibration") {
    *stage = "calibrate";
    *unit = p.stem().string();
    *key = "work/sessions/" + *unit + "/.farm/calibrate.key";
  } else if (top == "results") {
    *stage = "results";
    *unit = "study";
    key->clear();
  } else {
    const std::string unit_name = std::next(p.begin())->string();
    *unit = unit_name;
    const auto it = StageOfWorkFile().find(p.filename().string());
    *stage = it == StageOfWorkFile().end() ? "?" : it->second;
    *key = "work/" + unit_name + "/.farm/" + *stage + ".key";
  }
}

std::string Reason(const std::string& study, const std::string& recomputed, const std::string& key_path) {
  if (key_path.empty()) return "gathered from the products above; see their differences";
  nlohmann::json was, now;
  const bool have_was = ReadRecord((fs::path(study) / key_path).string(), &was);
  const bool have_now = ReadRecord((fs::path(recomputed) / key_path).string(), &now);
  if (!have_was) return "the study has no record of how it was made (made outside the farm, or its run was interrupted)";
  if (!have_now) return "the recomputation did not make it (see its failures)";
  std::vector<std::string> reasons;
  if (was.value("tool_version", "") != now.value("tool_version", "")) {
    reasons.push_back(fmt::format("tool version: made by {}, now {}", was.value("tool_version", "?"),
                                  now.value("tool_version", "?")));
  }
  if (was["arguments"] != now["arguments"]) {
    reasons.push_back(fmt::format("options: made with {}, now {}", was["arguments"].dump(), now["arguments"].dump()));
  }
  std::map<std::string, std::string> was_inputs;
  for (const nlohmann::json& input : was["inputs"]) was_inputs[input.value("path", "")] = input.value("sha256", "");
  for (const nlohmann::json& input : now["inputs"]) {
    const std::string path = input.value("path", "");
    const auto it = was_inputs.find(path);
    if (it == was_inputs.end()) {
      reasons.push_back("input " + path + ": not an input when it was made");
    } else if (it->second != input.value("sha256", "")) {
      reasons.push_back("input " + path + " differs");
    }
  }
  if (reasons.empty()) {
    return "same tool, options and inputs: the output was changed after it was made (or the tool is not "
           "deterministic)";
  }
  std::string joined;
  for (const std::string& r : reasons) joined += (joined.empty() ? "" : "; ") + r;
  return joined;
}

void Link(const fs::path& target, const fs::path& link) {
  fs::create_directories(link.parent_path());
  fs::create_symlink(fs::absolute(target), link);
}

}  // namespace

std::vector<std::string> ListProducts(const std::string& study) {
  std::vector<std::string> products;
  const fs::path root(study);
  if (fs::is_directory(root / "calibration")) {
    for (const auto& e : fs::directory_iterator(root / "calibration")) {
      if (e.is_regular_file() && e.path().extension() == ".json" &&
          !IsPartialOutputName(e.path().filename().string())) {
        products.push_back("calibration/" + e.path().filename().string());
      }
    }
  }
  if (fs::is_directory(root / "work")) {
    for (const auto& unit : fs::directory_iterator(root / "work")) {
      if (!unit.is_directory()) continue;
      const std::string name = unit.path().filename().string();
      if (name == ".farm") continue;
      if (name == "sessions") continue;
      for (const auto& e : fs::directory_iterator(unit.path())) {
        if (e.is_regular_file() && StageOfWorkFile().count(e.path().filename().string())) {
          products.push_back("work/" + name + "/" + e.path().filename().string());
        }
      }
    }
  }
  for (const char* name : {"measurements.csv", "summary.json", "iso20685.json", "iso20685.md"}) {
    if (fs::is_regular_file(root / "results" / name)) products.push_back(std::string("results/") + name);
  }
  std::sort(products.begin(), products.end());
  return products;
}

std::vector<ProductDifference> CompareStudies(const std::string& study, const std::string& recomputed) {
  std::set<std::string> all;
  for (const std::string& p : ListProducts(study)) all.insert(p);
  for (const std::string& p : ListProducts(recomputed)) all.insert(p);
  std::vector<ProductDifference> differences;
  for (const std::string& p : all) {
    const fs::path a = fs::path(study) / p, b = fs::path(recomputed) / p;
    ProductDifference d;
    d.path = p;
    std::string key;
    Locate(p, &d.stage, &d.unit, &key);
    if (!fs::exists(a)) {
      d.reason = "missing from the study; the recomputation made it";
    } else if (!fs::exists(b)) {
      d.reason = "the recomputation did not make it (the stage failed there, or the study holds an output of a "
                 "capture no longer in captures/)";
    } else if (ComparableBytes(a, p) != ComparableBytes(b, p)) {
      d.reason = Reason(study, recomputed, key);
    } else {
      continue;
    }
    differences.push_back(d);
  }
  return differences;
}

std::vector<std::string> ListPartialLeftovers(const std::string& study) {
  std::vector<std::string> left;
  for (const char* top : {"work", "calibration", "results"}) {
    const fs::path dir = fs::path(study) / top;
    if (!fs::is_directory(dir)) continue;
    for (const auto& e : fs::recursive_directory_iterator(dir)) {
      if (e.is_regular_file() && IsPartialOutputName(e.path().filename().string())) {
        left.push_back(fs::relative(e.path(), study).string());
      }
    }
  }
  std::sort(left.begin(), left.end());
  return left;
}

void PrepareRecomputation(const std::string& study, const std::string& scratch, const std::string& bin_dir,
                          const std::string& farm_mk) {
  const fs::path from(study), to(scratch);
  if (!fs::is_regular_file(from / "Makefile")) throw InputError::At((from / "Makefile").string(), "", "not a study");
  fs::create_directories(to / "captures");
  fs::create_directories(to / "truth");
  for (const auto& e : fs::directory_iterator(from / "captures")) {
    if (e.path().extension() == ".h5" && !IsPartialOutputName(e.path().filename().string())) {
      Link(e.path(), to / "captures" / e.path().filename());
    }
  }
  if (fs::is_directory(from / "truth")) {
    for (const auto& e : fs::directory_iterator(from / "truth")) {
      if (e.is_directory()) Link(e.path(), to / "truth" / e.path().filename());
    }
  }
  for (const char* name : {"options.mk", "subjects.csv", "target.json", "rig.json", "template/body_template.ply",
                           "template/body_template.json"}) {
    if (!fs::exists(from / name)) continue;
    fs::create_directories((to / name).parent_path());
    WriteFileAtomically((to / name).string(), ReadFileToString((from / name).string()));
  }
  WriteFileAtomically((to / "Makefile").string(),
                      fmt::format("# polescan-verify's recomputation of {}\nPOLESCAN_BIN := {}\ninclude {}\n",
                                  fs::absolute(from).string(), bin_dir, farm_mk));
}

}  // namespace polescan::farm
