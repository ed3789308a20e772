// What every polescan CLI shares: --help, --version, --threads, --log-level,
// --summary FILE.json (summary.h, format/summary.md), and the mapping of failures to exit codes:
//   0  success
//   1  internal failure (a bug, or an I/O failure such as a full disk)
//   2  bad input: a bad option, a missing or malformed file (the message names
//      the file and the field, dataset or option)
// A tool documents any further codes in its --help.
//
//   int main(int argc, char** argv) {
//     polescan::cli::Tool tool("inspect", "Summarise a bundle.");
//     std::string file;
//     tool.app().add_option("FILE", file)->required();
//     return tool.Run(argc, argv, [&] { ...; return 0; });
//   }
#pragma once

#include <functional>
#include <memory>
#include <string>

#include <CLI/CLI.hpp>

#include "tools/common/summary.h"

namespace polescan::cli {

constexpr int kExitOk = 0;
constexpr int kExitInternal = 1;
constexpr int kExitBadInput = 2;

class Tool {
 public:
  Tool(std::string name, const std::string& description);
  ~Tool();
  CLI::App& app() { return app_; }
  // Worker threads requested with --threads (0 = all cores).
  int threads() const { return threads_; }
  const std::string& name() const { return name_; }
  // What the run did, for --summary: the body fills it.
  RunSummary& summary() { return summary_; }
  // For a tool that only plans and starts others (polescan-farm, -verify):
  // no second start for huge pages (cli.cc), which costs about 13 ms a call.
  void SkipHugePageStart() { huge_page_start_ = false; }
  // Parses the command line, configures logging and the thread pool, runs
  // `body` and maps its exceptions to exit codes with one line on stderr.
  // With --summary, writes the summary when `body` returns kExitOk.
  int Run(int argc, char** argv, const std::function<int()>& body);

 private:
  [[noreturn]] static void Fail(std::string message, int code);
  std::string name_;
  CLI::App app_;
  int threads_ = 0;
  bool huge_page_start_ = true;
  std::string log_level_ = "info";
  std::string summary_path_;
  RunSummary summary_;
  struct ThreadLimit;
  std::unique_ptr<ThreadLimit> thread_limit_;
};

}  // namespace polescan::cli
