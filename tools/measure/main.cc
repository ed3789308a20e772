// polescan-measure: body measurements of a fitted scan (docs/measurements.md).
//
//   polescan-measure work/S1/fit.ply --scan work/S1/cloud.ply --out work/S1/measurements.json --csv m.csv
//       [--landmarks work/S1/fit.json] [--sex female] [--truth truth/S1]
//
// Girths are taken around the scan's own points in the measuring plane, over
// the fitted body only where the scan has a hole (measure/scan_girth.h); the
// planes, contours and landmarks come from the fit (polescan-fit-model).
#include <algorithm>
#include <filesystem>
#include <iostream>
#include <sstream>

#include <fmt/format.h>

#include "polescan/fit/body_template.h"
#include "polescan/measure/body_measurements.h"
#include "polescan/measure/landmarks_json.h"
#include "polescan/measure/scan_girth.h"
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

struct Measurement {
  std::string key;
  double value_mm = 0;
  std::string source;        // "scan", "fit" or "scan+fit"
  double scan_fraction = 0;  // girths: share of the tape over scan points; others: 1 scan, 0 fit
  double fit_mm = 0;         // the same definition on the fitted body alone
  bool has_truth = false;
  double truth_mm = 0;
};

Landmarks ReadFitLandmarks(const std::string& path) {
  const JsonDocument doc = JsonDocument::Load(path);
  const JsonField root = doc.root();
  if (root["format_name"].String() != "polescan-fit") root["format_name"].Fail("expected \"polescan-fit\"");
  return LandmarksFromJson(root["landmarks_mm"]);
}

// The inframammary folds of a fit (women's under-bust level): the front-most
// points of its under_bust curve on either side of the midline.
void AddFoldsFromCurve(const TriangleMesh& fit, const Landmarks& landmarks, Landmarks* out) {
  if (fit.vertex_curves.size() != fit.vertices.size()) throw InputError("fit: curves: missing (not a fitted template)");
  const Eigen::Vector3d left_axis = (RequireLandmark(landmarks, kLandmarkAcromionLeft) -
                                     RequireLandmark(landmarks, kLandmarkAcromionRight)).normalized();
  const Eigen::Vector3d forward = left_axis.cross(Eigen::Vector3d::UnitZ()) * -1.0;
  const Eigen::Vector3d mid = RequireLandmark(landmarks, kLandmarkCrotch);
  std::optional<Eigen::Vector3d> best[2];
  for (int v = 0; v < fit.num_vertices(); ++v) {
    if (!(fit.vertex_curves[std::size_t(v)] >> kCurveUnderBust & 1u)) continue;
    const Eigen::Vector3d& p = fit.vertices[std::size_t(v)];
    const int side = (p - mid).dot(left_axis) > 0 ? 0 : 1;
    // In front of the chest point's side: the most forward point at least 40 mm off the midline.
    if (std::abs((p - mid).dot(left_axis)) < 40) continue;
    if (!best[side] || p.dot(forward) > best[side]->dot(forward)) best[side] = p;
  }
  if (!best[0] || !best[1]) throw InputError("fit: curve under_bust: no front points on both sides");
  (*out)[kLandmarkInframammaryFoldLeft] = *best[0];
  (*out)[kLandmarkInframammaryFoldRight] = *best[1];
}

std::vector<Measurement> Measure(const TriangleMesh& fit, const Landmarks& landmarks, const PointCloud& scan, Sex sex) {
  const BodyMeasurements on_fit = MeasureBody(fit, landmarks, BodyMeasurementKeys(sex));
  std::vector<Measurement> out;
  for (const std::string& key : BodyMeasurementKeys(sex)) {
    Measurement m;
    m.key = key;
    m.value_mm = on_fit.values_mm.at(key);
    m.fit_mm = m.value_mm;
    m.source = "fit";
    const auto girth = on_fit.girths.find(key);
    if (girth != on_fit.girths.end()) {
      const ScanGirth tape = GirthOnScan(girth->second, scan);
      if (tape.scan_points > 0) {
        m.value_mm = tape.girth_mm;
        m.scan_fraction = tape.scan_fraction;
        m.source = tape.fit_points > 0 ? "scan+fit" : "scan";
      }
    } else if (key == kStature) {
      // The scan's highest point when the scan reaches as high as the fit.
      double top = -1e300;
      for (const Eigen::Vector3f& p : scan.positions) top = std::max(top, double(p.z()));
      if (top >= m.value_mm - 2.0) {
        m.value_mm = top;
        m.source = "scan";
        m.scan_fraction = 1;
      }
    }
    out.push_back(m);
  }
  return out;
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
    if (sex == Sex::kFemale) {
      AddFoldsFromCurve(fit, landmarks, &landmarks);
      // A woman's chest (bust) girth passes over her bust points, which the fit finds on the surface.
      for (const char* side : {"left", "right"}) {
        const auto bust = landmarks.find(std::string("bust_point_") + side);
        if (bust != landmarks.end()) landmarks[std::string("chest_point_") + side] = bust->second;
      }
    }
    const PointCloud scan = ReadCloudPly(scan_path);
    std::vector<Measurement> measurements = Measure(fit, landmarks, scan, sex);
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
