#include "polescan/calib/calib_options_json.h"

#include <gtest/gtest.h>

#include "polescan/util/options_json_testing.h"

namespace polescan {
namespace {

TEST(CalibOptionsJson, EveryStructRoundTrips) {
  testing::ExpectJsonRoundTrips<CornerDetectionOptions, SurfacePointOptions, RobustFitOptions, RigCalibrationOptions,
                                BoardCalibrationOptions>({7, 4, 5, 7 + 4 + 5 + 11, 5});
}

}  // namespace
}  // namespace polescan
