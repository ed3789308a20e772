// What every output records about how it was made: the tool and its version,
// the git revision, the output-affecting options, and the sha256 of each input.
// Thread counts and log levels are not options in this sense: they do not
// change the output, and recording them would break byte-identical re-runs.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace polescan {

struct InputRecord {
  std::string role;    // what the input is to the tool, "rig", "capture", "calibration"
  std::string path;    // as given on the command line
  std::string sha256;  // 64 lowercase hex digits of the file's bytes
};

struct Provenance {
  std::string tool;          // "polescan-acquire"
  std::string version;       // polescan version, "0.1.0"
  std::string git_revision;  // source revision the tool was built from
  nlohmann::json options = nlohmann::json::object();  // output-affecting options
  std::vector<InputRecord> inputs;

  // A record for `tool` at this build's version and revision.
  static Provenance ForTool(const std::string& tool);
  // Adds an input, hashing the file.
  void AddInput(const std::string& role, const std::string& path);
  nlohmann::json ToJson() const;
  static Provenance FromJson(const nlohmann::json& json);
};

}  // namespace polescan
