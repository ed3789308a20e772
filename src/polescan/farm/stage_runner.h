// Runs one stage of a study the way make asks for it (docs/farm.md):
//
//   1. an input that an earlier stage makes is missing: that stage failed;
//      this one removes its own stale outputs and reports nothing more;
//   2. every output exists and its key (work/<S>/.farm/<stage>.key) equals the
//      stage's key now: nothing runs; the outputs' times are refreshed so that
//      make sees them up to date (a touched, unchanged input rebuilds nothing);
//   3. the same key failed before with bad input (exit 2): the failure is
//      reported again without running the tool;
//   4. otherwise the key, the failure record and the outputs are removed, the
//      tool runs (through srun when asked), and on success the key is written
//      last, so that a run killed at any point leaves either no key or a key
//      with complete outputs.
//
// A failure is recorded (work/<S>/.farm/<stage>.failed, one line) and printed;
// RunStage still returns 0 so that make goes on with the other subjects, and
// `polescan-farm results` lists every failure.
#pragma once

#include <iosfwd>
#include <string>
#include <vector>

#include "polescan/farm/hash_cache.h"
#include "polescan/farm/study.h"

namespace polescan::farm {

struct RunOptions {
  std::string bin_dir;                  // where polescan-<tool> and polescan-farm are
  int threads = 1;                      // --threads of the tool
  bool slurm = false;                   // run the tool as a Slurm job step (srun)
  std::vector<std::string> srun_flags;  // extra srun options (partition, time limit)
  // The niceness added to the stages beside the mesh (StagePlan::beside_mesh),
  // so that with more threads than cores the mesh, which finishes a subject,
  // is not slowed by them; they take the cores its serial steps leave idle.
  int beside_mesh_nice = 0;
};

// What happened, for tests and the terminal.
enum class StageOutcome { kRan, kUpToDate, kFailed, kFailedBefore, kSkipped };

StageOutcome RunStage(const StagePlan& plan, const RunOptions& options, const HashCache& cache, std::ostream& out);

// The failure record of a stage (work/<S>/.farm/<stage>.failed).
struct StageFailure {
  std::string stage;
  std::string unit;
  std::string line;        // one line: the tool's last error line, or what the farm found
  int exit_code = -1;
  bool deterministic = false;  // bad input (exit 2): the same key fails the same way
};
bool ReadStageFailure(const std::string& path, StageFailure* failure);

}  // namespace polescan::farm
