// polescan-make-template: build the body template (format/template.md) from
// the body generator's median body: the 20 feature curves cut in, the surface
// remeshed evenly (CGAL isotropic remeshing, curves kept), regions labelled.
//
//   polescan-make-template --out datasets/templates/body_template.ply
//   polescan-make-template --sex female --edge-mm 10 --out t.ply
#include <algorithm>
#include <iostream>
#include <vector>

#include <fmt/format.h>

#include "polescan/body/body_generator.h"
#include "polescan/body/body_options_json.h"
#include "polescan/fit/body_template.h"
#include "polescan/fit/template_builder.h"
#include "polescan/simulate/mesh_views.h"
#include "polescan/surface/isotropic_remesh.h"
#include "polescan/util/error.h"
#include "polescan/util/provenance.h"
#include "polescan/util/timer.h"
#include "polescan/util/version.h"
#include "tools/common/cli.h"

int main(int argc, char** argv) {
  using namespace polescan;
  cli::Tool tool("make-template", "Build the body template from the generator's median body.");
  CLI::App& app = tool.app();
  std::string out_path, image_path, sex_text = "male";
  GenerateBodyOptions body_options;
  RemeshOptions remesh;
  app.add_option("--out", out_path, "Template PLY to write (its sidecar .json beside it)")->required();
  app.add_option("--sex", sex_text, "Median body of this sex (default male)")->check(CLI::IsMember({"male", "female"}));
  app.add_option("--grid-mm", body_options.grid_mm, "Generator's marching cell, mm (default 3.5)");
  app.add_option("--edge-mm", remesh.target_edge_mm, "Target edge length of the template, mm (default 12)");
  app.add_option("--iterations", remesh.iterations, "Remeshing rounds (default 5)");
  app.add_option("--image", image_path, "Also draw the template (PNG): regions in colour, curves in black");
  return tool.Run(argc, argv, [&] {
    body_options.Check();
    remesh.Check();
    cli::RunSummary& run = tool.summary();
    Stopwatch stopwatch;
    const GeneratedBody body = GenerateBody(MedianBody(SexFromString(sex_text, "--sex")), body_options);
    run.AddStageSeconds("generate", stopwatch.Lap());
    const CutBody cut = CutFeatureCurves(body.mesh, body.landmarks);
    run.AddStageSeconds("cut", stopwatch.Lap());
    const RemeshResult even = RemeshIsotropic(cut.mesh, cut.face_patches, remesh);
    run.AddStageSeconds("remesh", stopwatch.Lap());
    BodyTemplate result = AssembleTemplate(even.mesh, even.face_patches, cut, body.landmarks);
    run.AddStageSeconds("assemble", stopwatch.Lap());

    Provenance provenance = Provenance::ForTool("polescan-make-template");
    provenance.options = {{"sex", sex_text},
                          {"body", ToJson(body_options)},
                          {"remesh", {{"target_edge_mm", remesh.target_edge_mm}, {"iterations", remesh.iterations}}}};
    result.source = {{"body_id", body.id}, {"generator_vertices", body.mesh.num_vertices()},
                     {"provenance", provenance.ToJson()}};
    WriteBodyTemplate(out_path, result, VersionLine("make-template") + ", body " + body.id);
    run.AddOutput("template", out_path);
    if (!image_path.empty()) {
      WriteMeshViewsPng(image_path, result.mesh, RegionFaceColours(result.mesh), 3.0);
      run.AddOutput("image", image_path);
    }
    run.AddOutput("sidecar", TemplateSidecarPath(out_path));
    run.RecordProvenance(provenance);

    // Figures: size and evenness.
    std::vector<double> lengths;
    for (const auto& f : result.mesh.faces) {
      for (int k = 0; k < 3; ++k) {
        if (f[std::size_t(k)] < f[std::size_t((k + 1) % 3)]) {
          lengths.push_back((result.mesh.vertices[std::size_t(f[std::size_t(k)])] -
                             result.mesh.vertices[std::size_t(f[std::size_t((k + 1) % 3)])]).norm());
        }
      }
    }
    std::sort(lengths.begin(), lengths.end());
    const auto q = [&](double p) { return lengths[std::size_t(p * double(lengths.size() - 1) + 0.5)]; };
    std::cout << fmt::format("template {}: {} vertices, {} faces (from {} generator vertices); edge p1 {:.1f}, "
                             "median {:.1f}, p99 {:.1f} mm\n",
                             out_path, result.mesh.num_vertices(), result.mesh.num_faces(), body.mesh.num_vertices(),
                             q(0.01), q(0.5), q(0.99));
    for (int c = 0; c < kNumFeatureCurves; ++c) {
      std::cout << fmt::format("  curve {:2d} {:<16} {:4d} vertices\n", c, FeatureCurveNames()[std::size_t(c)],
                               result.curve_loops[std::size_t(c)].size());
    }
    run.figures() = {{"vertices", result.mesh.num_vertices()}, {"faces", result.mesh.num_faces()},
                     {"edge_mm", {{"p1", q(0.01)}, {"median", q(0.5)}, {"p99", q(0.99)}}}};
    return 0;
  });
}
