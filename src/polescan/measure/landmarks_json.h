// Named landmarks as JSON, the one form every file uses (truth.json's
// subject.landmarks_mm, fit.json's landmarks_mm): {"crotch": [x, y, z], ...}, mm.
#pragma once

#include <nlohmann/json.hpp>

#include "polescan/measure/body_measurements.h"
#include "polescan/util/json.h"

namespace polescan {

nlohmann::json LandmarksToJson(const Landmarks& landmarks);
// InputError naming the field when an entry is not three numbers.
Landmarks LandmarksFromJson(const JsonField& json);

}  // namespace polescan
