// polescan-farm: a study folder processed by make (format/study.md, docs/farm.md).
//
//   polescan-farm init STUDY [--rig RIG.json] [--target TARGET.json]   then: make -C STUDY -j N [SLURM=1]
//
// The other subcommands are what the study's Makefile (scripts/farm.mk) runs,
// always in the study's root:
//   meta STEM            work/STEM/.farm/meta.{json,mk}: the capture's kind, session and sex
//   flags STAGE WORDS..  work/.farm/flags/STAGE: the stage's options, rewritten only when they change
//   stage STAGE ...      one stage of one subject or session (stage_runner.h)
//   exec --status F -- CMD  runs CMD and writes its exit, time and memory to F (inside a Slurm job step)
//   results              results/: measurements.csv, summary.json, iso20685.{json,md}
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include <fmt/format.h>

#include "polescan/farm/hash_cache.h"
#include "polescan/farm/process.h"
#include "polescan/farm/results.h"
#include "polescan/farm/stage_runner.h"
#include "polescan/farm/study.h"
#include "polescan/util/atomic_file.h"
#include "polescan/util/error.h"
#include "polescan/util/version.h"
#include "tools/common/cli.h"

namespace fs = std::filesystem;

namespace polescan {
namespace {

std::string BinDir() { return fs::canonical("/proc/self/exe").parent_path().string(); }

void CopyInto(const std::string& from, const std::string& to) {
  if (!fs::is_regular_file(from)) throw InputError::At(from, "", "cannot be read (missing)");
  WriteFileAtomically(to, ReadFileToString(from));
}

const char* kOptionsMk = R"(# The study's output-affecting options: extra command-line flags of each stage
# (see each tool's --help). A change rebuilds exactly the stages it affects and
# what depends on them. Flags are split at whitespace; they may not name files
# (the farm tracks only the inputs it knows). The same variables may be given
# on make's command line: make FUSE_FLAGS="--merge-cell-mm 2.5".
DECODE_FLAGS ?=
CALIBRATE_FLAGS ?=
FUSE_FLAGS ?=
POISSON_FLAGS ?=
FIT_FLAGS ?=
MEASURE_FLAGS ?=
)";

int Init(const std::string& study, const std::string& rig, const std::string& target, const std::string& templ,
         bool force) {
  if (fs::exists(fs::path(study) / "Makefile") && !force) {
    throw InputError::At((fs::path(study) / "Makefile").string(), "", "the study exists (--force writes it again)");
  }
  for (const char* dir : {"captures", "calibration", "truth", "work", "results", "template"}) {
    fs::create_directories(fs::path(study) / dir);
  }
  CopyInto(rig, (fs::path(study) / "rig.json").string());
  CopyInto(target, (fs::path(study) / "target.json").string());
  const fs::path templ_json = fs::path(templ).replace_extension(".json");
  CopyInto(templ, (fs::path(study) / "template" / "body_template.ply").string());
  CopyInto(templ_json.string(), (fs::path(study) / "template" / "body_template.json").string());
  if (!fs::exists(fs::path(study) / "options.mk")) {
    WriteFileAtomically((fs::path(study) / "options.mk").string(), kOptionsMk);
  }
  if (!fs::exists(fs::path(study) / "subjects.csv")) {
    WriteFileAtomically((fs::path(study) / "subjects.csv").string(), "subject_id,sex\n");
  }
  const std::string makefile = fmt::format(
      "# A polescan study (format/study.md), written by polescan-farm init, polescan {} ({}).\n"
      "# make -j N processes every capture in captures/; make SLURM=1 runs the stages through srun.\n"
      "POLESCAN_BIN ?= {}\n"
      "include {}\n",
      Version(), GitRevision(), BinDir(), fs::path(POLESCAN_SOURCE_DIR "/scripts/farm.mk").string());
  WriteFileAtomically((fs::path(study) / "Makefile").string(), makefile);
  std::cout << fmt::format("{}: a study (rig {}). Put capture bundles in {}/captures/ (one calibration capture per "
                           "session), a row per subject in {}/subjects.csv, then: make -C {} -j N\n",
                           study, rig, study, study, study);
  return cli::kExitOk;
}

int Meta(const std::string& stem) {
  // A malformed subjects.csv is every capture's failure (one line naming the
  // file and line), not make's: the other files of the study stay as they are.
  farm::CaptureInfo info;
  try {
    info = farm::ReadCaptureInfo(stem, farm::ReadSubjectsCsv("subjects.csv"));
  } catch (const InputError& e) {
    info.stem = stem;
    info.error = e.what();
  }
  const std::string dir = "work/" + stem + "/.farm/";
  farm::WriteIfChanged(dir + "meta.json", info.ToJson().dump(1) + "\n");
  farm::WriteIfChanged(dir + "meta.mk", info.Makefile());
  if (!info.error.empty()) std::cout << "polescan-farm: " << info.error << "\n";
  return cli::kExitOk;
}

}  // namespace
}  // namespace polescan

