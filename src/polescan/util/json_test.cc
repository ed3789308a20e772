#include "polescan/util/json.h"

#include <gtest/gtest.h>

#include "polescan/util/error.h"
#include "tests/support/testing.h"

namespace polescan {
namespace {

TEST(JsonField, ErrorsNameFileAndField) {
  const JsonDocument doc = JsonDocument::Parse(R"({"rangefinders":[{"tilt_deg":"ten"},{"tilt_deg":5}]})", "rig.json");
  const JsonField root = doc.root();
  EXPECT_EQ(root["rangefinders"].At(1)["tilt_deg"].Number(), 5.0);
  EXPECT_EQ(testing::ErrorOf<InputError>([&] { root["rangefinders"].At(0)["tilt_deg"].Number(); }),
            "rig.json: rangefinders[0].tilt_deg: expected a number, got \"ten\"");
  EXPECT_EQ(testing::ErrorOf<InputError>([&] { root["poles"]; }), "rig.json: poles: required field is missing");
  EXPECT_EQ(testing::ErrorOf<InputError>([&] { root["rangefinders"].At(2); }), "rig.json: rangefinders[2]: index out of range");
  EXPECT_EQ(testing::ErrorOf<InputError>([&] { root["rangefinders"].At(1)["tilt_deg"].NumberIn(-1, 1); }),
            "rig.json: rangefinders[1].tilt_deg: value 5 is outside [-1.0, 1.0]");
}

TEST(JsonField, UnknownKeysAndChoices) {
  const JsonDocument doc = JsonDocument::Parse(R"({"a":1,"tilt_degs":2,"kind":"x"})", "f.json");
  EXPECT_EQ(testing::ErrorOf<InputError>([&] { doc.root().RejectUnknownKeys({"a", "kind"}); }), "f.json: tilt_degs: unknown field");
  EXPECT_EQ(testing::ErrorOf<InputError>([&] { doc.root()["kind"].OneOf({"subject", "calibration-target"}); }),
            "f.json: kind: \"x\" is not one of \"subject\", \"calibration-target\"");
}

TEST(JsonDocument, SyntaxErrorNamesFile) {
  EXPECT_NE(testing::ErrorOf<InputError>([] { JsonDocument::Parse("{\"a\": }", "broken.json"); }).find("broken.json: not valid JSON"),
            std::string::npos);
}

}  // namespace
}  // namespace polescan
