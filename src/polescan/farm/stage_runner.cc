#include "polescan/farm/stage_runner.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <ostream>

#include <fmt/format.h>

#include "polescan/farm/process.h"
#include "polescan/util/atomic_file.h"
#include "polescan/util/error.h"

namespace fs = std::filesystem;

namespace polescan::farm {
namespace {


void RemoveIfPresent(const std::string& path) {
  std::error_code ec;
  fs::remove(path, ec);
}

// Removes the outputs and what a killed earlier run of the tool left beside them.
void RemoveOutputs(const StagePlan& plan) {
  for (const std::string& output : plan.outputs) {
    RemoveIfPresent(output);
    const fs::path dir = fs::path(output).parent_path();
    const std::string prefix = "." + fs::path(output).filename().string();
    std::error_code ec;
    for (const auto& entry : fs::directory_iterator(dir.empty() ? "." : dir, ec)) {
      const std::string name = entry.path().filename().string();
      if (name.rfind(prefix, 0) == 0 && IsPartialOutputName(name)) RemoveIfPresent(entry.path().string());
    }
  }
}

bool AllExist(const std::vector<std::string>& paths) {
  for (const std::string& path : paths) {
    if (!fs::is_regular_file(path)) return false;
  }
  return true;
}

void Touch(const std::string& path) { ::utimensat(AT_FDCWD, path.c_str(), nullptr, 0); }

void WriteFailure(const StagePlan& plan, const std::string& line, int exit_code, const nlohmann::json& key) {
  const nlohmann::json record = {{"stage", plan.stage}, {"unit", plan.unit}, {"line", line},
                                 {"exit_code", exit_code}, {"deterministic", exit_code == 2}, {"key", key}};
  WriteFileAtomically(plan.FailurePath(), record.dump(1) + "\n");
}

// The first `name` on PATH (a site's srun may live anywhere); InputError when none.
std::string FindInPath(const std::string& name) {
  const char* path = std::getenv("PATH");
  std::string dirs = path ? path : "/usr/bin:/bin";
  std::size_t begin = 0;
  while (begin <= dirs.size()) {
    const std::size_t end = std::min(dirs.find(':', begin), dirs.size());
    const fs::path candidate = fs::path(dirs.substr(begin, end - begin)) / name;
    if (end > begin && ::access(candidate.c_str(), X_OK) == 0) return candidate.string();
    begin = end + 1;
  }
  throw InputError(name + ": not found on PATH (SLURM=1 needs Slurm's srun)");
}

std::string Label(const StagePlan& plan) { return fmt::format("{} {}", plan.unit, plan.stage); }

}  // namespace

bool ReadStageFailure(const std::string& path, StageFailure* failure) {
  nlohmann::json json;
  if (!ReadRecord(path, &json)) return false;
  failure->stage = json.value("stage", "");
  failure->unit = json.value("unit", "");
  failure->line = json.value("line", "");
  failure->exit_code = json.value("exit_code", -1);
  failure->deterministic = json.value("deterministic", false);
  return true;
}

StageOutcome RunStage(const StagePlan& plan, const RunOptions& options, const HashCache& cache, std::ostream& out) {
  fs::create_directories(plan.record_dir);
  // 1. An earlier stage failed: nothing to do but drop what is stale.
  for (const StageInput& input : plan.inputs) {
    if (input.from_stage && !fs::exists(input.path)) {
      RemoveIfPresent(plan.KeyPath());
      RemoveIfPresent(plan.FailurePath());
      RemoveOutputs(plan);
      return StageOutcome::kSkipped;
    }
  }
  nlohmann::json key;
  std::string problem = plan.problem;
  if (problem.empty()) {
    try {
      key = StageKey(plan, options.bin_dir, cache);
    } catch (const InputError& e) {
      problem = e.what();
    }
  }
  if (!problem.empty()) {
    RemoveIfPresent(plan.KeyPath());
    RemoveOutputs(plan);
    WriteFailure(plan, problem, 2, nullptr);
    out << fmt::format("polescan-farm: {} FAILED: {}\n", Label(plan), problem) << std::flush;
    return StageOutcome::kFailed;
  }
  // 2. Up to date by content.
  nlohmann::json stored;
  if (AllExist(plan.outputs) && ReadRecord(plan.KeyPath(), &stored) && stored == key) {
    for (const std::string& output : plan.outputs) Touch(output);
    return StageOutcome::kUpToDate;
  }
  // 3. Failed before on this very input.
  nlohmann::json failed;
  if (ReadRecord(plan.FailurePath(), &failed) && failed.value("deterministic", false) && failed["key"] == key) {
    out << fmt::format("polescan-farm: {} FAILED (before, same inputs): {}\n", Label(plan),
                       failed.value("line", "")) << std::flush;
    return StageOutcome::kFailedBefore;
  }
  // 4. Run.
  RemoveIfPresent(plan.KeyPath());
  RemoveIfPresent(plan.FailurePath());
  RemoveIfPresent(plan.RunPath());
  RemoveOutputs(plan);
  for (const std::string& output : plan.outputs) {
    const fs::path dir = fs::path(output).parent_path();
    if (!dir.empty()) fs::create_directories(dir);
  }
  fs::create_directories(fs::path(plan.log_stem).parent_path());
  const std::string log = plan.log_stem + ".log", err = plan.log_stem + ".err";
  RemoveIfPresent(log);
  RemoveIfPresent(err);
  std::vector<std::string> tool = {options.bin_dir + "/" + plan.tool};
  tool.insert(tool.end(), plan.arguments.begin(), plan.arguments.end());
  tool.insert(tool.end(), {"--threads", std::to_string(options.threads)});
  const int nice = plan.beside_mesh ? options.beside_mesh_nice : 0;
  ProcessResult result;
  std::string line;
  if (!options.slurm) {
    result = RunProcess(tool, log, err, nice);
  } else {
    // srun exits 0 when a node failure killed its job (../shared/SLURM.md): the
    // job step writes a status file, and its absence is the failure.
    const std::string status = plan.record_dir + "/" + plan.stage + ".status.json";
    RemoveIfPresent(status);
    std::vector<std::string> srun = {FindInPath("srun"), "--quiet", "-n1", "-c" + std::to_string(options.threads),
                                     "--input=none", "--job-name=polescan-" + plan.stage};
    srun.insert(srun.end(), options.srun_flags.begin(), options.srun_flags.end());
    srun.insert(srun.end(), {options.bin_dir + "/polescan-farm", "exec", "--status", status, "--stdout", log,
                             "--stderr", err, "--nice", std::to_string(nice), "--"});
    srun.insert(srun.end(), tool.begin(), tool.end());
    const ProcessResult srun_result = RunProcess(srun, "", plan.log_stem + ".srun.err");
    nlohmann::json status_json;
    if (ReadRecord(status, &status_json)) {
      result = ProcessResult::FromJson(status_json);
    } else {
      result = srun_result;
      if (result.ok()) result.exit_code = 1;
      line = fmt::format("srun {} but the job step left no status (node failure?); see {}.srun.err",
                         srun_result.Describe(), plan.log_stem);
    }
    RemoveIfPresent(status);
  }
  if (result.ok() && AllExist(plan.outputs)) {
    const nlohmann::json run = {{"stage", plan.stage}, {"unit", plan.unit}, {"seconds", result.seconds},
                                {"max_rss_mb", result.max_rss_mb}, {"threads", options.threads},
                                {"slurm", options.slurm}};
    WriteFileAtomically(plan.RunPath(), run.dump(1) + "\n");
    WriteFileAtomically(plan.KeyPath(), key.dump(1) + "\n");
    out << fmt::format("polescan-farm: {} {:.1f} s, {:.0f} MB\n", Label(plan), result.seconds, result.max_rss_mb)
        << std::flush;
    return StageOutcome::kRan;
  }
  if (line.empty()) {
    const std::string last = LastLine(err);
    line = result.ok() ? fmt::format("{} exited 0 without writing its outputs", plan.tool)
                       : fmt::format("{} ({})", last.empty() ? plan.tool + " failed" : last, result.Describe());
  }
  RemoveOutputs(plan);
  WriteFailure(plan, line, result.ok() ? 1 : result.exit_code, key);
  out << fmt::format("polescan-farm: {} FAILED: {} (logs: {}.log, .err)\n", Label(plan), line, plan.log_stem)
      << std::flush;
  return StageOutcome::kFailed;
}

}  // namespace polescan::farm
