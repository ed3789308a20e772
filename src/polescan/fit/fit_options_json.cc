#include "polescan/fit/fit_options_json.h"

namespace polescan {

POLESCAN_DEFINE_OPTIONS_JSON(FitOptions)

}  // namespace polescan
