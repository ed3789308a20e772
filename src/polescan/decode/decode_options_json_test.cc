#include "polescan/decode/decode_options_json.h"

#include <gtest/gtest.h>

#include "polescan/util/options_json_testing.h"

namespace polescan {
namespace {

TEST(DecodeOptionsJson, EveryStructRoundTrips) {
  testing::ExpectJsonRoundTrips<SpaceCodeOptions, DecodeOptions>({27, 27 + 7});
}

TEST(DecodeOptionsJson, WrongTypeNamesTheField) {
  testing::ExpectFromJsonError<DecodeOptions>(R"({"space_code": {"window_px": "three"}})", "decode.json",
                                              "decode.json: space_code.window_px: expected an integer, got \"three\"");
}

}  // namespace
}  // namespace polescan
