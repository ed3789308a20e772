// polescan-measure: body measurements of a fitted scan (docs/measurements.md).
//
//   polescan-measure work/S1/fit.ply --scan work/S1/cloud.ply --out work/S1/measurements.json --csv m.csv
//       [--landmarks work/S1/fit.json] [--sex female] [--truth truth/S1]
//
// Girths are taken around the scan's own points in the measuring plane, over
// the fitted body only where the scan has a hole (fit/fit_measurements.h);
// the planes, contours and landmarks come from the fit (polescan-fit-model).
#include <algorithm>
#include <filesystem>
#include <iostream>
#include <sstream>

#include <fmt/format.h>

#include "polescan/fit/fit_measurements.h"
#include "polescan/measure/body_measurements.h"
#include "polescan/measure/landmarks_json.h"
#include "polescan/mesh/mesh_io.h"
#include "polescan/mesh/point_cloud.h"
#include "polescan/util/atomic_file.h"
#include "polescan/util/error.h"
#include "polescan/util/json.h"
#include "polescan/util/provenance.h"
#include "polescan/util/timer.h"
#include "tools/common/cli.h"

namespace polescan {
namespace {

// A measurement row of the output, with its truth when one was given.
struct Measurement : ScanMeasurement {
  bool has_truth = false;
  double truth_mm = 0;
};

Landmarks ReadFitLandmarks(const std::string& path) {
  const JsonDocument doc = JsonDocument::Load(path);
  const JsonField root = doc.root();
  if (root["format_name"].String() != "polescan-fit") root["format_name"].Fail("expected \"polescan-fit\"");
  return LandmarksFromJson(root["landmarks_mm"]);
}

std::string Csv(const std::vector<Measurement>& ms) {
  std::ostringstream out;
  out << "measurement,value_mm,source,scan_fraction" << (ms.empty() || !ms[0].has_truth ? "" : ",truth_mm,error_mm")
      << "\n";
  for (const Measurement& m : ms) {
    out << fmt::format("{},{:.2f},{},{:.3f}", m.key, m.value_mm, m.source, m.scan_fraction);
    if (m.has_truth) out << fmt::format(",{:.2f},{:.2f}", m.truth_mm, m.value_mm - m.truth_mm);
    out << "\n";
  }
  return out.str();
}

}  // namespace
}  // namespace polescan

int main(int argc, char** argv) {
  using namespace polescan;
  cli::Tool tool("measure", "Body measurements of a fitted scan: girths on the scan, the fit only over holes.");
  CLI::App& app = tool.app();
  std::string fit_path, scan_path, out_path, csv_path, landmarks_path, truth_dir, sex_text = "male";
  app.add_option("FIT", fit_path, "the fitted body (polescan-fit-model --out)")->required();
  app.add_option("--scan", scan_path, "the subject's cloud the fit was made from")->required();
  app.add_option("--out", out_path, "measurements (JSON)")->required();
  app.add_option("--csv", csv_path, "the same as CSV");
  app.add_option("--landmarks", landmarks_path, "the fit's landmarks (polescan-fit-model --landmarks; default FIT with .json)");
  app.add_option("--sex", sex_text, "male or female: which measurements apply (default male)")
      ->check(CLI::IsMember({"male", "female"}));
  app.add_option("--truth", truth_dir, "a simulated capture's truth folder: each measurement against the true one");
  return tool.Run(argc, argv, [&] {
    const Sex sex = SexFromString(sex_text, "--sex");
    if (landmarks_path.empty()) landmarks_path = std::filesystem::path(fit_path).replace_extension(".json").string();
    cli::RunSummary& run = tool.summary();
    const Stopwatch stopwatch;
    const TriangleMesh fit = ReadPly(fit_path);
    if (fit.vertex_labels.size() != fit.vertices.size()) throw InputError::At(fit_path, "label", "missing (not a fit)");
    Landmarks landmarks = ReadFitLandmarks(landmarks_path);
    if (sex == Sex::kFemale) AddWomansLandmarks(fit, &landmarks);
    const PointCloud scan = ReadCloudPly(scan_path);
    std::vector<Measurement> measurements;
    for (ScanMeasurement& m : MeasureFittedScan(fit, landmarks, scan, sex)) measurements.push_back({std::move(m)});
    const double seconds = stopwatch.Seconds();
    if (!truth_dir.empty()) {
      const std::string truth_path = (std::filesystem::path(truth_dir) / "truth.json").string();
      const JsonDocument doc = JsonDocument::Load(truth_path);
      const JsonField subject = doc.root()["subject"];
      if (!subject.Has("measurements_mm")) {
        throw InputError::At(truth_path, "subject.measurements_mm", "missing (not a generated body)");
      }
      const JsonField truth = subject["measurements_mm"];
      for (Measurement& m : measurements) {
        if (!truth.Has(m.key)) continue;
        m.has_truth = true;
        m.truth_mm = truth[m.key].Number();
      }
    }
    std::cout << "  measurement          value (mm)  source     on scan" << (truth_dir.empty() ? "" : "   truth (mm)  error (mm)")
              << "\n";
    nlohmann::json rows = nlohmann::json::array();
    for (const Measurement& m : measurements) {
      std::cout << fmt::format("  {:<20} {:>10.1f}  {:<9} {:>6.0f}%", m.key, m.value_mm, m.source, 100 * m.scan_fraction);
      if (m.has_truth) std::cout << fmt::format("   {:>10.1f}  {:>+10.2f}", m.truth_mm, m.value_mm - m.truth_mm);
      std::cout << "\n";
      nlohmann::json row = {{"measurement", m.key}, {"value_mm", m.value_mm}, {"source", m.source},
                            {"scan_fraction", m.scan_fraction}, {"fit_mm", m.fit_mm}};
      if (m.has_truth) row["truth_mm"] = m.truth_mm, row["error_mm"] = m.value_mm - m.truth_mm;
      rows.push_back(row);
    }
    Provenance provenance = Provenance::ForTool("polescan-measure");
    provenance.AddInput("fit", fit_path);
    provenance.AddInput("landmarks", landmarks_path);
    provenance.AddInput("scan", scan_path);
    if (!truth_dir.empty()) provenance.AddInput("truth", (std::filesystem::path(truth_dir) / "truth.json").string());
    provenance.options = {{"sex", sex_text}};
    const nlohmann::json document = {{"format_name", "polescan-measurements"}, {"format_version", "1.0.0"},
                                     {"sex", sex_text}, {"measurements", rows}, {"provenance", provenance.ToJson()}};
    WriteFileAtomically(out_path, document.dump(1) + "\n");
    run.AddOutput("measurements", out_path);
    if (!csv_path.empty()) {
      WriteFileAtomically(csv_path, Csv(measurements));
      run.AddOutput("csv", csv_path);
    }
    run.RecordProvenance(provenance);
    run.AddStageSeconds("measure", seconds);
    run.figures() = {{"measurements", rows}};
    return 0;
  });
}
