// polescan-calibrate RANGE.h5 --target TARGET.json --out calibration/SESSION.json
// [--truth DIR] [--colmap DIR]: the rig's extrinsics from a decoded capture
// of the calibration cylinder (src/polescan/calib/rig_calibration.h):
// equation 1 per rangefinder, then one bundle adjustment over all of them.
// Prints the paper's Table 1 before and after, per-rangefinder residuals,
// and with --truth (a simulated capture's truth folder) the pose errors.
//
// polescan-calibrate --intrinsics BOARD1.h5 BOARD2.h5 ... --rangefinder ID
// --target BOARD.json --out intrinsics.json: camera (and, with both projector
// axes coded, projector and camera_from_projector) intrinsics of one
// rangefinder from decoded captures of a ChArUco board
// (src/polescan/calib/board_calibration.h).
#include <filesystem>
#include <iostream>
#include <map>

#include <fmt/format.h>

#include "polescan/bundle/range_bundle.h"
#include "polescan/bundle/truth_bundle.h"
#include "polescan/calib/board_calibration.h"
#include "polescan/calib/calib_options_json.h"
#include "polescan/calib/calibration_file.h"
#include "polescan/calib/rig_calibration.h"
#include "polescan/rig/calibration.h"
#include "polescan/util/atomic_file.h"
#include "polescan/util/error.h"
#include "polescan/util/json.h"
#include "polescan/util/provenance.h"
#include "polescan/util/sha256.h"
#include "tools/common/cli.h"

