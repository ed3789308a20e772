// Surface landmarks of a generated body (measure/body_measurements.h names
// plus more), found on BodyShape's implicit surface by rays cast from inner
// points the builders placed (BodyShape::anatomy()).
//
//   const BodyShape shape(parameters, controls);
//   const Landmarks landmarks = FindBodyLandmarks(shape);  // "crotch", "acromion_left", ...
#pragma once

#include "polescan/body/body_shape.h"
#include "polescan/measure/body_measurements.h"

namespace polescan {

// InternalError when a landmark's ray misses the surface.
Landmarks FindBodyLandmarks(const BodyShape& shape);

}  // namespace polescan
