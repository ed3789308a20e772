// polescan-verify STUDY: recompute every stage of a study from its archived
// inputs in a scratch folder and list each product that differs, byte for
// byte, with its stage and the reason the records show (src/polescan/farm/verify.h).
//
//   polescan-verify studies/2026-booth [--jobs 2] [--scratch /tmp/v] [--keep]
//
// Exit 0: every product identical; 3: differences or leftovers (listed); 2: not a study.
#include <stdlib.h>

#include <filesystem>
#include <iostream>

#include <fmt/format.h>

#include "polescan/farm/process.h"
#include "polescan/farm/verify.h"
#include "polescan/util/error.h"
#include "tools/common/cli.h"

namespace fs = std::filesystem;

int main(int argc, char** argv) {
  using namespace polescan;
  cli::Tool tool("verify", "Recompute a study from its archived inputs; list every product that differs, and why.");
  tool.SkipHugePageStart();
  CLI::App& app = tool.app();
  std::string study, scratch;
  int jobs = 2;
  bool keep = false;
  app.add_option("STUDY", study, "the study folder (polescan-farm init)")->required();
  app.add_option("--scratch", scratch, "where to recompute (default: a new folder under $TMPDIR or /tmp)");
  app.add_option("--jobs", jobs, "make -j for the recomputation")->check(CLI::Range(1, 1024));
  app.add_flag("--keep", keep, "keep the scratch folder");
  return tool.Run(argc, argv, [&] {
    if (!fs::is_regular_file(fs::path(study) / "Makefile")) {
      throw InputError::At((fs::path(study) / "Makefile").string(), "", "missing: not a study");
    }
    if (scratch.empty()) {
      const char* tmp = std::getenv("TMPDIR");
      std::string pattern = std::string(tmp && *tmp ? tmp : "/tmp") + "/polescan-verify-XXXXXX";
      if (!::mkdtemp(pattern.data())) throw InternalError("cannot create a scratch folder in " + pattern);
      scratch = pattern;
    } else if (fs::exists(scratch) && !fs::is_empty(scratch)) {
      throw InputError::At(scratch, "", "--scratch must be a new or empty folder");
    }
    const std::string bin_dir = fs::canonical("/proc/self/exe").parent_path().string();
    farm::PrepareRecomputation(study, scratch, bin_dir, POLESCAN_SOURCE_DIR "/scripts/farm.mk");
    std::cout << fmt::format("polescan-verify: recomputing {} in {} (make -j{})\n", study, scratch, jobs)
              << std::flush;
    const std::string log = scratch + "/verify-make.log";
    const farm::ProcessResult make =
        farm::RunProcess({"/usr/bin/make", "-C", scratch, "-j" + std::to_string(jobs)}, log, log);
    tool.summary().AddStageSeconds("recompute", make.seconds);
    std::cout << fmt::format("polescan-verify: recomputed in {:.1f} s (make {}; log {})\n", make.seconds,
                             make.Describe(), log);
    const std::vector<farm::ProductDifference> differences = farm::CompareStudies(study, scratch);
    const std::vector<std::string> leftovers = farm::ListPartialLeftovers(study);
    const std::size_t products = farm::ListProducts(study).size();
    for (const farm::ProductDifference& d : differences) {
      std::cout << fmt::format("DIFFERS {} (stage {}, {}): {}\n", d.path, d.stage, d.unit, d.reason);
    }
    for (const std::string& l : leftovers) std::cout << fmt::format("LEFTOVER {}: a killed run's partial file\n", l);
    std::cout << fmt::format("polescan-verify: {} products, {} differ, {} leftovers\n", products, differences.size(),
                             leftovers.size());
    nlohmann::json listed = nlohmann::json::array();
    for (const farm::ProductDifference& d : differences) {
      listed.push_back({{"path", d.path}, {"stage", d.stage}, {"unit", d.unit}, {"reason", d.reason}});
    }
    tool.summary().figures() = {{"products", products}, {"differ", differences.size()}, {"leftovers", leftovers},
                                {"differences", listed}};
    tool.summary().AddInput("study", study);
    if (!keep) fs::remove_all(scratch);
    return differences.empty() && leftovers.empty() ? cli::kExitOk : 3;
  });
}
