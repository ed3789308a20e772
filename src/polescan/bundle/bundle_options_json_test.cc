#include "polescan/bundle/bundle_options_json.h"

#include <gtest/gtest.h>

#include "polescan/util/options_json_testing.h"

namespace polescan {
namespace {

TEST(BundleOptionsJson, CaptureWriterOptionsRoundTrip) { testing::ExpectJsonRoundTrip<CaptureWriterOptions>(2); }
TEST(BundleOptionsJson, RangeWriterOptionsRoundTrip) { testing::ExpectJsonRoundTrip<RangeWriterOptions>(2); }
TEST(BundleOptionsJson, TestCardOptionsRoundTrip) { testing::ExpectJsonRoundTrip<TestCardOptions>(3); }

}  // namespace
}  // namespace polescan
