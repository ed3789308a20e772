#include "polescan/import/import_options_json.h"

namespace polescan {

POLESCAN_DEFINE_OPTIONS_JSON(CalibrationKeys)
POLESCAN_DEFINE_OPTIONS_JSON(ProcamCalibrationOptions)
POLESCAN_DEFINE_OPTIONS_JSON(ImportOptions)

}  // namespace polescan
