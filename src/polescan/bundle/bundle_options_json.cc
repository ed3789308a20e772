#include "polescan/bundle/bundle_options_json.h"

namespace polescan {

POLESCAN_DEFINE_OPTIONS_JSON(CaptureWriterOptions)
POLESCAN_DEFINE_OPTIONS_JSON(RangeWriterOptions)
POLESCAN_DEFINE_OPTIONS_JSON(TestCardOptions)

}  // namespace polescan
