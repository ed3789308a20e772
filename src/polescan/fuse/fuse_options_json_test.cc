#include "polescan/fuse/fuse_options_json.h"

#include <gtest/gtest.h>

#include "polescan/util/options_json_testing.h"

namespace polescan {
namespace {

TEST(FuseOptionsJson, FuseOptionsRoundTrip) { testing::ExpectJsonRoundTrip<FuseOptions>(14); }
TEST(FuseOptionsJson, SlotAlignmentOptionsRoundTrip) { testing::ExpectJsonRoundTrip<SlotAlignmentOptions>(8); }
TEST(FuseOptionsJson, CloudTruthOptionsRoundTrip) { testing::ExpectJsonRoundTrip<CloudTruthOptions>(4); }

}  // namespace
}  // namespace polescan
