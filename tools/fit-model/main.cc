// polescan-fit-model: the body template fitted to a scan (src/polescan/fit/fit_model.h).
//
//   polescan-fit-model work/S1/cloud.ply --out work/S1/fit.ply --landmarks work/S1/fit.json [--truth truth/S1]
#include <algorithm>
#include <filesystem>
#include <iostream>

#include <fmt/format.h>

#include "polescan/fit/body_template.h"
#include "polescan/fit/fit_model.h"
#include "polescan/fit/fit_options_json.h"
#include "polescan/fit/fit_truth.h"
#include "polescan/fuse/cloud_truth.h"
#include "polescan/measure/landmarks_json.h"
#include "polescan/mesh/mesh_io.h"
#include "polescan/mesh/point_cloud.h"
#include "polescan/simulate/mesh_views.h"
#include "polescan/util/atomic_file.h"
#include "polescan/util/error.h"
#include "polescan/util/json.h"
#include "polescan/util/provenance.h"
#include "polescan/util/timer.h"
#include "polescan/util/version.h"
#include "tools/common/cli.h"

namespace polescan {
namespace {

// The generator's true landmarks (truth.json subject.landmarks_mm), moved to the slot's pose; none for other subjects.
Landmarks TrueLandmarks(const std::string& truth_dir, int slot) {
  const JsonDocument doc = JsonDocument::Load((std::filesystem::path(truth_dir) / "truth.json").string());
  Landmarks out;
  const JsonField subject = doc.root()["subject"];
  if (!subject.Has("landmarks_mm")) return out;
  const Rigid3d world_from_subject = TrueWorldFromSubjectAtSlot(truth_dir, slot);
  for (const auto& [name, p] : LandmarksFromJson(subject["landmarks_mm"])) out[name] = world_from_subject * p;
  return out;
}

void PrintFit(const FitResult& fit, double seconds) {
  std::cout << fmt::format("fit: {} vertices, scan top {:.1f} mm, placed at stature {:.1f} mm, facing ({:.3f}, {:.3f}); "
                           "shape space {:.2f} s, non-rigid {:.2f} s, in all {:.2f} s\n",
                           fit.mesh.num_vertices(), fit.frame.stature_mm, fit.stature_estimate_mm, fit.frame.forward.x(),
                           fit.frame.forward.y(),
                           fit.shape_seconds, fit.nonrigid_seconds, seconds);
  std::cout << "  region            vertices  supported  rms to scan (mm)\n";
  for (const RegionResidual& r : fit.regions) {
    std::cout << fmt::format("  {:<16} {:>9} {:>9.1f}% {:>12.2f}\n", r.region, r.vertices,
                             100.0 * r.supported / std::max(r.vertices, 1), r.rms_mm);
  }
}

}  // namespace
}  // namespace polescan

int main(int argc, char** argv) {
  using namespace polescan;
  cli::Tool tool("fit-model", "Fit the body template to a scan: regions, feature curves, landmarks, holes covered.");
  CLI::App& app = tool.app();
  std::string cloud_path, out_path, landmarks_path, truth_dir;
  std::string template_path = std::string(POLESCAN_SOURCE_DIR) + "/datasets/templates/body_template.ply";
  FitOptions options;
  app.add_option("CLOUD", cloud_path, "the subject's fused cloud (format/cloud.md)")->required();
  app.add_option("--out", out_path, "the fitted body (binary PLY: label, curves, support per vertex)")->required();
  app.add_option("--landmarks", landmarks_path, "landmarks, per-region residuals and provenance (JSON)");
  app.add_option("--template", template_path, "the body template (format/template.md; default the shipped one)");
  app.add_option("--truth", truth_dir, "a simulated capture's truth folder: the fit against the true surface");
  std::string options_path, image_path;
  app.add_option("--image", image_path, "draw the fit (PNG): regions in colour, holes the fit bridged in grey");
  app.add_option("--options", options_path, "fit options (JSON, the fields of FitOptions; absent ones keep their defaults)");
  return tool.Run(argc, argv, [&] {
    if (!options_path.empty()) FromJson(JsonDocument::Load(options_path).root(), &options);
    options.Check();
    cli::RunSummary& run = tool.summary();
    const Stopwatch stopwatch;
    const BodyTemplate body_template = ReadBodyTemplate(template_path);
    const PointCloud cloud = ReadCloudPly(cloud_path);
    const double read_seconds = stopwatch.Seconds();
    const FitResult fit = FitTemplate(body_template, cloud, options, cloud_path);
    const double fit_seconds = stopwatch.Seconds() - read_seconds;
    PrintFit(fit, fit_seconds);

    Provenance provenance = Provenance::ForTool("polescan-fit-model");
    provenance.AddInput("cloud", cloud_path);
    provenance.AddInput("template", template_path);
    provenance.options = ToJson(options);
    const int slot = RecordedReferenceSlot(cloud_path);
    nlohmann::json frame = {{"reference_slot", slot}};
    WritePly(out_path, fit.mesh, {true, "provenance " + CanonicalJson([&] {
                                          nlohmann::json p = provenance.ToJson();
                                          p["frame"] = frame;
                                          return p;
                                        }())});
    run.AddOutput("fit", out_path);
    if (!image_path.empty()) {
      WriteMeshViewsPng(image_path, fit.mesh, RegionFaceColours(fit.mesh), 3.0);
      run.AddOutput("image", image_path);
    }

    nlohmann::json figures = FitFiguresJson(fit);
    if (!truth_dir.empty()) {
      CheckTruthFolder(truth_dir);
      if (slot < 0) throw InputError::At(cloud_path, "header", "records no frame.reference_slot (not written by polescan-fuse)");
      const FitTruthReport truth =
          CompareFitWithTruth(fit, TrueSurfaceAtSlot(truth_dir, slot), TrueLandmarks(truth_dir, slot));
      PrintFitTruth(truth, std::cout);
      figures["truth"] = FitTruthJson(truth);
      provenance.AddInput("truth", (std::filesystem::path(truth_dir) / "truth.json").string());
    }
    if (!landmarks_path.empty()) {
      nlohmann::json out = figures;
      out["format_name"] = "polescan-fit";
      out["format_version"] = "1.0.0";
      out["provenance"] = provenance.ToJson();
      out["frame"] = frame;
      WriteFileAtomically(landmarks_path, out.dump(1) + "\n");
      run.AddOutput("landmarks", landmarks_path);
    }
    run.RecordProvenance(provenance);
    run.AddStageSeconds("read", read_seconds);
    run.AddStageSeconds("shape", fit.shape_seconds);
    run.AddStageSeconds("nonrigid", fit.nonrigid_seconds);
    run.figures() = figures;
    return 0;
  });
}
