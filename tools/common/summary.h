// --summary FILE.json: what one run of a tool did, as numbers
// (format/summary.md, format/summary.schema.json).
//
//   {"summary_format": "1.0.0", "tool": "polescan-fuse", "version": "0.4.0", "git_revision": "...",
//    "inputs": [{"role": "range", "path": "...", "sha256": "..."}], "options": {...},
//    "outputs": [{"role": "cloud", "path": "..."}],
//    "wall_seconds": {"total": 4.2, "sway_correction": 0.8}, "peak_rss_mb": 812.5,
//    "figures": {...}}
//
// The tool fills inputs and options from the provenance it records, names
// its outputs, and puts the figures it prints into figures() (the same
// values, as numbers). cli::Tool::Run writes the file, atomically, only when
// the run succeeds: a failed run leaves nothing at that path.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "polescan/util/provenance.h"

namespace polescan::cli {

// The version of format/summary.md a summary follows.
inline constexpr const char* kSummaryFormatVersion = "1.0.0";

class RunSummary {
 public:
  explicit RunSummary(std::string tool);
  // Inputs (role, path, sha256) and options as the output's provenance records them.
  void RecordProvenance(const Provenance& provenance);
  // An input without a provenance record (a file a tool only reads and describes).
  void AddInput(const std::string& role, const std::string& path);
  void AddOutput(const std::string& role, const std::string& path);
  // Wall-clock seconds of one stage of the run (the total is added on writing).
  void AddStageSeconds(const std::string& stage, double seconds);
  nlohmann::json& figures() { return figures_; }

  // The whole document with the run's total time and peak memory.
  nlohmann::json ToJson(double total_seconds) const;
  void Write(const std::string& path, double total_seconds) const;

 private:
  std::string tool_;
  nlohmann::json inputs_ = nlohmann::json::array();
  nlohmann::json options_ = nlohmann::json::object();
  nlohmann::json outputs_ = nlohmann::json::array();
  nlohmann::json stage_seconds_ = nlohmann::json::object();
  nlohmann::json figures_ = nlohmann::json::object();
};

// The process's peak resident set so far, MiB (getrusage ru_maxrss).
double PeakResidentMegabytes();

// A statistic (mean, RMS, a percentile) over `count` values: null when there
// are none, never a number made up for an empty set.
inline nlohmann::json StatisticOver(long long count, double value) {
  return count > 0 ? nlohmann::json(value) : nlohmann::json();
}

}  // namespace polescan::cli
