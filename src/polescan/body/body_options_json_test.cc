#include "polescan/body/body_options_json.h"

#include <gtest/gtest.h>

#include "polescan/util/options_json_testing.h"

namespace polescan {
namespace {

TEST(BodyOptionsJson, EveryStructRoundTrips) { testing::ExpectJsonRoundTrips<GenerateBodyOptions>({4}); }

}  // namespace
}  // namespace polescan