namespace {

using namespace polescan;

// True world_from_camera per rangefinder, in the target's frame.
std::map<std::string, Rigid3d> ReadTruePoses(const std::string& dir) {
  const std::string json_path = (std::filesystem::path(dir) / "truth.json").string();
  const JsonDocument doc = JsonDocument::Load(json_path);
  const Rigid3d world_from_target = RigidFromJson(doc.root()["subject"]["world_from_target"]);
  std::map<std::string, Rigid3d> out;
  for (const RangefinderTruth& t : ReadRangeTruth((std::filesystem::path(dir) / "range_truth.h5").string())) {
    out[t.id] = world_from_target.Inverse() * t.world_from_camera;
  }
  return out;
}

nlohmann::json DisagreementRowJson(const DisagreementRow& row) {
  return {{"points", row.points}, {"mean_mm", cli::StatisticOver(row.points, row.mean_mm)},
          {"sd_mm", cli::StatisticOver(row.points, row.sd_mm)}, {"max_mm", cli::StatisticOver(row.points, row.max_mm)}};
}

nlohmann::json DisagreementTableJson(const DisagreementTable& table) {
  nlohmann::json json = DisagreementRowJson(table.total);
  json["pairs"] = nlohmann::json::array();
  for (const DisagreementRow& row : table.pairs) {
    nlohmann::json pair = DisagreementRowJson(row);
    pair["a"] = row.a;
    pair["b"] = row.b;
    json["pairs"].push_back(pair);
  }
  return json;
}

nlohmann::json LensJson(const CameraModel& model) {
  return {{"fx", model.fx}, {"fy", model.fy}, {"cx", model.cx}, {"cy", model.cy}, {"k1", model.distortion[0]},
          {"k2", model.distortion[1]}};
}

void PrintTable(const char* title, const DisagreementTable& t) {
  std::cout << fmt::format("{}: {} points measured by two rangefinders, disagreement mean {:.3f} mm, s.d. {:.3f} mm, "
                           "max {:.3f} mm\n",
                           title, t.total.points, t.total.mean_mm, t.total.sd_mm, t.total.max_mm);
}

int RunIntrinsics(const std::vector<std::string>& paths, const std::string& id, const std::string& target_path,
                  const std::string& out_path, cli::RunSummary* run) {
  if (id.empty()) throw InputError("--intrinsics needs --rangefinder");
  const CharucoBoardSpec board = LoadBoardTarget(target_path);
  std::vector<BoardView> views;
  RangeImage factory;
  Provenance provenance = Provenance::ForTool("polescan-calibrate");
  provenance.AddInput("target", target_path);
  const BoardCalibrationOptions options;
  provenance.options = {{"intrinsics", true}, {"rangefinder", id}, {"board_calibration", ToJson(options)}};
  for (const std::string& path : paths) {
    const RangeBundle range = ReadRangeBundle(path);
    const int k = range.FindRangefinder(id);
    if (k < 0) throw InputError(path + ": /rangefinders: no rangefinder " + id);
    const RangeImage& image = range.rangefinders[std::size_t(k)];
    if (factory.id.empty()) factory = image;
    views.push_back(MeasureCharucoBoard(image, board, options));
    views.back().id = std::filesystem::path(path).filename().string();
    provenance.AddInput("board", path);
  }
  const BoardProcamCalibration c =
      CalibrateProcam(views, {factory.camera.width, factory.camera.height},
                      {factory.projector.lens.width, factory.projector.lens.height}, options);
  WriteFileAtomically(out_path, IntrinsicsJson(c, factory, views, provenance).dump(2) + "\n");
  run->RecordProvenance(provenance);
  run->AddOutput("intrinsics", out_path);
  nlohmann::json& figures = run->figures();
  figures = {{"board_views", paths.size()}, {"views_used", c.views}, {"corners", c.corners},
             {"camera_rms_px", c.camera_rms_px}, {"camera", LensJson(c.camera)},
             {"factory_camera", LensJson(factory.camera)}, {"has_projector", c.has_projector}};
  if (c.has_projector) {
    const Rigid3d d = c.camera_from_projector.Inverse() * factory.camera_from_projector;
    figures["projector"] = LensJson(c.projector);
    figures["factory_projector"] = LensJson(factory.projector.lens);
    figures["projector_corners"] = c.projector_corners;
    figures["projector_rms_px"] = c.projector_rms_px;
    figures["stereo_rms_px"] = c.stereo_rms_px;
    figures["camera_from_projector_from_factory_deg"] = d.RotationAngle() * 180 / M_PI;
    figures["camera_from_projector_from_factory_mm"] =
        (c.camera_from_projector.translation - factory.camera_from_projector.translation).norm();
  }
  const auto lens = [](const char* what, const CameraModel& m, const CameraModel& f) {
    std::cout << fmt::format("  {:<9} fx {:.2f} fy {:.2f} cx {:.2f} cy {:.2f} k1 {:.4f} k2 {:.4f}   (factory {:.2f} {:.2f} "
                             "{:.2f} {:.2f} {:.4f} {:.4f})\n",
                             what, m.fx, m.fy, m.cx, m.cy, m.distortion[0], m.distortion[1], f.fx, f.fy, f.cx, f.cy,
                             f.distortion[0], f.distortion[1]);
  };
  std::cout << fmt::format("{} board views of {} -> {}: {} used, {} corners, camera RMS {:.3f} px\n", paths.size(), id,
                           out_path, c.views, c.corners, c.camera_rms_px);
  lens("camera", c.camera, factory.camera);
  if (c.has_projector) {
    lens("projector", c.projector, factory.projector.lens);
    const Rigid3d d = c.camera_from_projector.Inverse() * factory.camera_from_projector;
    std::cout << fmt::format("  projector RMS {:.3f} px, stereo {:.3f} px; camera_from_projector {:.3f} deg and {:.2f} mm "
                             "from the factory's\n",
                             c.projector_rms_px, c.stereo_rms_px, d.RotationAngle() * 180 / M_PI,
                             (c.camera_from_projector.translation - factory.camera_from_projector.translation).norm());
  } else {
    std::cout << "  projector not calibrated: too few corners decoded in both projector axes (a laser slit scanner "
                 "codes one)\n";
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  cli::Tool tool("calibrate", "Calibrate the rig from a decoded capture of the cylinder target.");
  CLI::App& app = tool.app();
  std::vector<std::string> range_paths;
  std::string target_path, out_path, truth_dir, colmap_dir, rangefinder;
  bool intrinsics = false;
  RigCalibrationOptions options;
  bool no_bundle_adjustment = false, tables = false;
  app.add_option("RANGE", range_paths, "range bundle of the cylinder capture (.h5, from polescan-decode); with "
                 "--intrinsics, those of the board captures")->required();
  app.add_flag("--intrinsics", intrinsics, "calibrate one rangefinder's intrinsics from board captures instead");
  app.add_option("--rangefinder", rangefinder, "--intrinsics: the rangefinder the boards were held in front of");
  app.add_option("--target", target_path, "target description (.json, format/calibration.md)")->required();
  app.add_option("--out", out_path, "calibration file to write (.json)")->required();
  app.add_option("--truth", truth_dir, "a simulated capture's truth folder: report every pose's error against it");
  app.add_option("--colmap", colmap_dir, "also write the calibrated rig as a COLMAP text model into this folder");
  app.add_option("--min-corners", options.min_corners, "fewest consistent corners a rangefinder must show");
  app.add_option("--sigma-px", options.sigma_px, "weight of the corner reprojection term: its standard deviation, px");
  app.add_option("--sigma-point-mm", options.sigma_point_mm, "... of a corner's 3D measurement, mm");
  app.add_option("--sigma-shared-mm", options.sigma_shared_mm, "... of two rangefinders' measurements of a corner, mm");
  app.add_option("--sigma-surface-mm", options.sigma_surface_mm, "... of a range point on the cylinder, mm");
  app.add_flag("--no-bundle-adjustment", no_bundle_adjustment, "stop at the least-squares poses (equation 1)");
  app.add_flag("--pairs", tables, "print Table 1 per pair of rangefinders");
  return tool.Run(argc, argv, [&] {
    if (intrinsics) return RunIntrinsics(range_paths, rangefinder, target_path, out_path, &tool.summary());
    if (range_paths.size() != 1) throw InputError("give one range bundle of the cylinder (or --intrinsics with boards)");
    const std::string& range_path = range_paths[0];
    options.bundle_adjust = !no_bundle_adjustment;
    std::string why;
    if (!options.Check(&why)) throw InputError("options: " + why);
    const CylinderTarget target = LoadCylinderTarget(target_path);
    std::map<std::string, Rigid3d> truth;
    if (!truth_dir.empty()) truth = ReadTruePoses(truth_dir);
    const RangeBundle range = ReadRangeBundle(range_path);
    RigCalibration c = CalibrateRig(range, range_path, target, options);
    c.source_range = std::filesystem::path(range_path).filename().string();
    c.source_range_sha256 = Sha256OfFile(range_path);
    Provenance provenance = Provenance::ForTool("polescan-calibrate");
    provenance.AddInput("range", range_path);
    provenance.AddInput("target", target_path);
    provenance.options = ToJson(options);
    std::vector<PoseError> errors;
    DisagreementTable at_truth;
    if (!truth.empty()) {
      errors = PoseErrors(c, truth);
      std::vector<Rigid3d> poses;
      for (const RangefinderCalibration& r : c.rangefinders) {
        const auto it = truth.find(r.id);
        if (it == truth.end()) throw InputError(truth_dir + ": range_truth.h5: no rangefinder " + r.id);
        poses.push_back(it->second);
      }
      at_truth = Disagreement(c, poses);
    }
    const nlohmann::json json = CalibrationJson(c, range, provenance, truth.empty() ? nullptr : &errors);
    // The COLMAP model first: its writer refuses what COLMAP cannot hold (skew) before writing anything.
    if (!colmap_dir.empty()) WriteColmapTextModel(colmap_dir, CalibrationColmapModel(c, range));
    WriteFileAtomically(out_path, json.dump(2) + "\n");
    cli::RunSummary& run = tool.summary();
    run.RecordProvenance(provenance);
    run.AddOutput("calibration", out_path);
    if (!colmap_dir.empty()) run.AddOutput("colmap", colmap_dir);
    run.AddStageSeconds("detect_and_least_squares", c.detect_s);
    run.AddStageSeconds("bundle_adjustment", c.bundle_adjust_s);
    nlohmann::json& figures = run.figures();
    figures = {{"rangefinders", c.rangefinders.size()},
               {"solver",
                {{"run", c.solver.run}, {"solves", c.solver.solves}, {"iterations", c.solver.iterations},
                 {"residual_blocks", c.solver.residual_blocks}, {"dropped_observations", c.solver.dropped_observations},
                 {"initial_cost", c.solver.initial_cost}, {"final_cost", c.solver.final_cost},
                 {"termination", c.solver.termination}}},
               {"views", nlohmann::json::array()},
               {"table1", {{"least_squares", DisagreementTableJson(c.least_squares_table)},
                           {"bundle_adjusted", DisagreementTableJson(c.bundle_adjusted_table)}}}};
    for (const RangefinderCalibration& r : c.rangefinders) {
      figures["views"].push_back({{"id", r.id}, {"markers_found", r.markers_found},
                                  {"corners_from_markers", r.corners_from_markers},
                                  {"corners_detected", r.corners_detected}, {"corners_measured", r.corners_measured},
                                  {"corners_inlier", r.corners_inlier}, {"corners_used", r.corners_used},
                                  {"surface_points", r.surface_points},
                                  {"least_squares_rms_mm", r.least_squares_rms_mm},
                                  {"reprojection_rms_px", r.reprojection_rms_px}, {"point_rms_mm", r.point_rms_mm},
                                  {"surface_rms_mm", r.surface_rms_mm}});
    }
    if (!truth.empty()) {
      figures["table1"]["true_poses"] = DisagreementTableJson(at_truth);
      figures["pose_errors"] = nlohmann::json::array();
      for (const PoseError& e : errors) {
        figures["pose_errors"].push_back({{"id", e.id}, {"least_squares_deg", e.least_squares_deg},
                                          {"least_squares_mm", e.least_squares_mm},
                                          {"bundle_adjusted_deg", e.bundle_adjusted_deg},
                                          {"bundle_adjusted_mm", e.bundle_adjusted_mm}});
      }
    }

    std::cout << fmt::format("{} -> {}: {} rangefinders; detection and equation 1 {:.2f} s, bundle adjustment {:.2f} s "
                             "({} solves, {} iterations, {} residual blocks, {} observations dropped, {})\n",
                             range_path, out_path, c.rangefinders.size(), c.detect_s, c.bundle_adjust_s,
                             c.solver.solves, c.solver.iterations, c.solver.residual_blocks,
                             c.solver.dropped_observations, c.solver.termination);
    std::cout << "  rangefinder  markers  corners (markers/pose/3D/eq.1/used)  surface px   eq.1 RMS mm  reproj px  "
                 "3D mm  surface mm\n";
    for (const RangefinderCalibration& r : c.rangefinders) {
      std::cout << fmt::format("  {:<10} {:>8}   {:>5} {:>5} {:>5} {:>5} {:>5}            {:>8}   {:>11.3f}  {:>9.3f}  "
                               "{:>5.3f}  {:>10.3f}\n",
                               r.id, r.markers_found, r.corners_from_markers, r.corners_detected, r.corners_measured,
                               r.corners_inlier, r.corners_used, r.surface_points, r.least_squares_rms_mm,
                               r.reprojection_rms_px, r.point_rms_mm, r.surface_rms_mm);
    }
    PrintTable("Table 1, least squares (equation 1)", c.least_squares_table);
    PrintTable("Table 1, bundle adjusted", c.bundle_adjusted_table);
    if (!truth.empty()) PrintTable("Table 1, true poses (the measurement's own floor)", at_truth);
    if (tables) {
      for (std::size_t k = 0; k < c.bundle_adjusted_table.pairs.size(); ++k) {
        const DisagreementRow& a = c.least_squares_table.pairs[k];
        const DisagreementRow& b = c.bundle_adjusted_table.pairs[k];
        std::cout << fmt::format("  {:<6} {:<6} {:>4} points  least squares {:.3f} +- {:.3f} mm  adjusted {:.3f} +- {:.3f} mm\n",
                                 b.a, b.b, b.points, a.mean_mm, a.sd_mm, b.mean_mm, b.sd_mm);
      }
    }
    if (!errors.empty()) {
      std::cout << "pose error against the truth (rotation deg, camera centre mm):\n"
                   "  rangefinder   least squares        bundle adjusted\n";
      for (const PoseError& e : errors) {
        std::cout << fmt::format("  {:<10}  {:>7.4f} {:>7.3f}      {:>7.4f} {:>7.3f}\n", e.id, e.least_squares_deg,
                                 e.least_squares_mm, e.bundle_adjusted_deg, e.bundle_adjusted_mm);
      }
    }
    return 0;
  });
}
