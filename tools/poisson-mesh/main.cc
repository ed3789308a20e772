// polescan-poisson-mesh CLOUD.ply --out MESH.ply: the watertight surface of an
// oriented cloud by screened Poisson reconstruction (surface/poisson.h,
// docs/surface.md). The surface is cut at the floor (--floor-z-mm, default
// z = 0; --no-floor) and closed there by a flat cap. --trimmed also writes the
// open mesh of the captured area and the cap; --truth prints the distances to
// a true surface both ways.
#include <filesystem>
#include <iostream>
#include <optional>

#include <fmt/format.h>

#include "polescan/fuse/cloud_truth.h"
#include "polescan/mesh/mesh_io.h"
#include "polescan/mesh/point_cloud.h"
#include "polescan/surface/mesh_accuracy.h"
#include "polescan/surface/poisson.h"
#include "polescan/surface/surface_options_json.h"
#include "polescan/util/error.h"
#include "polescan/util/provenance.h"
#include "tools/common/cli.h"

int main(int argc, char** argv) {
  using namespace polescan;
  cli::Tool tool("poisson-mesh", "Reconstruct the watertight surface of an oriented point cloud (screened Poisson).");
  CLI::App& app = tool.app();
  std::string cloud_path, out_path, trimmed_path, truth_path;
  SurfaceOptions options;
  AccuracyOptions accuracy;
  app.add_option("CLOUD", cloud_path, "oriented point cloud (.ply with nx ny nz, format/cloud.md), opened read-only")
      ->required();
  app.add_option("--out", out_path, "closed mesh to write (binary PLY)")->required();
  app.add_option("--depth", options.depth, "lattice depth: finest cell = 1.1 x the cloud's longest side / 2^depth (4..13)");
  app.add_option("--point-weight", options.point_weight, "screening weight: how closely the surface keeps to the samples");
  app.add_option("--scale", options.scale, "solve over the cloud's box grown to this multiple of its longest side");
  app.add_option("--band-cells", options.band_cells, "half width of each finer level's band, cells (2..8)");
  app.add_option("--max-iterations", options.max_iterations, "conjugate-gradient iterations per level at most");
  app.add_option("--far-distance-mm", options.far_distance_mm,
                 "surface farther than this from every sample bridges a hole (0: three finest cells), mm");
  app.add_option("--collapse-fraction", options.collapse_fraction,
                 "collapse edges shorter than this fraction of a cell after extraction (0: keep all)");
  bool no_projection = false;
  app.add_flag("--no-projection", no_projection, "keep marching tetrahedra's vertices (no Newton steps onto the surface)");
  app.add_option("--floor-z-mm", options.floor_z_mm,
                 "the floor the subject stands on, world z, mm: where the surface reaches below it, it is cut there and "
                 "closed by a flat cap");
  bool no_floor = false;
  app.add_flag("--no-floor", no_floor, "no floor: for clouds not in a scanner's world frame (floor at z = 0, +Z up)");
  app.add_option("--trimmed", trimmed_path,
                 "also write the open mesh of the captured area and the floor cap (binary PLY)");
  app.add_option("--truth", truth_path,
                 "a simulated capture's truth folder (the subject at the pose of the cloud's reference slot), or a true "
                 "surface (.ply or .obj) in the cloud's frame: print the distances to it both ways");
  app.add_option("--captured-mm", accuracy.captured_mm, "with --truth: the captured area lies within this of a sample, mm");
  return tool.Run(argc, argv, [&] {
    options.project_vertices = !no_projection;
    options.cut_at_floor = !no_floor;
    std::string why;
    if (!options.Check(&why)) throw InputError("options: " + why);
    // Read everything first: bad input must leave nothing behind.
    const PointCloud cloud = ReadCloudPly(cloud_path);
    CheckOrientedCloud(cloud, cloud_path);
    TriangleMesh truth;
    // The frame the cloud records (format/cloud.md): the truth folder's subject is posed there, and the mesh keeps it.
    const int reference_slot = RecordedReferenceSlot(cloud_path);
    const bool truth_folder = !truth_path.empty() && std::filesystem::is_directory(truth_path);
    if (truth_folder) truth = TrueSurfaceFor(truth_path, cloud_path, reference_slot);
    else if (!truth_path.empty()) truth = ReadMesh(truth_path);
    if (!truth_path.empty() && truth.faces.empty()) throw InputError::At(truth_path, "face", "the true surface has no faces");

    SurfaceReport report;
    const TriangleMesh mesh = ReconstructSurface(cloud, options, &report);
    Provenance provenance = Provenance::ForTool("polescan-poisson-mesh");
    provenance.options = ToJson(options);
    provenance.AddInput("cloud", cloud_path);
    PlyWriteOptions ply;
    nlohmann::json header = provenance.ToJson();
    if (reference_slot >= 0) header["frame"] = {{"reference_slot", reference_slot}};
    ply.comment = "provenance " + header.dump();
    WritePly(out_path, mesh, ply);
    if (!trimmed_path.empty()) {
      provenance.options["trimmed_at_mm"] = report.far_distance_mm;
      header["options"] = provenance.options;
      ply.comment = "provenance " + header.dump();
      // The floor cap is no bridge: it stays (surface/poisson.h).
      const std::optional<double> floor_z = report.floor_cut ? std::optional<double>(report.floor_z_mm) : std::nullopt;
      WritePly(trimmed_path, TrimFarSurface(mesh, cloud, report.far_distance_mm, floor_z), ply);
    }
    cli::RunSummary& run = tool.summary();
    run.RecordProvenance(provenance);
    run.AddOutput("mesh", out_path);
    if (!trimmed_path.empty()) run.AddOutput("trimmed", trimmed_path);
    run.AddStageSeconds("setup", report.setup_seconds);
    run.AddStageSeconds("solve", report.solve_seconds);
    run.AddStageSeconds("extract", report.extract_seconds);
    run.AddStageSeconds("reconstruct", report.total_seconds);
    nlohmann::json& figures = run.figures();
    figures = {{"points", report.points}, {"depth", options.depth}, {"cell_mm", report.cell_mm},
               {"vertices", report.vertices}, {"faces", report.faces}, {"components", report.components},
               {"area_mm2", report.area_mm2}, {"volume_mm3", report.volume_mm3},
               {"far_distance_mm", report.far_distance_mm}, {"far_area_fraction", report.far_area_fraction},
               {"bridged_area_fraction", report.bridged_area_fraction}, {"cut_at_floor", options.cut_at_floor},
               {"floor_cut", report.floor_cut}, {"floor_z_mm", report.floor_z_mm},
               {"floor_contact_mm2", report.floor_contact_mm2}, {"lowest_z_mm", report.lowest_z_mm},
               {"levels", nlohmann::json::array()}};
    for (const SurfaceLevel& l : report.levels) {
      figures["levels"].push_back({{"depth", l.depth}, {"cell_mm", l.cell_mm}, {"nodes", l.nodes},
                                   {"free_nodes", l.free_nodes}, {"iterations", l.iterations},
                                   {"relative_residual", l.relative_residual}, {"wall_seconds", l.seconds}});
    }

    std::cout << fmt::format("{} -> {}: {} points, depth {} ({:.3f} mm cells), {} vertices, {} faces, {} component(s), "
                             "closed 2-manifold; {:.2f} s (setup {:.2f}, solve {:.2f}, extract {:.2f})\n",
                             cloud_path, out_path, report.points, options.depth, report.cell_mm, report.vertices,
                             report.faces, report.components, report.total_seconds, report.setup_seconds,
                             report.solve_seconds, report.extract_seconds);
    std::cout << fmt::format("  area {:.0f} cm^2, volume {:.3f} l; {:.2f} % of the area is farther than {:.2f} mm from "
                             "every sample (bridges holes in the data){}\n",
                             report.area_mm2 / 100, report.volume_mm3 / 1e6, 100 * report.bridged_area_fraction,
                             report.far_distance_mm, report.floor_cut ? ", besides the floor cap" : "");
    if (!options.cut_at_floor) {
      std::cout << fmt::format("  no floor (--no-floor); lowest vertex at z = {:.2f} mm\n", report.lowest_z_mm);
    } else if (report.floor_cut) {
      std::cout << fmt::format("  floor z = {:g} mm: the surface reached below it, cut there, closed by a flat cap of "
                               "{:.1f} cm^2 on it; lowest vertex at z = {:.2f} mm\n",
                               report.floor_z_mm, report.floor_contact_mm2 / 100, report.lowest_z_mm);
    } else {
      std::cout << fmt::format("  floor z = {:g} mm: not reached, no cut; lowest vertex at z = {:.2f} mm\n",
                               report.floor_z_mm, report.lowest_z_mm);
    }
    std::cout << "  depth   cell mm      nodes     solved  iterations  residual  seconds\n";
    for (const SurfaceLevel& l : report.levels) {
      std::cout << fmt::format("  {:>5} {:>9.3f} {:>10} {:>10} {:>11} {:>9.1e} {:>8.2f}\n", l.depth, l.cell_mm, l.nodes,
                               l.free_nodes, l.iterations, l.relative_residual, l.seconds);
    }
    if (!truth_path.empty()) {
      const SurfaceAccuracy a = CompareWithTruth(mesh, truth, cloud, accuracy);
      auto distances = [](const DistanceStatistics& d) {
        return nlohmann::json{{"count", d.count}, {"mean_mm", cli::StatisticOver(d.count, d.mean_mm)},
                              {"p99_mm", cli::StatisticOver(d.count, d.p99_mm)},
                              {"max_mm", cli::StatisticOver(d.count, d.max_mm)}};
      };
      figures["truth"] = {{"captured_mm", accuracy.captured_mm}, {"captured_fraction", a.captured_fraction},
                          {"mesh_to_truth", distances(a.mesh_to_truth)}, {"truth_to_mesh", distances(a.truth_to_mesh)}};
      const std::string against =
          truth_folder ? fmt::format("the true surface of {} at slot {}'s pose", truth_path, reference_slot)
                       : truth_path;
      std::cout << fmt::format("against {} (captured area: within {:g} mm of a sample, {:.1f} % of the truth):\n",
                               against, accuracy.captured_mm, 100 * a.captured_fraction);
      std::cout << fmt::format("  mesh -> truth: mean {:.3f} mm, p99 {:.3f} mm, max {:.3f} mm ({} vertices)\n",
                               a.mesh_to_truth.mean_mm, a.mesh_to_truth.p99_mm, a.mesh_to_truth.max_mm,
                               a.mesh_to_truth.count);
      std::cout << fmt::format("  truth -> mesh: mean {:.3f} mm, p99 {:.3f} mm, max {:.3f} mm ({} samples)\n",
                               a.truth_to_mesh.mean_mm, a.truth_to_mesh.p99_mm, a.truth_to_mesh.max_mm,
                               a.truth_to_mesh.count);
    }
    return 0;
  });
}
