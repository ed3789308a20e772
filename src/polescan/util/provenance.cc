#include "polescan/util/provenance.h"

#include "polescan/util/sha256.h"
#include "polescan/util/version.h"

namespace polescan {

Provenance Provenance::ForTool(const std::string& tool) {
  Provenance p;
  p.tool = tool;
  p.version = Version();
  p.git_revision = GitRevision();
  return p;
}

void Provenance::AddInput(const std::string& role, const std::string& path) {
  inputs.push_back({role, path, Sha256OfFile(path)});
}

nlohmann::json Provenance::ToJson() const {
  nlohmann::json inputs_json = nlohmann::json::array();
  for (const InputRecord& input : inputs) {
    inputs_json.push_back({{"role", input.role}, {"path", input.path}, {"sha256", input.sha256}});
  }
  return {{"tool", tool}, {"version", version}, {"git_revision", git_revision}, {"options", options},
          {"inputs", inputs_json}};
}

Provenance Provenance::FromJson(const nlohmann::json& json) {
  Provenance p;
  p.tool = json.value("tool", "");
  p.version = json.value("version", "");
  p.git_revision = json.value("git_revision", "");
  p.options = json.value("options", nlohmann::json::object());
  for (const auto& input : json.value("inputs", nlohmann::json::array())) {
    p.inputs.push_back({input.value("role", ""), input.value("path", ""), input.value("sha256", "")});
  }
  return p;
}

}  // namespace polescan