int main(int argc, char** argv) {
  using namespace polescan;
  cli::Tool tool("farm", "A study folder processed by make: init writes it; make -C STUDY -j N runs it.");
  tool.SkipHugePageStart();
  CLI::App& app = tool.app();
  app.require_subcommand(1);
  // The common options (--threads, --summary, ...) may follow the subcommand's.
  app.fallthrough();

  CLI::App* init = app.add_subcommand("init", "Write a study folder: layout, Makefile, rig, target, template");
  std::string study, rig = POLESCAN_SOURCE_DIR "/datasets/rigs/yamauchi2007.json",
                     target = POLESCAN_SOURCE_DIR "/datasets/targets/yamauchi2007-cylinder.json",
                     templ = POLESCAN_SOURCE_DIR "/datasets/templates/body_template.ply";
  bool force = false;
  init->add_option("STUDY", study, "the study folder (created)")->required();
  init->add_option("--rig", rig, "the rig description the study's captures are taken with (copied to rig.json)");
  init->add_option("--target", target, "the calibration target description (copied to target.json)");
  init->add_option("--template", templ, "the body template, PLY beside its JSON (copied to template/)");
  init->add_flag("--force", force, "write the Makefile, rig, target and template again in an existing study");

  CLI::App* meta = app.add_subcommand("meta", "(make) a capture's kind, session and sex: work/STEM/.farm/meta.*");
  std::string stem;
  meta->add_option("STEM", stem, "captures/STEM.h5")->required();

  CLI::App* flags = app.add_subcommand("flags", "(make) work/.farm/flags/STAGE, rewritten only when it changes");
  std::string stage;
  std::vector<std::string> words;
  flags->add_option("STAGE", stage, "the stage")->required();
  flags->add_option("WORDS", words, "its flags");

  CLI::App* run_stage = app.add_subcommand("stage", "(make) one stage of one subject or session");
  farm::StageRequest request;
  farm::RunOptions run_options;
  std::string slurm_flags;
  run_stage->add_option("STAGE", request.stage, "decode, calibrate, fuse, poisson, fit or measure")->required();
  run_stage->add_option("--capture", request.stem, "the capture's stem (every stage but calibrate)");
  run_stage->add_option("--session", request.session, "the session (calibrate, fuse)");
  run_stage->add_option("--calibration-captures", request.calibration_stems,
                        "calibrate: the session's calibration capture stems (exactly one is needed)");
  run_stage->add_option("--sex", request.sex, "measure: the subject's sex from subjects.csv");
  run_stage->add_option("--tool-threads", run_options.threads, "--threads of the tool")->check(CLI::Range(1, 1024));
  run_stage->add_flag("--slurm", run_options.slurm, "run the tool as a Slurm job step (srun)");
  run_stage->add_option("--srun-flags", slurm_flags, "extra srun options, split at whitespace");
  run_stage->add_option("--beside-mesh-nice", run_options.beside_mesh_nice,
                        "niceness added to fit and measure, which run beside poisson-mesh (0: none)")
      ->check(CLI::Range(0, 19));

  CLI::App* exec = app.add_subcommand("exec", "(srun) run a command, write its exit status, time and memory");
  std::string status_path, stdout_path, stderr_path;
  std::vector<std::string> command;
  exec->add_option("--status", status_path, "the status file (JSON)")->required();
  exec->add_option("--stdout", stdout_path, "the command's standard output");
  exec->add_option("--stderr", stderr_path, "the command's standard error");
  int exec_nice = 0;
  exec->add_option("--nice", exec_nice, "niceness added to the command")->check(CLI::Range(0, 19));
  exec->add_option("COMMAND", command, "the command, after --")->required();

  CLI::App* results = app.add_subcommand("results", "(make) gather results/ from every subject");

  return tool.Run(argc, argv, [&] {
    cli::RunSummary& summary = tool.summary();
    for (CLI::App* sub : app.get_subcommands()) summary.figures()["subcommand"] = sub->get_name();
    if (*init) {
      summary.AddOutput("study", study);
      return Init(study, rig, target, templ, force);
    }
    if (*meta) return Meta(stem);
    if (*flags) {
      std::string text;
      for (const std::string& w : words) text += (text.empty() ? "" : " ") + w;
      farm::WriteIfChanged("work/.farm/flags/" + stage, text + "\n");
      return cli::kExitOk;
    }
    if (*run_stage) {
      request.flags = farm::ReadFlags("work/.farm/flags/" + request.stage);
      std::istringstream split(slurm_flags);
      for (std::string w; split >> w;) run_options.srun_flags.push_back(w);
      run_options.bin_dir = BinDir();
      const farm::StagePlan plan = farm::PlanStage(request);
      const farm::StageOutcome outcome =
          farm::RunStage(plan, run_options, farm::HashCache("work/.farm/sha256"), std::cout);
      static const char* kOutcomes[] = {"ran", "up_to_date", "failed", "failed_before", "skipped"};
      summary.figures()["stage"] = plan.stage;
      summary.figures()["unit"] = plan.unit;
      summary.figures()["outcome"] = kOutcomes[int(outcome)];
      for (const std::string& output : plan.outputs) summary.AddOutput(plan.stage, output);
      return cli::kExitOk;
    }
    if (*exec) {
      const farm::ProcessResult r = farm::RunProcess(command, stdout_path, stderr_path, exec_nice);
      WriteFileAtomically(status_path, r.ToJson().dump() + "\n");
      summary.figures()["exit_code"] = r.exit_code;
      return r.ok() ? cli::kExitOk : (r.exit_code > 0 ? r.exit_code : cli::kExitInternal);
    }
    if (*results) {
      const farm::StudyResults r = farm::WriteStudyResults();
      summary.figures().update({{"captures", r.captures}, {"subjects", r.subjects}, {"completed", r.completed},
                                {"incomplete", r.incomplete}, {"failed", r.failures.size()}});
      for (const char* f : {"measurements.csv", "summary.json", "iso20685.json", "iso20685.md"}) {
        if (fs::exists(std::string("results/") + f)) summary.AddOutput("results", std::string("results/") + f);
      }
      std::cout << fmt::format("polescan-farm: {} subjects: {} measured, {} failed, {} not finished; results in "
                               "results/ (measurements.csv, summary.json{})\n",
                               r.subjects, r.completed, r.failures.size(), r.incomplete,
                               fs::exists("results/iso20685.md") ? ", iso20685.md" : "");
      for (const farm::StudyFailure& f : r.failures) {
        std::cout << fmt::format("polescan-farm: FAILED {} at {}: {}\n", f.capture, f.stage, f.line);
      }
      return r.failures.empty() && r.incomplete == 0 ? cli::kExitOk : 3;
    }
    return cli::kExitInternal;
  });
}
