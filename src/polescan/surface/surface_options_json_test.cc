#include "polescan/surface/surface_options_json.h"

#include <gtest/gtest.h>

#include "polescan/util/options_json_testing.h"

namespace polescan {
namespace {

TEST(SurfaceOptionsJson, EveryStructRoundTrips) {
  testing::ExpectJsonRoundTrips<SurfaceOptions, AccuracyOptions>({11, 4});
}

}  // namespace
}  // namespace polescan
