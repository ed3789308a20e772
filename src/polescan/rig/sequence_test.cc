#include "polescan/rig/sequence.h"

#include <gtest/gtest.h>

#include "polescan/util/error.h"

namespace polescan {
namespace {

TEST(PatternSequence, OpenCvOrderForKamino410Projector) {
  // 1024 x 768 projector: 10 column bits then 10 row bits, MSB first, pairs, white, black.
  const PatternSequence s = MakeOpenCvGrayCodeSequence(1024, 768);
  ASSERT_EQ(s.num_frames(), 42);
  EXPECT_EQ(s.Validate(), "");
  EXPECT_EQ(s.frames[0].axis, PatternAxis::kU);
  EXPECT_EQ(s.frames[0].bit, 9);
  EXPECT_FALSE(s.frames[0].inverse);
  EXPECT_TRUE(s.frames[1].inverse);
  EXPECT_EQ(s.frames[19].bit, 0);
  EXPECT_EQ(s.frames[20].axis, PatternAxis::kV);
  EXPECT_EQ(s.frames[40].role, FrameRole::kWhite);
  EXPECT_EQ(s.frames[41].role, FrameRole::kBlack);
  EXPECT_EQ(s.FindCodeFrame(PatternAxis::kV, 9, true), 21);
}

TEST(PatternSequence, PapersRigSequenceHas22Frames) {
  GrayCodeSequenceOptions options;
  options.axes = {{PatternAxis::kV, 10, 1.0, 0.0}};
  options.white_black = WhiteBlackPlacement::kFirst;
  const PatternSequence s = MakeGrayCodeSequence(options);
  EXPECT_EQ(s.num_frames(), 22);
  EXPECT_EQ(s.frames[0].role, FrameRole::kWhite);
  EXPECT_EQ(s.frames[2].bit, 9);
}

TEST(PatternSequence, ValidationCatchesUndecodableSequences) {
  GrayCodeSequenceOptions options;
  options.axes = {{PatternAxis::kV, 4, 1.0, 0.0}};
  options.inverses = false;
  options.white_black = WhiteBlackPlacement::kNone;
  EXPECT_NE(MakeGrayCodeSequence(options).Validate().find("needs white and black"), std::string::npos);
  options.white_black = WhiteBlackPlacement::kLast;
  PatternSequence s = MakeGrayCodeSequence(options);
  EXPECT_EQ(s.Validate(), "");
  s.frames.erase(s.frames.begin() + 1);  // drop bit 2
  EXPECT_NE(s.Validate().find("bit 2 has no plain pattern"), std::string::npos);
  s = MakeGrayCodeSequence(options);
  s.frames[1] = s.frames[0];
  EXPECT_NE(s.Validate().find("frame 1: axis v bit 3 plain appears more than once"), std::string::npos) << s.Validate();
  s = MakeGrayCodeSequence(options);
  s.frames[0].axis = PatternAxis::kU;
  EXPECT_NE(s.Validate().find("frame 0: code pattern on axis \"u\""), std::string::npos);
}

TEST(PatternSequence, JsonRoundTripAndGeneratorForm) {
  const PatternSequence opencv = MakeOpenCvGrayCodeSequence(1280, 800);
  const JsonDocument doc = JsonDocument::Parse(opencv.ToJson().dump(), "seq.json");
  EXPECT_EQ(ParsePatternSequence(doc.root()), opencv);

  const JsonDocument generated = JsonDocument::Parse(
      R"({"generator":"gray-code","axes":[{"axis":"u","code_bits":11},{"axis":"v","code_bits":10}],
          "inverses":true,"white_black":"last","bit_order":"msb-first"})", "gen.json");
  EXPECT_EQ(ParsePatternSequence(generated.root()), opencv);

  const JsonDocument bad = JsonDocument::Parse(
      R"({"axes":[{"axis":"v","code_bits":2}],"frames":[{"role":"gray_code","axis":"v","bit":1},
          {"role":"gray_code","axis":"v","bit":0},{"role":"white"}]})", "bad.json");
  try {
    ParsePatternSequence(bad.root());
    FAIL() << "accepted a sequence without black";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.json: (root): axis v: bit 0 has no inverse"), std::string::npos)
        << e.what();
  }
}

// Frames of an 11-bit code without its finest bit (as a projector 1920 px
// wide shows 10 bits of 2-pixel stripes): read as 10 bits of stripes twice
// as wide, bits renumbered, the same stripes bit for bit.
TEST(PatternSequence, DroppedFinestBitIsWiderStripes) {
  std::string frames = R"({"role":"white"},{"role":"black"})";
  for (int bit = 10; bit >= 1; --bit) frames += R"(,{"role":"gray_code","axis":"u","bit":)" + std::to_string(bit) + "}";
  const JsonDocument doc =
      JsonDocument::Parse(R"({"axes":[{"axis":"u","code_bits":11}],"frames":[)" + frames + "]}", "dropped.json");
  const PatternSequence s = ParsePatternSequence(doc.root());
  ASSERT_EQ(s.axes.size(), 1u);
  EXPECT_EQ(s.axes[0].code_bits, 10);
  EXPECT_EQ(s.axes[0].stripe_width_px, 2.0);
  EXPECT_EQ(s.frames[2].bit, 9);
  EXPECT_EQ(s.frames[11].bit, 0);
  EXPECT_EQ(s.Validate(), "");
  // Every projector column lights the same frames under both readings.
  const AxisCoding full{PatternAxis::kU, 11, 1.0, 0.0};
  for (int column = 0; column < 2048; ++column) {
    const long fine = StripeOfCoordinate(full, column), coarse = StripeOfCoordinate(s.axes[0], column);
    for (int bit = 1; bit < 11; ++bit) {
      EXPECT_EQ(((fine ^ (fine >> 1)) >> bit) & 1, ((coarse ^ (coarse >> 1)) >> (bit - 1)) & 1) << column;
    }
  }
}

}  // namespace
}  // namespace polescan
