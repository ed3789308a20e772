// polescan-acquire: a simulated capture of a subject (a sampled or specified
// body, or any closed mesh) or a calibration target through a rig, written as
// a capture bundle with its ground truth beside it.
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "polescan/body/body_generator.h"
#include "polescan/body/body_parameters.h"
#include "polescan/util/random.h"
#include "polescan/mesh/mesh_io.h"
#include "polescan/rig/rig.h"
#include "polescan/simulate/acquire.h"
#include "polescan/simulate/placement.h"
#include "polescan/simulate/simulate_options_json.h"
#include "polescan/util/error.h"
#include "polescan/util/json.h"
#include "polescan/util/time.h"
#include "tools/common/cli.h"

namespace polescan {
namespace {

struct Arguments {
  std::string rig, true_rig, out, truth;
  int sample = -1;
  std::string sex;
  std::string body, mesh;
  MeshPlacementOptions placement;
  bool cylinder = false;
  std::string board;
  std::uint64_t seed = 0;
  std::string subject_id, session_id = "session-1", created_utc = "2026-01-01T00:00:00Z";
  bool no_noise = false;
  double sway_scale = 1.0;
  bool sway_within_slot = false;
  double rig_error_scale = 1.0;
  std::string skin = "light";
  AcquireOptions options;
};

SkinOptions SkinTone(const std::string& name, std::uint64_t seed) {
  SkinOptions skin;
  skin.seed = seed;
  if (name == "light") {
    skin.rgb = Eigen::Vector3d(0.62, 0.45, 0.37);
    skin.laser = 0.60;
  } else if (name == "medium") {
    skin.rgb = Eigen::Vector3d(0.45, 0.31, 0.23);
    skin.laser = 0.45;
  } else if (name == "dark") {
    skin.rgb = Eigen::Vector3d(0.26, 0.17, 0.12);
    skin.laser = 0.30;
  } else {
    throw InputError("--skin: \"" + name + "\" is not light, medium or dark");
  }
  return skin;
}

std::unique_ptr<Subject> BodySubject(const BodyParameters& parameters, const Arguments& a) {
  const GeneratedBody body = GenerateBody(parameters);
  const nlohmann::json truth = body.ToTruthJson();
  // Hair: the head above the middle of the forehead.
  const double hair_above = body.landmarks.count("vertex") ? body.landmarks.at("vertex").z() - 90.0 : 1e9;
  TriangleMesh mesh = body.mesh;
  mesh.vertex_zones = body.zones;  // into the truth's subject.ply: coverage of chin, armpits and groin
  return MakeSkinSubject(mesh, SkinTone(a.skin, SeedFrom("skin/" + a.subject_id, a.seed)),
                         "generated body " + parameters.id, truth, kPartHead, hair_above);
}

std::unique_ptr<Subject> MakeSubject(const Arguments& a, const Rig& rig) {
  if (a.sample >= 0) {
    // Without --sex, each subject of the population is a man or a woman with equal chance.
    Sex sex = Random(SeedFrom("population/sex", a.seed * 1000003ULL + std::uint64_t(a.sample))).Uniform01() < 0.5
                  ? Sex::kMale
                  : Sex::kFemale;
    if (!a.sex.empty()) sex = SexFromString(a.sex, "--sex");
    return BodySubject(SampleBody(sex, a.seed, a.sample), a);
  }
  if (!a.body.empty()) return BodySubject(LoadBodyParameters(a.body), a);
  if (!a.mesh.empty()) {
    std::vector<std::string> warnings;
    TriangleMesh mesh = PlaceMeshSubject(ReadMesh(a.mesh), a.placement, a.mesh, &warnings);
    const MeshTopology topology = AnalyzeTopology(mesh);
    if (mesh.faces.empty()) throw InputError::At(a.mesh, "", "the mesh has no faces");
    if (!topology.IsClosedManifold()) {
      throw InputError::At(a.mesh, "", "not a closed surface: " + topology.Describe() + " (the subject must be watertight)");
    }
    if (mesh.SignedVolume() < 0) {
      throw InputError::At(a.mesh, "", "faces are oriented inwards (negative volume): flip the faces");
    }
    // Warnings only for a mesh that is taken (a refused one gets its one error line).
    for (const std::string& w : warnings) spdlog::warn("{}", w);
    return MakeSkinSubject(std::move(mesh), SkinTone(a.skin, SeedFrom("skin/" + a.subject_id, a.seed)),
                           "mesh " + std::filesystem::path(a.mesh).filename().string());
  }
  if (a.cylinder) return MakeCylinderTarget(CylinderTargetOptions());
  // --board RF:K or --board POSE.json
  BoardTargetOptions board;
  if (a.board.find(':') != std::string::npos && a.board.find(".json") == std::string::npos) {
    const std::string id = a.board.substr(0, a.board.find(':'));
    const std::string variant_text = a.board.substr(a.board.find(':') + 1);
    const int r = rig.FindRangefinder(id);
    if (r < 0) throw InputError("--board: rig " + rig.rig_id + " has no rangefinder \"" + id + "\"");
    char* end = nullptr;
    const long variant = std::strtol(variant_text.c_str(), &end, 10);
    if (variant_text.empty() || *end) throw InputError("--board: \"" + variant_text + "\" is not a pose number");
    const Rangefinder& rf = rig.rangefinders[std::size_t(r)];
    board.world_from_board = BoardPoseInFrontOf(rf.world_from_camera, rf.convergence_mm, int(variant), board);
  } else {
    const JsonDocument doc = JsonDocument::Load(a.board);
    const std::vector<double> m = doc.root()["world_from_board"].Numbers(16);
    Eigen::Matrix4d matrix;
    for (int i = 0; i < 16; ++i) matrix(i / 4, i % 4) = m[std::size_t(i)];
    std::string why;
    if (!Rigid3d::FromMatrix(matrix, &board.world_from_board, &why)) {
      throw InputError::At(a.board, "world_from_board", "not a rigid transform: " + why);
    }
  }
  return MakeBoardTarget(board);
}

}  // namespace
}  // namespace polescan

