#include "polescan/fuse/fuse_options_json.h"

namespace polescan {

POLESCAN_DEFINE_OPTIONS_JSON(FuseOptions)
POLESCAN_DEFINE_OPTIONS_JSON(SlotAlignmentOptions)
POLESCAN_DEFINE_OPTIONS_JSON(CloudTruthOptions)

}  // namespace polescan
