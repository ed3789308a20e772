#include "polescan/calib/calib_options_json.h"

namespace polescan {

POLESCAN_DEFINE_OPTIONS_JSON(CornerDetectionOptions)
POLESCAN_DEFINE_OPTIONS_JSON(SurfacePointOptions)
POLESCAN_DEFINE_OPTIONS_JSON(RobustFitOptions)
POLESCAN_DEFINE_OPTIONS_JSON(RigCalibrationOptions)
POLESCAN_DEFINE_OPTIONS_JSON(BoardCalibrationOptions)

}  // namespace polescan
