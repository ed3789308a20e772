#include "polescan/bundle/bundle_options_json.h"

#include <gtest/gtest.h>

#include "polescan/util/options_json_testing.h"

namespace polescan {
namespace {

TEST(BundleOptionsJson, EveryStructRoundTrips) {
  testing::ExpectJsonRoundTrips<CaptureWriterOptions, RangeWriterOptions, TestCardOptions>({2, 2, 3});
}

}  // namespace
}  // namespace polescan
