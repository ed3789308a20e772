// polescan-plan RIG.json [--subject ...]: how much of a body a rig measures
// (overall and in the chin, armpit and groin zones) and which rangefinders may
// fire together, with the fewest time slots.
#include <filesystem>
#include <fstream>
#include <iostream>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "polescan/body/body_generator.h"
#include "polescan/body/body_parameters.h"
#include "polescan/mesh/mesh_io.h"
#include "polescan/rig/rig.h"
#include "polescan/simulate/acquire.h"
#include "polescan/simulate/placement.h"
#include "polescan/simulate/plan.h"
#include "polescan/simulate/simulate_options_json.h"
#include "polescan/util/atomic_file.h"
#include "polescan/util/error.h"
#include "polescan/util/provenance.h"
#include "tools/common/cli.h"

int main(int argc, char** argv) {
  using namespace polescan;
  cli::Tool tool("plan", "Coverage of a body by a rig (overall, chin, armpits, groin) and its time slots.");
  CLI::App& app = tool.app();
  std::string rig_path, subject = "median-male", body_path, mesh_path, image_path, json_path, session;
  MeshPlacementOptions placement;
  PlanOptions options;
  app.add_option("RIG", rig_path, "rig description")->required();
  app.add_option("--subject", subject, "median-male, median-female, or both (the two medians)");
  app.add_option("--body", body_path, "a body description (format/body.md) instead of --subject");
  app.add_option("--mesh", mesh_path, "any closed mesh instead of --subject (zones found on it: measure/landmarks.h)");
  app.add_option("--mesh-units", placement.units,
                 "with --mesh: the file's unit, mm, cm, dm or m (a height outside 0.5-2.5 m is refused)");
  app.add_option("--mesh-up", placement.up, "with --mesh: the file's up axis (+x -x +y -y +z -z)");
  app.add_option("--mesh-front", placement.front,
                 "with --mesh: the file's axis the subject faces (a warning when the feet point elsewhere)");
  app.add_option("--image", image_path, "write the coverage views (PNG): red unmeasured, amber 1, green 2 or more");
  app.add_option("--json", json_path, "write the figures as JSON");
  app.add_option("--spacing-mm", options.sample_spacing_mm, "surface sample spacing, mm");
  app.add_option("--max-angle-deg", options.max_view_angle_deg, "most oblique view a device measures, degrees");
  app.add_option("--conflict-cm2", options.conflict_area_mm2, "overlap area that makes two rangefinders conflict, cm^2")
      ->transform([](std::string s) { return std::to_string(std::stod(s) * 100.0); });
  bool coverage_only = false;
  app.add_flag("--coverage-only", coverage_only, "skip the time-slot search (large rigs)");
  app.add_option("--session-id", session, "plan on the true poses of this session (mounting errors) instead of the nominal ones");
  return tool.Run(argc, argv, [&] {
    options.plan_slots = !coverage_only;
    const Rig rig = LoadRig(rig_path);
    std::vector<Rigid3d> poses;
    if (session.empty()) {
      for (const Rangefinder& rf : rig.rangefinders) poses.push_back(rf.world_from_camera);
    } else {
      poses = TrueCameraPoses(rig, RigErrorOptions(), session);
    }
    struct Body {
      std::string name;
      TriangleMesh mesh;
      std::vector<std::uint8_t> zones;
    };
    std::vector<Body> bodies;
    if (!mesh_path.empty()) {
      std::vector<std::string> warnings;
      TriangleMesh mesh = PlaceMeshSubject(ReadMesh(mesh_path), placement, mesh_path, &warnings);
      for (const std::string& w : warnings) spdlog::warn("{}", w);
      std::vector<std::uint8_t> zones = std::move(mesh.vertex_zones);
      bodies.push_back({mesh_path, std::move(mesh), std::move(zones)});
    } else if (!body_path.empty()) {
      const GeneratedBody b = GenerateBody(LoadBodyParameters(body_path));
      bodies.push_back({b.id, b.mesh, b.zones});
    } else {
      std::vector<Sex> sexes;
      if (subject == "median-male" || subject == "both") sexes.push_back(Sex::kMale);
      if (subject == "median-female" || subject == "both") sexes.push_back(Sex::kFemale);
      if (sexes.empty()) throw InputError("--subject: \"" + subject + "\" is not median-male, median-female or both");
      for (Sex sex : sexes) {
        const GeneratedBody b = GenerateBody(MedianBody(sex));
        bodies.push_back({"ANSUR II median " + std::string(sex == Sex::kMale ? "man" : "woman"), b.mesh, b.zones});
      }
    }
    const std::vector<ZoneName> zones = {{kZoneSubmental, "chin (submental)"},
                                         {kZoneAxillary, "armpits (axillary)"},
                                         {kZoneGroin, "groin"}};
    nlohmann::json out = {{"rig_id", rig.rig_id}, {"bodies", nlohmann::json::array()}};
    nlohmann::json summary_bodies = nlohmann::json::array();
    for (std::size_t b = 0; b < bodies.size(); ++b) {
      const FieldOfView view = CheckFieldOfView(rig, poses, bodies[b].mesh);
      for (const std::string& w : FieldOfViewWarnings(view, rig.rig_id, bodies[b].name)) spdlog::warn("{}", w);
      const PlanReport report = PlanRig(rig, poses, bodies[b].mesh, bodies[b].zones, zones, options,
                                        bodies[b].zones.empty() ? std::vector<std::string>() : BodyPartNames());
      std::cout << "== " << bodies[b].name << " in rig " << rig.rig_id << " ==\n" << report.Report(rig);
      nlohmann::json coverage = nlohmann::json::array();
      for (const CoverageRow& row : report.coverage) {
        // A zone the body does not mark is null, not 0.
        if (!row.known) {
          coverage.push_back({{"region", row.name}, {"area_mm2", nullptr}, {"seen_by_1", nullptr}, {"seen_by_2", nullptr}});
          continue;
        }
        coverage.push_back({{"region", row.name}, {"area_mm2", row.area_mm2}, {"seen_by_1", row.seen_by_1},
                            {"seen_by_2", row.seen_by_2}});
      }
      auto schedule = [&](const SlotSchedule& s) {
        nlohmann::json slots = nlohmann::json::object();
        for (std::size_t r = 0; r < s.slot_of.size(); ++r) slots[rig.rangefinders[r].id] = s.slot_of[r];
        return nlohmann::json{{"num_slots", s.num_slots}, {"slot_of", slots}, {"interference_mm2", s.interference_mm2},
                              {"interference_fraction", s.interference_fraction},
                              {"multiply_lit_mm2", report.multiply_lit_mm2},
                              {"capture_duration_s", s.capture_duration_s}};
      };
      nlohmann::json fewer = nlohmann::json::array();
      for (const SlotSchedule& s : report.fewer) fewer.push_back(schedule(s));
      out["bodies"].push_back({{"body", bodies[b].name}, {"coverage", coverage}, {"min_slots", report.min_slots},
                               {"best_schedule", schedule(report.best)}, {"fewer_slots", fewer},
                               {"rig_schedule", schedule(report.rig_schedule)}});
      // --summary: the --json document's figures, and the ones only printed.
      nlohmann::json figures = out["bodies"].back();
      nlohmann::json parts = nlohmann::json::array();
      for (const CoverageRow& row : report.parts) {
        parts.push_back({{"region", row.name}, {"area_mm2", row.known ? nlohmann::json(row.area_mm2) : nlohmann::json()},
                         {"seen_by_1", row.known ? nlohmann::json(row.seen_by_1) : nlohmann::json()},
                         {"seen_by_2", row.known ? nlohmann::json(row.seen_by_2) : nlohmann::json()}});
      }
      nlohmann::json views = nlohmann::json::array();
      for (std::size_t r = 0; r < report.measured_area_mm2.size(); ++r) {
        views.push_back({{"id", rig.rangefinders[r].id}, {"measured_area_mm2", report.measured_area_mm2[r]},
                         {"expected_points", report.expected_points[r]}});
      }
      figures["parts"] = parts;
      figures["views"] = views;
      figures["floor_contact_area_mm2"] = report.floor_contact_area_mm2;
      figures["total_expected_points"] = report.total_expected_points;
      figures["multiply_lit_mm2"] = report.multiply_lit_mm2;
      figures["field_of_view"] = FieldOfViewJson(view);
      summary_bodies.push_back(figures);
      if (!image_path.empty()) {
        std::string path = image_path;
        if (bodies.size() > 1) {
          const std::filesystem::path p(image_path);
          path = (p.parent_path() / (p.stem().string() + "-" + std::to_string(b) + p.extension().string())).string();
        }
        WriteCoverageImage(path, bodies[b].mesh, report.face_coverage);
        tool.summary().AddOutput("coverage_image", path);
        std::cout << "coverage views: " << path << "\n";
      }
    }
    Provenance provenance = Provenance::ForTool("polescan-plan");
    provenance.AddInput("rig", rig_path);
    if (!mesh_path.empty()) provenance.AddInput("mesh", mesh_path);
    if (!body_path.empty()) provenance.AddInput("body", body_path);
    provenance.options = {{"plan", ToJson(options)}, {"subject", mesh_path.empty() && body_path.empty() ? subject : ""},
                          {"mesh_placement", ToJson(placement)}, {"session", session}};
    out["provenance"] = provenance.ToJson();
    if (!json_path.empty()) WriteFileAtomically(json_path, out.dump(2) + "\n");
    cli::RunSummary& run = tool.summary();
    run.RecordProvenance(provenance);
    if (!json_path.empty()) run.AddOutput("plan", json_path);
    run.figures() = {{"rig_id", rig.rig_id}, {"bodies", summary_bodies}};
    return 0;
  });
}
