// polescan-body: generate a body mesh and its true measurements.
//
//   polescan-body --median male --out body.ply --truth truth.json
//   polescan-body --sample 12 --seed 7 [--sex female] --out body.ply
//   polescan-body --body PARAMS.json --out body.ply
//   polescan-body --report --count 20 --seed 7
#include <iostream>

#include <fmt/format.h>

#include "polescan/body/body_generator.h"
#include "polescan/body/body_options_json.h"
#include "polescan/measure/body_measurements.h"
#include "polescan/mesh/mesh_io.h"
#include "polescan/util/atomic_file.h"
#include "polescan/util/error.h"
#include "polescan/util/provenance.h"
#include "polescan/util/timer.h"
#include "polescan/util/version.h"
#include "tools/common/cli.h"

namespace polescan {
namespace {

nlohmann::json BodyFigures(const GeneratedBody& body) {
  nlohmann::json measurements = nlohmann::json::object();
  for (const std::string& key : BodyMeasurementKeys(body.sex)) {
    measurements[key] = {{"measured_mm", body.measured_mm.at(key)}};
    if (body.targets_mm.count(key)) {
      measurements[key]["target_mm"] = body.targets_mm.at(key);
      measurements[key]["deviation_mm"] = body.deviation_mm.at(key);
    }
  }
  return {{"id", body.id}, {"sex", ToString(body.sex)}, {"vertices", body.mesh.num_vertices()},
          {"faces", body.mesh.num_faces()}, {"iterations", body.iterations}, {"converged", body.converged},
          {"measurements", measurements}, {"max_abs_deviation_mm", body.MaxAbsDeviation()},
          {"tolerance_mm", body.tolerance_mm}};
}

void PrintTable(const GeneratedBody& body, double seconds) {
  std::cout << fmt::format("body {} ({}): {} vertices, {} faces, {} iterations, {:.2f} s{}\n", body.id,
                           ToString(body.sex), body.mesh.num_vertices(), body.mesh.num_faces(), body.iterations,
                           seconds, body.converged ? "" : "  NOT CONVERGED");
  std::cout << "  measurement        target (mm)   measured (mm)   deviation (mm)\n";
  // The targets, then the measurements the generator takes without fitting them.
  for (const std::string& key : BodyMeasurementKeys(body.sex)) {
    if (body.targets_mm.count(key)) {
      std::cout << fmt::format("  {:<17} {:>12.1f}   {:>13.2f}   {:>+14.2f}\n", key, body.targets_mm.at(key),
                               body.measured_mm.at(key), body.deviation_mm.at(key));
    } else {
      std::cout << fmt::format("  {:<17} {:>12}   {:>13.2f}   {:>14}\n", key, "-", body.measured_mm.at(key), "-");
    }
  }
  std::cout << fmt::format("  worst |deviation| {:.2f} mm (tolerance {:.2f} mm)\n", body.MaxAbsDeviation(),
                           body.tolerance_mm);
}

GeneratedBody Generate(const BodyParameters& parameters, const GenerateBodyOptions& options, double* seconds) {
  const Stopwatch stopwatch;
  GeneratedBody body = GenerateBody(parameters, options);
  *seconds = stopwatch.Seconds();
  return body;
}

int Report(int count, std::uint64_t seed, const GenerateBodyOptions& options, cli::RunSummary* run) {
  nlohmann::json subjects = nlohmann::json::array();
  std::cout << fmt::format("{} sampled subjects (seed {}), alternating male and female; grid {:g} mm\n", count, seed,
                           options.grid_mm);
  std::cout << "  subject        sex      worst |dev| (mm)  measurement          iterations  faces     time (s)\n";
  double worst = 0, sum = 0, sum_all = 0, time = 0;
  int values = 0, not_converged = 0;
  for (int i = 0; i < count; ++i) {
    const Sex sex = i % 2 == 0 ? Sex::kMale : Sex::kFemale;
    double seconds = 0;
    const GeneratedBody body = Generate(SampleBody(sex, seed, i), options, &seconds);
    std::string worst_key;
    double subject_worst = -1;
    for (const auto& [key, d] : body.deviation_mm) {
      if (std::abs(d) > subject_worst) {
        subject_worst = std::abs(d);
        worst_key = key;
      }
      sum_all += std::abs(d);
      ++values;
    }
    worst = std::max(worst, subject_worst);
    sum += subject_worst;
    time += seconds;
    not_converged += !body.converged;
    subjects.push_back({{"id", body.id}, {"sex", ToString(sex)}, {"max_abs_deviation_mm", subject_worst},
                        {"worst_measurement", worst_key}, {"iterations", body.iterations},
                        {"faces", body.mesh.num_faces()}, {"converged", body.converged}, {"wall_seconds", seconds}});
    std::cout << fmt::format("  {:<14} {:<8} {:>16.2f}  {:<20} {:>10}  {:>8}  {:>7.2f}\n", body.id, ToString(sex),
                             subject_worst, worst_key, body.iterations, body.mesh.num_faces(), seconds);
  }
  std::cout << fmt::format("summary: worst |deviation| over all subjects {:.2f} mm; mean of the per-subject worst "
                           "{:.2f} mm; mean |deviation| over all {} values {:.3f} mm; {} not converged to {:g} mm; "
                           "{:.2f} s per body\n",
                           worst, sum / std::max(count, 1), values, sum_all / std::max(values, 1), not_converged,
                           options.tolerance_mm, time / std::max(count, 1));
  nlohmann::json provenance_options = ToJson(options);
  provenance_options["count"] = count;
  provenance_options["seed"] = seed;
  run->figures() = {{"subjects", subjects},
                    {"max_abs_deviation_mm", worst},
                    {"mean_subject_max_abs_deviation_mm", sum / std::max(count, 1)},
                    {"values", values},
                    {"mean_abs_deviation_mm", cli::StatisticOver(values, sum_all / std::max(values, 1))},
                    {"not_converged", not_converged},
                    {"tolerance_mm", options.tolerance_mm}};
  Provenance provenance = Provenance::ForTool("polescan-body");
  provenance.options = provenance_options;
  run->RecordProvenance(provenance);
  run->AddStageSeconds("generate", time);
  return 0;
}

}  // namespace
}  // namespace polescan

