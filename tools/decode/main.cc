// polescan-decode CAPTURE.h5 --out RANGE.h5 [--truth DIR]: decodes every
// rangefinder's pattern stack with sub-stripe precision, triangulates it and
// writes a range bundle (format/range-bundle.md). With --truth (a simulated
// capture's truth folder) it prints the error of every view against it.
#include <algorithm>
#include <filesystem>
#include <iostream>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "polescan/bundle/range_bundle.h"
#include "polescan/bundle/truth_bundle.h"
#include "polescan/decode/decode_capture.h"
#include "polescan/decode/decode_options_json.h"
#include "polescan/decode/truth_check.h"
#include "polescan/util/error.h"
#include "tools/common/cli.h"
#include "tools/common/range_tables.h"

int main(int argc, char** argv) {
  using namespace polescan;
  cli::Tool tool("decode", "Decode a capture bundle into a range bundle (points, projector coordinates, masks).");
  CLI::App& app = tool.app();
  std::string capture_path, out_path, truth_dir;
  DecodeOptions options;
  bool whole_stripe = false;
  app.add_option("CAPTURE", capture_path, "capture bundle (.h5), opened read-only")->required();
  app.add_option("--out", out_path, "range bundle to write (.h5)")->required();
  app.add_option("--truth", truth_dir, "a simulated capture's truth folder: print each view's error against it");
  app.add_flag("--whole-stripe", whole_stripe, "plain whole-stripe decode (stripe centres), for comparison");
  app.add_option("--min-contrast", options.space_code.min_contrast, "white - black below this fraction of full scale is masked");
  app.add_option("--window-px", options.space_code.window_px, "half window of the sub-stripe fit, pixels (1..8)");
  app.add_option("--wide-window-px", options.space_code.wide_window_px,
                 "wider half window for pixels with too few edges in the first (0: never; up to 8)");
  app.add_option("--max-residual-stripes", options.space_code.max_residual_stripes, "largest RMS residual of the fit, stripes");
  app.add_option("--interference-ratio", options.space_code.interference_ratio,
                 "medium-bit swing below this fraction of the pixel's largest medium swing marks foreign light (0: off)");
  app.add_option("--interference-coarse-ratio", options.space_code.interference_coarse_ratio,
                 "coarsest-bit swing below this fraction of white - black marks foreign light (0: off)");
  app.add_option("--interference-grow-ratio", options.space_code.interference_grow_ratio,
                 "looser bound by which the interference mark spreads to neighbours (0: no spreading)");
  app.add_option("--failed-neighbours", options.space_code.failed_neighbours,
                 "mask a pixel when at least this many of its 8 neighbours failed the fit's tests (0: off)");
  app.add_option("--interference-noise-sigmas", options.space_code.interference_noise_sigmas,
                 "a swing falls short of the interference bounds only by more than this many noise sigmas (0: off)");
  bool no_fallback = false;
  app.add_flag("--no-fallback", no_fallback,
               "mask the pixels whose sub-stripe fits fail instead of keeping their noise fit or code");
  app.add_option("--fallback-window-px", options.space_code.fallback_window_px,
                 "noise fit: half window along the scan line, pixels (window-px..8)");
  app.add_option("--weak-edge-sigmas", options.space_code.weak_edge_sigmas,
                 "noise fit: a sign change is a weak edge when its step is at least this many noise sigmas");
  app.add_option("--noise-fit-max-chi2", options.space_code.noise_fit_max_chi2,
                 "noise fit: largest chi^2 per degree of freedom");
  app.add_option("--noise-fit-max-sigma-stripes", options.space_code.noise_fit_max_sigma_stripes,
                 "noise fit: largest predicted sigma of the coordinate, stripes");
  app.add_option("--stripe-average-px", options.space_code.stripe_average_px,
                 "code fallback: sum each bit along the stripes over this many pixels either side (0: the pixel's own bits)");
  app.add_option("--certain-bit-sigmas", options.space_code.certain_bit_sigmas,
                 "code fallback: a bit is certain when its sum is at least this many sigmas of its error");
  app.add_option("--systematic-fraction", options.space_code.systematic_fraction,
                 "code fallback: systematic error of a bit's d, fraction of white - black per pixel");
  app.add_option("--max-block-bits", options.space_code.max_block_bits,
                 "code fallback: at most this many uncertain finest bits (a block of 2^k stripes)");
  app.add_option("--foreign-code-tolerance-mm", options.foreign_code_tolerance_mm,
                 "experimental: mask points whose code, read as a slot-mate's, lands on its measured surface within this, mm (0: off)");
  app.add_option("--floating-fragment-max-px", options.floating_fragment_max_px,
                 "mask range-image fragments below this size floating in front of their surroundings (0: off)");
  app.add_option("--floating-jump-mm", options.floating_jump_mm, "how far in front a floating fragment lies, mm");
  app.add_option("--max-ray-gap-mm", options.max_ray_gap_mm, "two coded axes: largest camera-projector ray gap, mm");
  app.add_option("--min-depth-mm", options.min_depth_mm, "nearest accepted point along the camera axis, mm");
  app.add_option("--max-depth-mm", options.max_depth_mm, "farthest accepted point along the camera axis, mm");
  return tool.Run(argc, argv, [&] {
    options.space_code.sub_stripe = !whole_stripe;
    options.space_code.fallback = !no_fallback;
    std::string why;
    if (!options.Check(&why)) throw InputError("options: " + why);
    // Read the truth first: a bad truth folder must not leave a range bundle behind.
    std::vector<RangefinderTruth> truth;
    if (!truth_dir.empty()) truth = ReadRangeTruth((std::filesystem::path(truth_dir) / "range_truth.h5").string());
    DecodeSummary summary;
    const RangeBundle range = DecodeCapture(capture_path, options, &summary);
    std::vector<ViewError> errors;
    if (!truth.empty()) errors = CompareWithTruth(range, truth);
    WriteRangeBundle(out_path, range);
    cli::RunSummary& run = tool.summary();
    run.RecordProvenance(range.provenance);
    run.AddOutput("range", out_path);
    run.AddStageSeconds("decode", summary.total_s);
    run.AddStageSeconds("foreign_code_check", summary.foreign_code_s);
    nlohmann::json& figures = run.figures();
    figures = {{"rangefinders", range.rangefinders.size()}, {"valid_points", summary.valid_points},
               {"views", nlohmann::json::array()}, {"reasons", cli::ReasonTableJson(summary.reasons)},
               {"empty_rangefinders", summary.empty_rangefinders},
               {"calibration_mismatch", summary.calibration_mismatch}};
    for (const RangefinderDecodeSummary& s : summary.rangefinders) {
      const double full_scale = range.rangefinders.empty() ? 0 : range.rangefinders.front().full_scale();
      figures["views"].push_back(
          {{"id", s.id}, {"pixels", s.pixels}, {"valid", s.counts.valid}, {"low_contrast", s.counts.low_contrast},
           {"saturated", s.counts.saturated}, {"impossible_code", s.counts.impossible_code},
           {"unreliable_bit", s.counts.unreliable_bit}, {"inconsistent", s.counts.inconsistent},
           {"interfered", s.counts.interfered}, {"foreign_codes", s.foreign_codes}, {"floating", s.floating},
           {"decoded", s.decoded}, {"not_triangulated", s.not_triangulated},
           {"median_ray_gap_mm", s.median_ray_gap_mm}, {"read_seconds", s.read_s}, {"decode_seconds", s.decode_s},
           {"triangulate_seconds", s.triangulate_s}, {"noise_sigma_at_zero", s.noise.Sigma(0)},
           {"noise_sigma_at_full_scale", s.noise.Sigma(full_scale)}, {"reasons", cli::ReasonTableJson(s.reasons)}});
    }
    std::cout << fmt::format("{} -> {}: {} rangefinders, {} points, {:.2f} s (foreign-code check {:.2f} s)\n",
                             capture_path, out_path, range.rangefinders.size(), summary.valid_points, summary.total_s,
                             summary.foreign_code_s);
    std::cout << "  rangefinder      valid  low-contrast  saturated  impossible  unreliable  inconsistent  interfered (foreign code)   read s  "
                 "decode s  triangulate s   noise sigma at 0 / full scale\n";
    for (const RangefinderDecodeSummary& s : summary.rangefinders) {
      const double full_scale = range.rangefinders.empty() ? 0 : range.rangefinders.front().full_scale();
      std::cout << fmt::format("  {:<10} {:>10} {:>13} {:>10} {:>11} {:>11} {:>13} {:>11} ({:>6}) {:>8.3f} {:>9.3f} {:>14.3f}"
                               "   {:.2f} / {:.2f}\n",
                               s.id, s.counts.valid, s.counts.low_contrast, s.counts.saturated, s.counts.impossible_code,
                               s.counts.unreliable_bit, s.counts.inconsistent, s.counts.interfered, s.foreign_codes,
                               s.read_s, s.decode_s, s.triangulate_s, s.noise.Sigma(0), s.noise.Sigma(full_scale));
    }
    std::vector<cli::NamedReasonTable> tables;
    for (const RangefinderDecodeSummary& s : summary.rangefinders) tables.emplace_back(s.id, s.reasons);
    std::cout << cli::FormatEstimateAndReasonTables(tables) << cli::FormatRegionTable(summary.reasons);
    for (const RangefinderDecodeSummary& s : summary.rangefinders) {
      if (std::find(summary.calibration_mismatch.begin(), summary.calibration_mismatch.end(), s.id) ==
          summary.calibration_mismatch.end()) {
        continue;
      }
      spdlog::warn("{}: rangefinder {}: {} of {} decoded pixels do not triangulate{}: the calibration (intrinsics, "
                   "camera_from_projector) does not fit the codes",
                   capture_path, s.id, s.not_triangulated, s.decoded,
                   s.median_ray_gap_mm > 0 ? fmt::format(" (camera and projector rays pass a median {:.0f} mm apart, "
                                                         "limit {:.0f} mm)", s.median_ray_gap_mm, options.max_ray_gap_mm)
                                           : std::string());
    }
    for (const std::string& id : summary.empty_rangefinders) {
      spdlog::warn("{}: rangefinder {} has no valid pixel (dark or unlit stack): its range image is empty", capture_path, id);
    }
    if (!errors.empty()) {
      std::cout << "error against the truth (valid points on surface lit by the own projector only; mm along the ray;\n"
                   "RMS, p99, max and > 5 mm over the sub-stripe points, then the codes' > 5 mm):\n";
      std::cout << "  rangefinder   lit px   valid on lit  RMS @0.8-1.2 m (n)      RMS    p99    max  > 5 mm   "
                   "codes (> 5 mm)   valid but shadowed / no surface / interfered (> 5 mm)\n";
      for (const ViewError& e : errors) {
        const std::string at_1m = e.near_1m ? fmt::format("{:>9.3f} ({:>7})", e.rms_1m_mm, e.near_1m) : "no points        ";
        const std::string rms = e.sub_stripe ? fmt::format("{:>8.3f} {:>6.3f} {:>6.2f}", e.rms_mm, e.p99_mm, e.max_mm)
                                             : "       no points     ";
        std::cout << fmt::format("  {:<10} {:>9} {:>14} {} {} {:>7}   {:>6} ({:>5})   {} / {} / {} ({})\n", e.id, e.lit,
                                 e.valid_lit, at_1m, rms, e.over_5mm, e.codes, e.codes_over_5mm, e.valid_shadowed,
                                 e.valid_no_surface, e.valid_interfered, e.interfered_over_5mm);
      }
      nlohmann::json& truth_figures = figures["truth"] = {{"views", nlohmann::json::array()}};
      for (const ViewError& e : errors) {
        nlohmann::json estimates = nlohmann::json::object();
        for (int k = 1; k < kRangeEstimateCount; ++k) {
          estimates[NameOf(RangeEstimate(k))] = {
              {"points", e.estimate_points[k]}, {"rms_mm", cli::StatisticOver(e.estimate_points[k], e.estimate_rms_mm[k])},
              {"over_5mm", e.estimate_over_5mm[k]}};
        }
        truth_figures["views"].push_back(
            {{"id", e.id}, {"lit", e.lit}, {"valid", e.valid}, {"valid_lit", e.valid_lit}, {"near_1m", e.near_1m},
             {"rms_1m_mm", cli::StatisticOver(e.near_1m, e.rms_1m_mm)}, {"sub_stripe", e.sub_stripe},
             {"rms_mm", cli::StatisticOver(e.sub_stripe, e.rms_mm)}, {"p99_mm", cli::StatisticOver(e.sub_stripe, e.p99_mm)},
             {"max_mm", cli::StatisticOver(e.sub_stripe, e.max_mm)}, {"over_5mm", e.over_5mm}, {"codes", e.codes},
             {"codes_over_5mm", e.codes_over_5mm}, {"valid_no_surface", e.valid_no_surface},
             {"valid_shadowed", e.valid_shadowed}, {"valid_interfered", e.valid_interfered},
             {"interfered_pixels", e.interfered_pixels}, {"interfered_over_5mm", e.interfered_over_5mm},
             {"estimates", estimates}});
      }
      // Per estimate, every view together.
      std::int64_t points[kRangeEstimateCount] = {}, over[kRangeEstimateCount] = {};
      double sum2[kRangeEstimateCount] = {};
      for (const ViewError& e : errors) {
        for (int k = 0; k < kRangeEstimateCount; ++k) {
          points[k] += e.estimate_points[k];
          over[k] += e.estimate_over_5mm[k];
          sum2[k] += e.estimate_rms_mm[k] * e.estimate_rms_mm[k] * double(e.estimate_points[k]);
        }
      }
      std::cout << "error per estimate (every view; valid points on surface lit by the own projector only):\n";
      std::cout << "  estimate         points      RMS  > 5 mm\n";
      nlohmann::json& all_estimates = truth_figures["estimates"] = nlohmann::json::object();
      for (int k = 1; k < kRangeEstimateCount; ++k) {
        all_estimates[NameOf(RangeEstimate(k))] = {
            {"points", points[k]},
            {"rms_mm", cli::StatisticOver(points[k], points[k] ? std::sqrt(sum2[k] / double(points[k])) : 0.0)},
            {"over_5mm", over[k]}};
        std::cout << fmt::format("  {:<12} {:>10} {:>8} {:>7}\n", NameOf(RangeEstimate(k)), points[k],
                                 points[k] ? fmt::format("{:.3f}", std::sqrt(sum2[k] / double(points[k]))) : "no points",
                                 over[k]);
      }
    }
    return 0;
  });
}
