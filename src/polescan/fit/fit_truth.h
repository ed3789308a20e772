// A fit's figures, and the fit against a simulated capture's truth: distance
// of the fitted surface to the true one over the captured area (per region)
// and over the holes, each curve checked against the true body parts, and
// the landmarks against the true ones.
//
//   const FitTruthReport r = CompareFitWithTruth(fit, posed_truth_mesh, posed_true_landmarks);
//   r.captured.mean_mm   // fit surface samples with data, to the true surface
#pragma once

#include <ostream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "polescan/fit/fit_model.h"

namespace polescan {

struct FitDistance {
  long long count = 0;
  double mean_mm = 0, p99_mm = 0, max_mm = 0;
};

struct FitTruthReport {
  FitDistance captured;                 // samples of supported fit faces and vertices
  FitDistance holes;                    // samples where the fit bridged a hole
  std::vector<FitDistance> regions;     // captured, by region id
  struct Curve {
    std::string name;
    // Fraction of its vertices whose nearest true vertex is in one of the
    // curve's regions (for the hip level also the thighs: the generator
    // labels the lower buttocks as thigh).
    double on_regions = 0;
  };
  std::vector<Curve> curves;            // empty when the truth has no part labels
  struct Landmark {
    std::string name;
    double error_mm = 0;
  };
  std::vector<Landmark> landmarks;      // those the truth has too
};

// The fit's own figures: frame, per-region residuals, landmarks, timing.
nlohmann::json FitFiguresJson(const FitResult& fit);

// `truth` and `true_landmarks` in the fit's frame (the cloud's reference
// slot). Distances are capped at 50 mm.
FitTruthReport CompareFitWithTruth(const FitResult& fit, const TriangleMesh& truth, const Landmarks& true_landmarks);

nlohmann::json FitTruthJson(const FitTruthReport& report);
void PrintFitTruth(const FitTruthReport& report, std::ostream& out);

}  // namespace polescan
