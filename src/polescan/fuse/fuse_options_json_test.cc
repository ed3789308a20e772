#include "polescan/fuse/fuse_options_json.h"

#include <gtest/gtest.h>

#include "polescan/util/options_json_testing.h"

namespace polescan {
namespace {

TEST(FuseOptionsJson, EveryStructRoundTrips) {
  testing::ExpectJsonRoundTrips<FuseOptions, SlotAlignmentOptions, CloudTruthOptions>({14, 8, 4});
}

}  // namespace
}  // namespace polescan