int main(int argc, char** argv) {
  using namespace polescan;
  cli::Tool tool("body", "Generate a parametric human body (closed mesh) with its true measurements.");
  CLI::App& app = tool.app();
  std::string median, sex_text, body_path, out_path, truth_path;
  int sample = -1, count = 20;
  std::uint64_t seed = 0;
  bool report = false;
  GenerateBodyOptions options;
  auto* median_option = app.add_option("--median", median, "The ANSUR II median man or woman: male or female")
                            ->check(CLI::IsMember({"male", "female"}));
  auto* sample_option = app.add_option("--sample", sample, "Subject index N of a sampled population")->check(CLI::NonNegativeNumber);
  auto* seed_option = app.add_option("--seed", seed, "Seed of the sampled population (with --sample or --report)");
  app.add_option("--sex", sex_text, "Sex of the sampled subject (default male)")->check(CLI::IsMember({"male", "female"}));
  auto* body_option = app.add_option("--body", body_path, "A body description (format/body.md)");
  auto* report_option = app.add_flag("--report", report,
                                     "Generate --count sampled subjects (alternating male and female) and report how "
                                     "close each lands to its targets");
  app.add_option("--count", count, "Subjects in --report (default 20)")->check(CLI::Range(1, 100000));
  app.add_option("--out", out_path, "Write the mesh here (binary PLY with per-vertex part labels)");
  app.add_option("--truth", truth_path, "Write the true measurements, targets and landmarks here (JSON)");
  app.add_option("--grid-mm", options.grid_mm, "Marching cell size, mm (default 3.5)");
  app.add_option("--tolerance-mm", options.tolerance_mm, "Stop iterating when every target is this close, mm (default 0.5)");
  app.add_option("--max-iterations", options.max_iterations, "Measurements before giving up (default 12)");
  median_option->excludes(sample_option)->excludes(body_option)->excludes(report_option);
  sample_option->excludes(body_option)->excludes(report_option);
  body_option->excludes(report_option);
  (void)seed_option;
  return tool.Run(argc, argv, [&] {
    options.Check();
    if (report) return Report(count, seed, options, &tool.summary());
    BodyParameters parameters;
    if (!median.empty()) {
      parameters = MedianBody(SexFromString(median, "--median"));
    } else if (sample >= 0) {
      parameters = SampleBody(sex_text.empty() ? Sex::kMale : SexFromString(sex_text, "--sex"), seed, sample);
    } else if (!body_path.empty()) {
      parameters = LoadBodyParameters(body_path);
    } else {
      throw InputError("one of --median, --sample, --body or --report is required (see --help)");
    }
    double seconds = 0;
    const GeneratedBody body = Generate(parameters, options, &seconds);
    PrintTable(body, seconds);
    if (!out_path.empty()) {
      PlyWriteOptions ply;
      ply.comment = VersionLine("body") + ", body " + body.id;
      WritePly(out_path, body.mesh, ply);
    }
    Provenance provenance = Provenance::ForTool("polescan-body");
    provenance.options = ToJson(options);
    if (!median.empty()) provenance.options["median"] = median;
    if (sample >= 0) {
      provenance.options["sample"] = sample;
      provenance.options["seed"] = seed;
      provenance.options["sex"] = ToString(parameters.sex);
    }
    if (!body_path.empty()) provenance.AddInput("body", body_path);
    cli::RunSummary& run = tool.summary();
    run.RecordProvenance(provenance);
    run.AddStageSeconds("generate", seconds);
    run.figures() = BodyFigures(body);
    if (!out_path.empty()) run.AddOutput("mesh", out_path);
    if (!truth_path.empty()) {
      run.AddOutput("truth", truth_path);
      nlohmann::json truth = body.ToTruthJson();
      truth["provenance"] = provenance.ToJson();
      WriteFileAtomically(truth_path, truth.dump(2) + "\n");
    }
    return 0;
  });
}
