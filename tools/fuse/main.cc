// polescan-fuse RANGE.h5 --calibration calibration/S.json --out work/X/cloud.ply
// [--truth DIR]: the range images of one capture as one world-frame,
// single-layer, oriented, coloured cloud (src/polescan/fuse/fuse.h,
// format/cloud.md). With --truth (a simulated capture's truth folder) it
// prints the cloud's distance to the true surface, its coverage and the
// thickness of its seams.
#include <filesystem>
#include <iostream>

#include <fmt/format.h>

#include "polescan/bundle/range_bundle.h"
#include "polescan/fuse/cloud_truth.h"
#include "polescan/fuse/fuse.h"
#include "polescan/fuse/fuse_options_json.h"
#include "polescan/rig/calibration.h"
#include "polescan/util/error.h"
#include "polescan/util/provenance.h"
#include "tools/common/cli.h"

int main(int argc, char** argv) {
  using namespace polescan;
  cli::Tool tool("fuse", "Fuse a range bundle's range images into one world-frame cloud (PLY).");
  CLI::App& app = tool.app();
  std::string range_path, calibration_path, out_path, truth_dir;
  FuseOptions options;
  bool no_sway = false, no_merge = false;
  app.add_option("RANGE", range_path, "range bundle (.h5, from polescan-decode)")->required();
  app.add_option("--calibration", calibration_path, "calibration of the rig (.json, from polescan-calibrate)")->required();
  app.add_option("--out", out_path, "cloud to write (.ply)")->required();
  app.add_option("--truth", truth_dir, "a simulated capture's truth folder: compare the cloud with the true surface");
  app.add_flag("--no-sway-correction", no_sway, "do not align the time slots to each other");
  app.add_flag("--no-merge", no_merge, "keep every view's points where views overlap (a multi-layer cloud)");
  app.add_option("--merge-cell-mm", options.merge_cell_mm, "overlap merging grid, mm");
  app.add_option("--free-space-margin-mm", options.free_space_margin_mm,
                 "drop points another rangefinder saw this far through (0: off)");
  app.add_option("--fragment-max-px", options.fragment_max_px,
                 "drop range-image fragments below this size that no other rangefinder confirms (0: off)");
  app.add_option("--max-incidence-deg", options.max_incidence_deg, "drop points seen more obliquely than this");
  return tool.Run(argc, argv, [&] {
    options.align_slots = !no_sway;
    options.merge_overlaps = !no_merge;
    std::string why;
    if (!options.Check(&why)) throw InputError("options: " + why);
    const CalibrationFile calibration = ReadCalibration(calibration_path);
    if (!truth_dir.empty()) CheckTruthFolder(truth_dir);
    const RangeBundle range = ReadRangeBundle(range_path);
    FuseReport report;
    const PointCloud cloud = FuseRangeImages(range, range_path, calibration, calibration_path, options, &report);
    Provenance provenance = Provenance::ForTool("polescan-fuse");
    provenance.AddInput("range", range_path);
    provenance.AddInput("calibration", calibration_path);
    provenance.options = ToJson(options);
    nlohmann::json header = provenance.ToJson();
    header["frame"] = {{"reference_slot", report.reference_slot}};  // format/cloud.md
    WriteCloudPly(out_path, cloud, "polescan " + CanonicalJson(header));
    cli::RunSummary& run = tool.summary();
    run.RecordProvenance(provenance);
    run.AddOutput("cloud", out_path);
    run.AddStageSeconds("fuse", report.seconds);
    run.AddStageSeconds("sway_correction", report.sway_seconds);
    nlohmann::json& figures = run.figures();
    figures["points"] = cloud.size();
    figures["rangefinders"] = range.rangefinders.size();
    figures["reference_slot"] = report.reference_slot;
    figures["views"] = nlohmann::json::array();
    for (const FuseViewReport& v : report.views) {
      figures["views"].push_back({{"id", v.id}, {"time_slot", v.time_slot}, {"valid", v.valid}, {"isolated", v.isolated},
                                  {"grazing", v.grazing}, {"unsupported", v.unsupported},
                                  {"seen_through", v.seen_through}, {"kept", v.kept}, {"merged_away", v.merged_away},
                                  {"output", v.output}});
    }
    figures["slot_corrections"] = nlohmann::json::array();
    for (std::size_t s = 0; options.align_slots && s < report.slot_corrections.size(); ++s) {
      const Rigid3d& t = report.slot_corrections[s];
      figures["slot_corrections"].push_back({{"slot", s}, {"rotation_deg", t.RotationAngle() * 180 / M_PI},
                                             {"translation_mm", t.translation.norm()},
                                             {"overlap_rms_mm", report.slot_overlap_rms_mm[s]}});
    }
    std::cout << fmt::format("{} -> {}: {} points from {} rangefinders, {:.2f} s (sway correction {:.2f} s)\n", range_path,
                             out_path, cloud.size(), range.rangefinders.size(), report.seconds, report.sway_seconds);
    std::cout << "  rangefinder slot      valid   isolated    grazing  unsupported  seen-through    merged     output\n";
    for (const FuseViewReport& v : report.views) {
      std::cout << fmt::format("  {:<10} {:>4} {:>10} {:>10} {:>10} {:>12} {:>13} {:>9} {:>10}\n", v.id, v.time_slot,
                               v.valid, v.isolated, v.grazing, v.unsupported, v.seen_through, v.merged_away, v.output);
    }
    if (options.align_slots) {
      std::cout << fmt::format("  sway correction (reference slot {}):\n", report.reference_slot);
      for (std::size_t s = 0; s < report.slot_corrections.size(); ++s) {
        const Rigid3d& t = report.slot_corrections[s];
        std::cout << fmt::format("    slot {}: {:.3f} deg, {:.2f} mm; overlap RMS {:.3f} mm\n", s,
                                 t.RotationAngle() * 180 / M_PI, t.translation.norm(), report.slot_overlap_rms_mm[s]);
      }
    }
    if (!truth_dir.empty()) {
      const TriangleMesh surface = TrueSurfaceAtSlot(truth_dir, report.reference_slot);
      const CloudTruthReport t = CompareCloudWithTruth(cloud, surface, {});
      nlohmann::json over_5mm_by_view = nlohmann::json::object();
      for (std::size_t v = 0; v < t.over_5mm_per_view.size(); ++v) {
        over_5mm_by_view[range.rangefinders[v].id] = t.over_5mm_per_view[v];
      }
      auto parts_json = [](const std::vector<CloudTruthReport::Part>& parts) {
        nlohmann::json list = nlohmann::json::array();
        for (const CloudTruthReport::Part& p : parts) {
          // A part without surface has no coverage: null, never a number.
          list.push_back({{"name", p.name}, {"samples", p.samples},
                          {"coverage_fraction", p.samples > 0 ? nlohmann::json(p.coverage) : nlohmann::json()}});
        }
        return list;
      };
      figures["truth"] = {{"points", t.points}, {"mean_mm", cli::StatisticOver(t.points, t.mean_mm)},
                          {"rms_mm", cli::StatisticOver(t.points, t.rms_mm)},
                          {"p99_mm", cli::StatisticOver(t.points, t.p99_mm)},
                          {"max_mm", cli::StatisticOver(t.points, t.max_mm)}, {"over_5mm", t.over_5mm},
                          {"over_5mm_by_view", over_5mm_by_view}, {"samples", t.samples},
                          {"coverage_fraction", t.coverage}, {"zones", parts_json(t.zones)},
                          {"parts", parts_json(t.parts)}, {"seam_pairs", t.seam_pairs},
                          {"seam_median_mm", cli::StatisticOver(t.seam_pairs, t.seam_median_mm)},
                          {"seam_p95_mm", cli::StatisticOver(t.seam_pairs, t.seam_p95_mm)}};
      std::cout << fmt::format("against the true surface (at the reference slot's pose): {} points, mean {:.3f} mm, "
                               "RMS {:.3f} mm, p99 {:.3f} mm, max {:.2f} mm, {} beyond 5 mm\n",
                               t.points, t.mean_mm, t.rms_mm, t.p99_mm, t.max_mm, t.over_5mm);
      std::string by_view;
      for (std::size_t v = 0; v < t.over_5mm_per_view.size(); ++v) {
        if (t.over_5mm_per_view[v] > 0) by_view += fmt::format(" {} {}", range.rangefinders[v].id, t.over_5mm_per_view[v]);
      }
      if (!by_view.empty()) std::cout << "  beyond 5 mm by rangefinder:" << by_view << "\n";
      std::cout << fmt::format("  coverage: {:.2f}% of {} true-surface samples within 2 mm of a point\n",
                               100 * t.coverage, t.samples);
      auto part_line = [](const CloudTruthReport::Part& p) {
        return p.samples > 0 ? fmt::format("    {:<18} {:>6.2f}% of {}\n", p.name, 100 * p.coverage, p.samples)
                             : fmt::format("    {:<18} no surface\n", p.name);
      };
      if (t.zones.empty()) std::cout << "    chin, armpits, groin: unknown (the truth's subject.ply marks no zones)\n";
      for (const CloudTruthReport::Part& p : t.zones) std::cout << part_line(p);
      if (t.parts.empty()) std::cout << "    body parts: unknown (the truth's subject.ply has no part labels)\n";
      for (const CloudTruthReport::Part& p : t.parts) std::cout << part_line(p);
      std::cout << fmt::format("  seams: {} points beside another view's, offset along the normal median {:.3f} mm, "
                               "p95 {:.3f} mm\n",
                               t.seam_pairs, t.seam_median_mm, t.seam_p95_mm);
    }
    return 0;
  });
}
