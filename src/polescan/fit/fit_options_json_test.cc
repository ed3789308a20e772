#include "polescan/fit/fit_options_json.h"

#include <gtest/gtest.h>

#include "polescan/util/options_json_testing.h"

namespace polescan {
namespace {

TEST(FitOptionsJson, EveryStructRoundTrips) { testing::ExpectJsonRoundTrips<FitOptions>({14}); }

}  // namespace
}  // namespace polescan
