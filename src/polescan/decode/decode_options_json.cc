#include "polescan/decode/decode_options_json.h"

namespace polescan {

POLESCAN_DEFINE_OPTIONS_JSON(SpaceCodeOptions)
POLESCAN_DEFINE_OPTIONS_JSON(DecodeOptions)

}  // namespace polescan
