#include "polescan/surface/surface_options_json.h"

namespace polescan {

POLESCAN_DEFINE_OPTIONS_JSON(SurfaceOptions)
POLESCAN_DEFINE_OPTIONS_JSON(AccuracyOptions)

}  // namespace polescan
