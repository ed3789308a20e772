#include "polescan/calib/calib_options_json.h"

#include <gtest/gtest.h>

#include "polescan/util/options_json_testing.h"

namespace polescan {
namespace {

TEST(CalibOptionsJson, CornerDetectionOptionsRoundTrip) { testing::ExpectJsonRoundTrip<CornerDetectionOptions>(7); }
TEST(CalibOptionsJson, SurfacePointOptionsRoundTrip) { testing::ExpectJsonRoundTrip<SurfacePointOptions>(4); }
TEST(CalibOptionsJson, RobustFitOptionsRoundTrip) { testing::ExpectJsonRoundTrip<RobustFitOptions>(5); }
TEST(CalibOptionsJson, RigCalibrationOptionsRoundTrip) { testing::ExpectJsonRoundTrip<RigCalibrationOptions>(7 + 4 + 5 + 11); }
TEST(CalibOptionsJson, BoardCalibrationOptionsRoundTrip) { testing::ExpectJsonRoundTrip<BoardCalibrationOptions>(5); }

}  // namespace
}  // namespace polescan
