#include "polescan/farm/results.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "polescan/farm/stage_runner.h"
#include "polescan/farm/study.h"
#include "polescan/measure/iso20685.h"
#include "polescan/util/atomic_file.h"
#include "polescan/util/error.h"
#include "polescan/util/statistics.h"
#include "polescan/util/version.h"

namespace fs = std::filesystem;

namespace polescan::farm {
namespace {


std::string CsvField(const std::string& text) {
  if (text.find_first_of(",\"\n") == std::string::npos) return text;
  std::string quoted = "\"";
  for (char c : text) quoted += c == '"' ? std::string("\"\"") : std::string(1, c);
  return quoted + "\"";
}

struct SubjectRow {
  CaptureInfo info;
  std::string status;  // "ok", "failed", "incomplete"
  std::map<std::string, double> values;
  std::map<std::string, double> errors;
};

}  // namespace

StudyResults WriteStudyResults() {
  StudyResults results;
  std::vector<std::string> stems;
  if (fs::is_directory("captures")) {
    for (const auto& entry : fs::directory_iterator("captures")) {
      const fs::path p = entry.path();
      if (p.extension() == ".h5" && !IsPartialOutputName(p.filename().string())) stems.push_back(p.stem().string());
    }
  }
  std::sort(stems.begin(), stems.end());
  results.captures = int(stems.size());

  std::vector<SubjectRow> rows;
  std::map<std::string, std::string> calibration_of_session;  // session -> capture stem
  std::vector<CaptureInfo> infos;
  for (const std::string& stem : stems) {
    nlohmann::json meta;
    CaptureInfo info;
    if (!IsSafeName(stem) || !ReadRecord("work/" + stem + "/.farm/meta.json", &meta)) {
      info.stem = stem;
      info.error = IsSafeName(stem) ? "captures/" + stem + ".h5: not planned (run make)"
                                    : "captures/" + stem + ".h5: the file name is not one the farm can use";
    } else {
      info = CaptureInfo::FromJson(meta);
    }
    infos.push_back(info);
    if (info.error.empty() && info.kind == "calibration-target") calibration_of_session[info.session_id] = stem;
  }

  std::vector<std::string> measurement_order;
  std::map<std::string, std::vector<double>> errors_by_measurement;
  std::map<std::string, std::vector<double>> seconds_by_stage, rss_by_stage;
  auto gather_run = [&](const std::string& path) {
    nlohmann::json run;
    if (!ReadRecord(path, &run)) return;
    seconds_by_stage[run.value("stage", "")].push_back(run.value("seconds", 0.0));
    rss_by_stage[run.value("stage", "")].push_back(run.value("max_rss_mb", 0.0));
  };
  std::map<std::string, bool> session_failed;
  for (const auto& [session, stem] : calibration_of_session) {
    StageFailure failure;
    gather_run("work/" + stem + "/.farm/decode.run.json");
    gather_run("work/sessions/" + session + "/.farm/calibrate.run.json");
    if (ReadStageFailure("work/" + stem + "/.farm/decode.failed", &failure) ||
        ReadStageFailure("work/sessions/" + session + "/.farm/calibrate.failed", &failure)) {
      results.failures.push_back({"captures/" + stem + ".h5", failure.stage, failure.line});
      session_failed[session] = true;
    }
  }
  for (const CaptureInfo& info : infos) {
    const std::string capture = "captures/" + info.stem + ".h5";
    if (!info.error.empty()) {
      results.failures.push_back({capture, "plan", info.error});
      continue;
    }
    if (info.kind != "subject") continue;
    ++results.subjects;
    SubjectRow row{info, "incomplete", {}, {}};
    const std::string farm = "work/" + info.stem + "/.farm/";
    StageFailure failure;
    bool failed = false;
    for (const std::string& stage : StageNames()) {
      if (stage == "calibrate") {
        StageFailure session_failure;
        if (!calibration_of_session.count(info.session_id) &&
            ReadStageFailure("work/sessions/" + info.session_id + "/.farm/calibrate.failed", &session_failure)) {
          results.failures.push_back({capture, "calibrate", session_failure.line});
          failed = true;
        } else if (session_failed[info.session_id]) {
          results.failures.push_back({capture, "calibrate",
                                      fmt::format("the calibration of session {} failed", info.session_id)});
          failed = true;
        }
        if (failed) break;
        continue;
      }
      gather_run(farm + stage + ".run.json");
      if (ReadStageFailure(farm + stage + ".failed", &failure)) {
        results.failures.push_back({capture, stage, failure.line});
        failed = true;
        break;
      }
    }
    nlohmann::json measurements;
    if (failed) {
      row.status = "failed";
    } else if (fs::exists(farm + "measure.key") && ReadRecord("work/" + info.stem + "/measurements.json", &measurements)) {
      row.status = "ok";
      for (const nlohmann::json& m : measurements["measurements"]) {
        const std::string key = m["measurement"];
        if (std::find(measurement_order.begin(), measurement_order.end(), key) == measurement_order.end()) {
          measurement_order.push_back(key);
        }
        row.values[key] = m["value_mm"];
        if (m.contains("error_mm")) {
          row.errors[key] = m["error_mm"];
          errors_by_measurement[key].push_back(m["error_mm"]);
        }
      }
    }
    results.completed += row.status == "ok";
    results.incomplete += row.status == "incomplete";
    rows.push_back(std::move(row));
  }

  // measurements.csv
  std::ostringstream csv;
  csv << "capture,subject_id,session_id,sex,status";
  for (const std::string& m : measurement_order) csv << "," << m << "_mm";
  csv << "\n";
  for (const SubjectRow& row : rows) {
    csv << CsvField(row.info.stem) << "," << CsvField(row.info.subject_id) << "," << CsvField(row.info.session_id)
        << "," << row.info.sex << "," << row.status;
    for (const std::string& m : measurement_order) {
      const auto it = row.values.find(m);
      csv << "," << (it == row.values.end() ? std::string() : fmt::format("{:.2f}", it->second));
    }
    csv << "\n";
  }
  WriteIfChanged("results/measurements.csv", csv.str());

  // iso20685.json and .md
  nlohmann::json iso = nlohmann::json::array();
  std::ostringstream md;
  int judged = 0, passed = 0;
  if (!errors_by_measurement.empty()) {
    md << "# ISO 20685-1: scan-derived measurements against the truth\n\n"
       << "The 95 % confidence interval of the mean error (scan-derived minus truth) must lie within +- the maximum "
          "allowable error.\n\n"
       << "| measurement | N | mean error mm | SD mm | 95 % CI of the mean mm | allowed mm | verdict |\n"
       << "|---|---|---|---|---|---|---|\n";
    for (const std::string& m : measurement_order) {
      const auto it = errors_by_measurement.find(m);
      const auto allowed = Iso20685AllowableErrorMm(m);
      if (it == errors_by_measurement.end() || !allowed) continue;
      const IsoVerdict v = Iso20685Verdict(it->second, *allowed);
      const std::string verdict = !v.enough ? "too few" : v.pass ? "pass" : "FAIL";
      ++judged;
      passed += v.pass;
      iso.push_back({{"measurement", m}, {"n", v.n}, {"mean_error_mm", v.mean_mm}, {"sd_mm", v.sd_mm},
                     {"ci95_mm", {v.ci_low_mm, v.ci_high_mm}}, {"allowed_mm", v.allowed_mm}, {"verdict", verdict}});
      md << fmt::format("| {} | {} | {:+.2f} | {:.2f} | [{:+.2f}, {:+.2f}] | {:g} | {} |\n", m, v.n, v.mean_mm, v.sd_mm,
                        v.ci_low_mm, v.ci_high_mm, v.allowed_mm, verdict);
    }
    md << fmt::format("\n{} of {} measurements pass.\n", passed, judged);
    const nlohmann::json iso_doc = {{"format_name", "polescan-iso20685"}, {"format_version", "1.0.0"},
                                    {"measurements", iso}, {"passed", passed}, {"judged", judged}};
    WriteIfChanged("results/iso20685.json", iso_doc.dump(1) + "\n");
    WriteIfChanged("results/iso20685.md", md.str());
  } else {
    std::error_code ec;
    fs::remove("results/iso20685.json", ec);
    fs::remove("results/iso20685.md", ec);
  }

  // summary.json
  nlohmann::json failures = nlohmann::json::array();
  for (const StudyFailure& f : results.failures) {
    failures.push_back({{"capture", f.capture}, {"stage", f.stage}, {"line", f.line}});
  }
  nlohmann::json stages = nlohmann::json::object();
  for (const std::string& stage : StageNames()) {
    auto it = seconds_by_stage.find(stage);
    if (it == seconds_by_stage.end()) continue;
    std::vector<double> s = it->second;
    double total = 0;
    for (double x : s) total += x;
    stages[stage] = {{"runs", s.size()}, {"seconds_total", total}, {"seconds_median", Percentile(s, 0.5)},
                     {"seconds_max", *std::max_element(s.begin(), s.end())},
                     {"peak_mb", *std::max_element(rss_by_stage[stage].begin(), rss_by_stage[stage].end())}};
  }
  const nlohmann::json summary = {
      {"format_name", "polescan-study-summary"},
      {"format_version", "1.0.0"},
      {"polescan", fmt::format("{} ({})", Version(), GitRevision())},
      {"captures", results.captures},
      {"subjects", results.subjects},
      {"completed", results.completed},
      {"incomplete", results.incomplete},
      {"failed", results.failures.size()},
      {"failures", failures},
      {"iso20685", errors_by_measurement.empty() ? nlohmann::json(nullptr)
                                                 : nlohmann::json{{"passed", passed}, {"judged", judged}}},
      {"timing", {{"note", "the last run of each stage's outputs (wall seconds, peak resident MB); the only "
                           "part of the results that differs between runs"},
                  {"stages", stages}}}};
  WriteIfChanged("results/summary.json", summary.dump(1) + "\n");
  return results;
}

}  // namespace polescan::farm
