// Child processes of the farm: a stage's tool (locally, or through srun),
// with its exit, wall time and peak memory, and work isolated in a child so
// that a crash in a reader (a corrupt bundle) cannot take the farm down.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace polescan::farm {

struct ProcessResult {
  int exit_code = -1;    // the child's exit status; -1 when it was killed by a signal
  int signal = 0;        // the signal that killed it, 0 when it exited
  double seconds = 0;    // wall time
  double max_rss_mb = 0; // peak resident memory of the child (and its waited-for children)

  bool ok() const { return exit_code == 0; }
  // "exit 2", "killed by signal 9 (Killed)"
  std::string Describe() const;
  nlohmann::json ToJson() const;
  static ProcessResult FromJson(const nlohmann::json& json);
};

// Runs argv[0] (a path) with stdin from /dev/null, stdout and stderr appended
// to the given files (created; an empty path discards the stream), `nice`
// added to its niceness (0 to 19). Throws InternalError when the process
// cannot be started.
ProcessResult RunProcess(const std::vector<std::string>& argv, const std::string& stdout_path,
                         const std::string& stderr_path, int nice = 0);

// Runs `work` in a forked child and returns what it returned; `*error` gets
// the child's one-line failure (its exception, or the signal that killed it)
// and the result is then empty.
std::string RunIsolated(const std::function<std::string()>& work, std::string* error);

// The last non-empty line of a text file, trimmed ("" when none).
std::string LastLine(const std::string& path);

}  // namespace polescan::farm
