// What `polescan-verify` checks: a study's products, byte for byte, against
// the same study recomputed from its archived inputs (captures, truth,
// subjects.csv, options, target, template) in a scratch folder; for each
// product that differs, the stage that made it and the reason its records
// show (tool version, options, an input, or none: altered after it was made).
#pragma once

#include <string>
#include <vector>

namespace polescan::farm {

// The study's products (relative paths, sorted): every stage output under
// work/ and calibration/, and results/ (summary.json compared
// without its "timing" member). Logs, run records and caches are not products.
std::vector<std::string> ListProducts(const std::string& study);

struct ProductDifference {
  std::string path;    // relative to the study
  std::string stage;   // "fuse", "calibrate", "results"
  std::string unit;    // the subject stem or session
  std::string reason;  // one line
};

// Compares the products of `study` with those of `recomputed`.
std::vector<ProductDifference> CompareStudies(const std::string& study, const std::string& recomputed);

// Files a killed tool left beside its outputs (".<name>.partial-<pid>-<n>").
std::vector<std::string> ListPartialLeftovers(const std::string& study);

// Makes `scratch` a study with the archived inputs of `study` (captures and
// truth linked, not copied; the small inputs copied) and a Makefile for the
// tools in `bin_dir` and the rules `farm_mk`.
void PrepareRecomputation(const std::string& study, const std::string& scratch, const std::string& bin_dir,
                          const std::string& farm_mk);

}  // namespace polescan::farm
