#include "tools/common/summary.h"

#include <sys/resource.h>

#include "polescan/util/atomic_file.h"
#include "polescan/util/version.h"

namespace polescan::cli {

RunSummary::RunSummary(std::string tool) : tool_(std::move(tool)) {}

void RunSummary::RecordProvenance(const Provenance& provenance) {
  const nlohmann::json record = provenance.ToJson();
  inputs_ = record.value("inputs", nlohmann::json::array());
  options_ = provenance.options;
}

void RunSummary::AddInput(const std::string& role, const std::string& path) {
  inputs_.push_back({{"role", role}, {"path", path}});
}

void RunSummary::AddOutput(const std::string& role, const std::string& path) {
  outputs_.push_back({{"role", role}, {"path", path}});
}

void RunSummary::AddStageSeconds(const std::string& stage, double seconds) { stage_seconds_[stage] = seconds; }

nlohmann::json RunSummary::ToJson(double total_seconds) const {
  const Provenance build = Provenance::ForTool(tool_);
  nlohmann::json wall_seconds = stage_seconds_;
  wall_seconds["total"] = total_seconds;
  return {{"summary_format", kSummaryFormatVersion},
          {"tool", tool_},
          {"version", build.version},
          {"git_revision", build.git_revision},
          {"inputs", inputs_},
          {"options", options_},
          {"outputs", outputs_},
          {"wall_seconds", wall_seconds},
          {"peak_rss_mb", PeakResidentMegabytes()},
          {"figures", figures_}};
}

void RunSummary::Write(const std::string& path, double total_seconds) const {
  WriteFileAtomically(path, ToJson(total_seconds).dump(2) + "\n");
}

double PeakResidentMegabytes() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return double(usage.ru_maxrss) / 1024.0;  // Linux reports kibibytes
}

}  // namespace polescan::cli
