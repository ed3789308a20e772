#include "polescan/mesh/mesh_options_json.h"

namespace polescan {

POLESCAN_DEFINE_OPTIONS_JSON(MarchingOptions)

}  // namespace polescan
