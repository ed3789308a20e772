#include "polescan/surface/surface_options_json.h"

#include <gtest/gtest.h>

#include "polescan/util/options_json_testing.h"

namespace polescan {
namespace {

TEST(SurfaceOptionsJson, SurfaceOptionsRoundTrip) { testing::ExpectJsonRoundTrip<SurfaceOptions>(11); }
TEST(SurfaceOptionsJson, AccuracyOptionsRoundTrip) { testing::ExpectJsonRoundTrip<AccuracyOptions>(4); }

}  // namespace
}  // namespace polescan
