#include "polescan/body/body_options_json.h"

namespace polescan {

POLESCAN_DEFINE_OPTIONS_JSON(GenerateBodyOptions)

}  // namespace polescan
