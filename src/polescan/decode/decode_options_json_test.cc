#include "polescan/decode/decode_options_json.h"

#include <gtest/gtest.h>

#include "polescan/util/options_json_testing.h"

namespace polescan {
namespace {

TEST(DecodeOptionsJson, SpaceCodeOptionsRoundTrip) { testing::ExpectJsonRoundTrip<SpaceCodeOptions>(27); }
TEST(DecodeOptionsJson, DecodeOptionsRoundTrip) { testing::ExpectJsonRoundTrip<DecodeOptions>(27 + 7); }

TEST(DecodeOptionsJson, WrongTypeNamesTheField) {
  const JsonDocument document = JsonDocument::Parse(R"({"space_code": {"window_px": "three"}})", "decode.json");
  DecodeOptions options;
  try {
    FromJson(document.root(), &options);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "decode.json: space_code.window_px: expected an integer, got \"three\"");
  }
}

}  // namespace
}  // namespace polescan
