// A study folder (format/study.md) as the farm sees it: its captures, the
// stages that turn each into results, and each stage's identity (the key:
// tool, version, arguments and the sha256 of every input). Every path here is
// relative to the study's root, where make runs, so that a study moved or
// restored elsewhere gives the same bytes.
//
//   StageRequest request{.stage = "fuse", .stem = "S0001", .session = "s1"};
//   const StagePlan plan = PlanStage(request);   // inputs, outputs, command
//   const nlohmann::json key = StageKey(plan, cache);
#pragma once

#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "polescan/farm/hash_cache.h"

namespace polescan::farm {

// The stages in the order a subject passes them; "calibrate" runs once per
// session on its calibration capture.
const std::vector<std::string>& StageNames();

// A capture file stem or a session id the farm can use as a folder and make
// name: 1-64 of [A-Za-z0-9._-], not starting with '.' or '-', and not "sessions".
bool IsSafeName(const std::string& name);

// What the farm knows of one capture bundle (work/<stem>/.farm/meta.json).
struct CaptureInfo {
  std::string stem;        // captures/<stem>.h5
  std::string error;       // non-empty: the capture cannot be processed (one line)
  std::string subject_id;
  std::string session_id;
  std::string kind;        // "subject" or "calibration-target"
  std::string sex;         // from subjects.csv; "" when it has no row for the subject

  nlohmann::json ToJson() const;
  static CaptureInfo FromJson(const nlohmann::json& json);
  // The make variables of the capture (KIND_<stem>, SESSION_<stem>, ...).
  std::string Makefile() const;
};

// Reads captures/<stem>.h5's metadata in an isolated child process (a crash
// in the reader is reported, not suffered) and the sex of its subject from
// `subjects` (subject id -> sex).
CaptureInfo ReadCaptureInfo(const std::string& stem, const std::map<std::string, std::string>& subjects);

// subjects.csv: a header "subject_id,sex" and a row per subject, sex "male" or
// "female". A missing file gives no rows. Throws InputError naming the file and line.
std::map<std::string, std::string> ReadSubjectsCsv(const std::string& path);

struct StageRequest {
  std::string stage;                         // one of StageNames()
  std::string stem;                          // the capture (every stage but calibrate)
  std::string session;                       // calibrate, fuse
  std::vector<std::string> calibration_stems;  // calibrate: the session's calibration captures
  std::string sex;                           // measure
  std::vector<std::string> flags;            // the stage's options from the study (options.mk)
};

struct StageInput {
  std::string role;
  std::string path;
  bool from_stage = false;  // made by an earlier stage (missing: that stage failed)
};

struct StagePlan {
  std::string stage;
  std::string unit;                    // the subject stem, or "session <id>"
  std::string tool;                    // "polescan-fuse"
  std::vector<std::string> arguments;  // after the tool; --threads is added when it runs
  std::vector<StageInput> inputs;
  std::vector<std::string> outputs;
  std::string record_dir;              // <stage>.key, .failed, .run.json
  std::string log_stem;                // <log_stem>.log (stdout), .err (stderr)
  std::string problem;                 // non-empty: the stage cannot run, why (one line)
  // fit and measure: they run beside poisson-mesh, the longest stage of a
  // subject, off its critical path (RunOptions::beside_mesh_nice).
  bool beside_mesh = false;

  std::string KeyPath() const { return record_dir + "/" + stage + ".key"; }
  std::string FailurePath() const { return record_dir + "/" + stage + ".failed"; }
  std::string RunPath() const { return record_dir + "/" + stage + ".run.json"; }
};

// The stage's inputs, outputs and command in the study's layout. Throws
// InputError for an unknown stage or an unsafe name.
StagePlan PlanStage(const StageRequest& request);

// The stage's identity: the tool and its version line (`tool --version` of
// bin_dir's executable), the arguments, and every input with its sha256.
// Throws InputError when an input or the tool is missing.
nlohmann::json StageKey(const StagePlan& plan, const std::string& bin_dir, const HashCache& cache);

// Whitespace-separated flags of a flags file (work/.farm/flags/<stage>).
std::vector<std::string> ReadFlags(const std::string& path);

// Reads a JSON record of the farm (a key, a failure, a run); false when the file
// is missing or damaged, which the farm treats alike: as no record.
bool ReadRecord(const std::string& path, nlohmann::json* json);

// Writes `contents` to `path` (atomically) only when it differs from what is
// there, so that make's timestamps change only with content. True when written.
bool WriteIfChanged(const std::string& path, const std::string& contents);

}  // namespace polescan::farm
