// SurfaceOptions (Poisson) and AccuracyOptions to and from JSON
// (util/options_json.h), every field under its own name.
// polescan-poisson-mesh records ToJson(options) as its provenance.
#pragma once

#include <nlohmann/json.hpp>

#include "polescan/surface/mesh_accuracy.h"
#include "polescan/surface/poisson.h"
#include "polescan/util/json.h"
#include "polescan/util/options_json.h"

namespace polescan {

template <class Visitor>
void VisitFields(Visitor& visit, SurfaceOptions& options) {
  visit("depth", options.depth);
  visit("scale", options.scale);
  visit("point_weight", options.point_weight);
  visit("band_cells", options.band_cells);
  visit("max_iterations", options.max_iterations);
  visit("tolerance", options.tolerance);
  visit("far_distance_mm", options.far_distance_mm);
  visit("collapse_fraction", options.collapse_fraction);
  visit("project_vertices", options.project_vertices);
  visit("cut_at_floor", options.cut_at_floor);
  visit("floor_z_mm", options.floor_z_mm);
}

template <class Visitor>
void VisitFields(Visitor& visit, AccuracyOptions& options) {
  visit("captured_mm", options.captured_mm);
  visit("truth_samples", options.truth_samples);
  visit("max_distance_mm", options.max_distance_mm);
  visit("seed", options.seed);
}

nlohmann::json ToJson(const SurfaceOptions& options);
void FromJson(const JsonField& json, SurfaceOptions* options);
nlohmann::json ToJson(const AccuracyOptions& options);
void FromJson(const JsonField& json, AccuracyOptions* options);

}  // namespace polescan
