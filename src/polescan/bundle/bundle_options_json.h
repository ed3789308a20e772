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

POLESCAN_OPTIONS_FIELDS(CaptureWriterOptions, deflate_level, shuffle)

POLESCAN_OPTIONS_FIELDS(RangeWriterOptions, deflate_level, chunk_rows)

POLESCAN_OPTIONS_FIELDS(TestCardOptions, distance_mm, ambient, lit)

POLESCAN_DECLARE_OPTIONS_JSON(CaptureWriterOptions)
POLESCAN_DECLARE_OPTIONS_JSON(RangeWriterOptions)
POLESCAN_DECLARE_OPTIONS_JSON(TestCardOptions)

}  // namespace polescan