int main(int argc, char** argv) {
  using namespace polescan;
  cli::Tool tool("acquire",
                 "Simulate a capture through a rig: render every rangefinder's pattern stack and texture, write the "
                 "capture bundle, and write the ground truth to a separate folder.");
  CLI::App& app = tool.app();
  Arguments a;
  app.add_option("--rig", a.rig, "rig description (JSON) recorded in the bundle")->required();
  app.add_option("--out", a.out, "capture bundle to write (.h5)")->required();
  app.add_option("--truth", a.truth, "folder for the ground truth (created when missing)")->required();
  auto* sample = app.add_option("--sample", a.sample, "subject N of the ANSUR II population drawn with --seed")
                     ->check(CLI::Range(0, 100000000));
  app.add_option("--sex", a.sex, "with --sample: male or female (default: drawn)");
  auto* body = app.add_option("--body", a.body, "body parameters (JSON, format/body.md)");
  auto* mesh = app.add_option("--mesh", a.mesh, "any closed triangle mesh (PLY or OBJ) as the subject");
  app.add_option("--mesh-units", a.placement.units,
                 "with --mesh: the file's unit, mm, cm, dm or m (a height outside 0.5-2.5 m is refused)");
  app.add_option("--mesh-up", a.placement.up, "with --mesh: the file's up axis (+x -x +y -y +z -z)");
  app.add_option("--mesh-front", a.placement.front,
                 "with --mesh: the file's axis the subject faces (a warning when the feet point elsewhere)");
  auto* cylinder = app.add_flag("--cylinder", a.cylinder, "the calibration cylinder (415 x 1800 mm, ChArUco chart)");
  auto* board = app.add_option("--board", a.board, "a ChArUco board: RANGEFINDER:K (pose K 0..11 in front of it) or POSE.json");
  sample->excludes(body, mesh, cylinder, board);
  body->excludes(mesh, cylinder, board);
  mesh->excludes(cylinder, board);
  cylinder->excludes(board);
  app.add_option("--seed", a.seed, "seed of the population draw, the noise and the sway");
  app.add_option("--subject-id", a.subject_id, "subject_id (default: the bundle's file name)");
  app.add_option("--session-id", a.session_id, "session_id; the true rig errors are drawn per session");
  app.add_option("--created-utc", a.created_utc, "the simulated capture's date, ISO 8601 UTC");
  app.add_option("--true-rig", a.true_rig, "where the rig physically stands, if not as described (same rangefinder ids)");
  app.add_option("--rig-error-scale", a.rig_error_scale, "scale of the session's mounting errors (0: exactly as described)")
      ->check(CLI::Range(0.0, 100.0));
  app.add_flag("--no-noise", a.no_noise, "no shot or read noise");
  app.add_option("--sway-scale", a.sway_scale, "scale of the standing sway (0: none)")->check(CLI::Range(0.0, 100.0));
  app.add_flag("--sway-within-slot", a.sway_within_slot, "the subject also moves during each time slot");
  app.add_option("--skin", a.skin, "skin tone: light, medium or dark");
  RenderOptions& render = a.options.render;
  app.add_option("--projector-blur-px", render.blur.projector_blur_px,
                 "a projector's (DLP, LCD) stripe-edge blur sigma, projector px");
  app.add_option("--slit-blur-px", render.blur.slit_blur_px,
                 "a laser slit scanner's stripe-edge blur sigma (the laser line's width), its px");
  app.add_option("--camera-psf-px", render.blur.camera_psf_px, "lens blur sigma, camera px");
  app.add_option("--subsurface-mm", render.blur.subsurface_mm, "skin subsurface-scattering sigma, mm (0: off)");
  app.add_option("--subsurface-fraction", render.blur.subsurface_fraction, "skin: fraction of light scattered under the surface");
  app.add_option("--glare-fraction", render.blur.glare_fraction,
                 "fraction of the light the camera's lens spreads as veiling glare (0: off)");
  app.add_option("--glare-sigma-fraction", render.blur.glare_sigma_fraction,
                 "veiling glare's Gaussian sigma, fraction of the image width");
  app.add_option("--aperture-mm", render.blur.aperture_mm, "camera lens aperture diameter for defocus, mm (0: no defocus)");
  app.add_option("--ambient", render.light.ambient_level, "room light, fraction of full scale on albedo 1");
  app.add_option("--pattern-white-level", render.light.pattern_white_level,
                 "own projector's white on albedo 1 at the convergence distance, fraction of full scale");
  app.add_option("--full-well", render.sensor.full_well_e, "sensor full well, electrons");
  app.add_option("--read-noise", render.sensor.read_noise_e, "sensor read noise, electrons RMS");
  app.add_option("--deflate", a.options.writer.deflate_level, "deflate level of the stacks, 0..9")->check(CLI::Range(0, 9));

  return tool.Run(argc, argv, [&] {
    if (a.sample < 0 && a.body.empty() && a.mesh.empty() && !a.cylinder && a.board.empty()) {
      throw InputError("give a subject: --sample N --seed S, --body PARAMS.json, --mesh FILE, --cylinder or --board POSE");
    }
    const Rig rig = LoadRig(a.rig);
    const Rig physical = a.true_rig.empty() ? rig : LoadRig(a.true_rig);
    if (a.subject_id.empty()) a.subject_id = std::filesystem::path(a.out).stem().string();
    std::filesystem::create_directories(a.truth);
    a.options.subject_id = a.subject_id;
    a.options.session_id = a.session_id;
    a.options.created_utc = a.created_utc;
    a.options.seed = a.seed;
    a.options.render.noise = !a.no_noise;
    a.options.sway.scale = a.sway_scale;
    a.options.sway.within_slot = a.sway_within_slot;
    a.options.rig_error.scale = a.rig_error_scale;
    const std::unique_ptr<Subject> subject = MakeSubject(a, rig);
    std::optional<FieldOfView> view;
    if (subject->kind() == CaptureKind::kSubject) {
      std::vector<Rigid3d> poses;
      for (const Rangefinder& rf : rig.rangefinders) poses.push_back(rf.world_from_camera);
      view = CheckFieldOfView(rig, poses, subject->mesh());
      for (const std::string& w : FieldOfViewWarnings(*view, rig.rig_id, a.mesh.empty() ? "subject" : a.mesh)) {
        spdlog::warn("{}", w);
      }
    }

    Provenance provenance = Provenance::ForTool("polescan-acquire");
    provenance.AddInput("rig", a.rig);
    if (!a.true_rig.empty()) provenance.AddInput("true-rig", a.true_rig);
    if (!a.body.empty()) provenance.AddInput("body", a.body);
    if (!a.mesh.empty()) provenance.AddInput("mesh", a.mesh);
    if (!a.board.empty() && a.board.find(".json") != std::string::npos) provenance.AddInput("board", a.board);
    const std::string subject_kind =
        a.sample >= 0 ? "sample" : !a.body.empty() ? "body" : !a.mesh.empty() ? "mesh" : a.cylinder ? "cylinder" : "board";
    nlohmann::json subject_options = {{"kind", subject_kind}, {"sample", a.sample}, {"sex", a.sex}, {"board", a.board},
                                      {"mesh_placement", ToJson(a.placement)}, {"skin", a.skin}};
    if (a.cylinder) subject_options["cylinder"] = ToJson(CylinderTargetOptions());
    provenance.options = {{"subject", subject_options}, {"acquire", ToJson(a.options)}};
    const AcquireSummary summary = RunAcquire(rig, physical, *subject, a.options, provenance, a.out, a.truth);
    std::cout << fmt::format("{}: {} through rig {} ({} rangefinders)\n", a.out, subject->description(), rig.rig_id,
                             rig.rangefinders.size());
    std::cout << summary.BriefReport();
    cli::RunSummary& run = tool.summary();
    run.RecordProvenance(provenance);
    run.AddOutput("capture", a.out);
    run.AddOutput("truth", a.truth);
    run.AddStageSeconds("render", summary.render_seconds);
    run.AddStageSeconds("acquire", summary.total_seconds);
    nlohmann::json& figures = run.figures();
    figures = {{"subject", subject->description()}, {"rig_id", rig.rig_id}, {"rangefinders", rig.rangefinders.size()},
               {"capture_duration_seconds", summary.capture_duration_s}, {"bundle_bytes", summary.bundle_bytes},
               {"views", nlohmann::json::array()}};
    // Subjects only (a calibration target is not checked against the views).
    if (view) figures["field_of_view"] = FieldOfViewJson(*view);
    for (const AcquireSummary::View& v : summary.views) {
      figures["views"].push_back({{"id", v.id}, {"time_slot", v.time_slot}, {"hit_pixels", v.hit_pixels},
                                  {"lit_pixels", v.lit_pixels}, {"shadowed_pixels", v.shadowed_pixels},
                                  {"interfered_pixels", v.interfered_pixels}});
    }
    return 0;
  });
}
