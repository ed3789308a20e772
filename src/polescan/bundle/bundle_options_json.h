// The bundle writers' options and the test card's to and from JSON
// (util/options_json.h), every field under its own name.
#pragma once

#include <nlohmann/json.hpp>

#include "polescan/bundle/capture_bundle.h"
#include "polescan/bundle/range_bundle.h"
#include "polescan/bundle/test_card.h"
#include "polescan/util/json.h"
#include "polescan/util/options_json.h"

namespace polescan {

template <class Visitor>
void VisitFields(Visitor& visit, CaptureWriterOptions& options) {
  visit("deflate_level", options.deflate_level);
  visit("shuffle", options.shuffle);
}

template <class Visitor>
void VisitFields(Visitor& visit, RangeWriterOptions& options) {
  visit("deflate_level", options.deflate_level);
  visit("chunk_rows", options.chunk_rows);
}

template <class Visitor>
void VisitFields(Visitor& visit, TestCardOptions& options) {
  visit("distance_mm", options.distance_mm);
  visit("ambient", options.ambient);
  visit("lit", options.lit);
}

nlohmann::json ToJson(const CaptureWriterOptions& options);
void FromJson(const JsonField& json, CaptureWriterOptions* options);
nlohmann::json ToJson(const RangeWriterOptions& options);
void FromJson(const JsonField& json, RangeWriterOptions* options);
nlohmann::json ToJson(const TestCardOptions& options);
void FromJson(const JsonField& json, TestCardOptions* options);

}  // namespace polescan
