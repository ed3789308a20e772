#include "polescan/import/import_sequence.h"

#include <functional>

#include <gtest/gtest.h>

#include "polescan/util/error.h"

namespace polescan {
namespace {

ImportSequence Parse(const std::string& text) { return ParseImportSequence(JsonDocument::Parse(text, "seq.json")); }

std::string ErrorOf(const std::string& text) {
  try {
    Parse(text);
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(ImportSequence, OpenCvPreset) {
  const ImportSequence s = Parse(R"({"preset": "opencv-graycode", "projector_width": 1024, "projector_height": 768})");
  EXPECT_EQ(s.preset, "opencv-graycode");
  EXPECT_EQ(s.projector_width, 1024);
  EXPECT_EQ(s.projector_height, 768);
  EXPECT_EQ(s.sequence, MakeOpenCvGrayCodeSequence(1024, 768));
  ASSERT_EQ(s.sequence.num_frames(), 42);
  // Column bits then row bits, most significant first, (pattern, inverse) pairs, white and black last.
  const FrameSpec& f0 = s.sequence.frames[0];
  EXPECT_EQ(f0.role, FrameRole::kGrayCode);
  EXPECT_EQ(f0.axis, PatternAxis::kU);
  EXPECT_EQ(f0.bit, 9);
  EXPECT_FALSE(f0.inverse);
  EXPECT_TRUE(s.sequence.frames[1].inverse);
  EXPECT_EQ(s.sequence.frames[20].axis, PatternAxis::kV);
  EXPECT_EQ(s.sequence.frames[20].bit, 9);
  EXPECT_EQ(s.sequence.frames[39].bit, 0);
  EXPECT_EQ(s.sequence.frames[40].role, FrameRole::kWhite);
  EXPECT_EQ(s.sequence.frames[41].role, FrameRole::kBlack);
  EXPECT_TRUE(s.images.empty());
  // A 1920 x 1080 projector needs 11 bits on each axis.
  EXPECT_EQ(Parse(R"({"preset": "opencv-graycode", "projector_width": 1920, "projector_height": 1080})")
                .sequence.num_frames(), 46);
}

TEST(ImportSequence, WhiteBlackFirstNoInversesFewerBits) {
  // (b) white and black first.
  const ImportSequence first = Parse(R"({"projector_width": 1024, "projector_height": 768,
      "generator": "gray-code", "axes": [{"axis": "u", "code_bits": 10}, {"axis": "v", "code_bits": 10}],
      "white_black": "first"})");
  ASSERT_EQ(first.sequence.num_frames(), 42);
  EXPECT_EQ(first.sequence.frames[0].role, FrameRole::kWhite);
  EXPECT_EQ(first.sequence.frames[1].role, FrameRole::kBlack);
  EXPECT_EQ(first.sequence.frames[2].bit, 9);
  EXPECT_TRUE(first.preset.empty());
  // (c) no inverses: the threshold is the white/black midpoint.
  const ImportSequence plain = Parse(R"({"projector_width": 1024, "projector_height": 768,
      "generator": "gray-code", "axes": [{"axis": "u", "code_bits": 10}, {"axis": "v", "code_bits": 10}],
      "inverses": false})");
  ASSERT_EQ(plain.sequence.num_frames(), 22);
  EXPECT_EQ(plain.sequence.FindCodeFrame(PatternAxis::kU, 0, true), -1);
  // (d) fewer bits than the width needs: 8 bits of 4-pixel stripes over 1024 columns.
  const ImportSequence coarse = Parse(R"({"projector_width": 1024, "projector_height": 768,
      "generator": "gray-code", "axes": [{"axis": "u", "code_bits": 8, "stripe_width_px": 4}]})");
  ASSERT_EQ(coarse.sequence.axes.size(), 1u);
  EXPECT_EQ(coarse.sequence.axes[0].stripe_width_px, 4);
  EXPECT_EQ(coarse.sequence.num_frames(), 18);
  // The explicit frame form, with the images listed.
  const ImportSequence listed = Parse(R"({"projector_width": 640, "projector_height": 480,
      "axes": [{"axis": "v", "code_bits": 1, "stripe_width_px": 480}],
      "frames": [{"role": "gray_code", "axis": "v", "bit": 0}, {"role": "white"}, {"role": "black"}],
      "images": ["c.png", "a.png", "b.png"], "comment": "three frames"})");
  EXPECT_EQ(listed.images, (std::vector<std::string>{"c.png", "a.png", "b.png"}));
  EXPECT_EQ(listed.sequence.frames[1].role, FrameRole::kWhite);
}

TEST(ImportSequence, ErrorsNameTheField) {
  EXPECT_NE(ErrorOf(R"({"preset": "opencv-graycode", "projector_width": 1024})").find("seq.json: projector_height: "),
            std::string::npos);
  EXPECT_NE(ErrorOf(R"({"preset": "sl-studio", "projector_width": 1024, "projector_height": 768})")
                .find("seq.json: preset: "), std::string::npos);
  EXPECT_NE(ErrorOf(R"({"preset": "opencv-graycode", "projector_width": 1024, "projector_height": 768, "inverses": false})")
                .find("seq.json: inverses: unknown field"), std::string::npos);
  EXPECT_NE(ErrorOf(R"({"projector_width": 1024, "projector_height": 768, "generator": "gray-code",
                        "axes": [{"axis": "u", "code_bits": 10}], "inverse": false})")
                .find("seq.json: inverse: unknown field"), std::string::npos);
  EXPECT_NE(ErrorOf(R"({"projector_width": 1024, "projector_height": 768, "generator": "gray-code",
                        "axes": [{"axis": "u", "code_bits": 40}]})")
                .find("seq.json: axes[0].code_bits: "), std::string::npos);
  EXPECT_NE(ErrorOf(R"({"projector_width": 1024, "projector_height": 768})").find("give a \"preset\" or a sequence"),
            std::string::npos);
  EXPECT_NE(ErrorOf(R"({"preset": "opencv-graycode", "projector_width": 1024, "projector_height": 768,
                        "images": ["a.png", "b.png"]})")
                .find("seq.json: images: 2 files listed, the sequence has 42 frames"), std::string::npos);
  EXPECT_NE(ErrorOf(R"({"projector_width": 1024, "projector_height": 768, "generator": "gray-code",
                        "axes": [{"axis": "u", "code_bits": 4, "offset_px": 2000}]})")
                .find("miss the projector's 1024 pixels"), std::string::npos);
}

// format/import.md's example of a dropped finest bit: 11 column bits of which
// bit 0 is not projected, white and black first, no inverses.
TEST(ImportSequence, DroppedFinestBitIsWiderStripes) {
  std::string frames = R"({"role": "white"}, {"role": "black"})";
  std::string images = R"("00.png", "01.png")";
  for (int bit = 10; bit >= 1; --bit) {
    frames += R"(, {"role": "gray_code", "axis": "u", "bit": )" + std::to_string(bit) + "}";
    images += ", \"" + std::string(bit > 8 ? "0" : "") + std::to_string(12 - bit) + ".png\"";
  }
  const ImportSequence s = Parse(R"({"projector_width": 1920, "projector_height": 1080,
      "axes": [{"axis": "u", "code_bits": 11}], "frames": [)" + frames + R"(], "images": [)" + images + "]}");
  ASSERT_EQ(s.sequence.axes.size(), 1u);
  EXPECT_EQ(s.sequence.axes[0].code_bits, 10);
  EXPECT_EQ(s.sequence.axes[0].stripe_width_px, 2.0);
  EXPECT_EQ(s.sequence.num_frames(), 12);
  EXPECT_EQ(s.sequence.FindCodeFrame(PatternAxis::kU, 9, false), 2);
  EXPECT_EQ(s.sequence.FindCodeFrame(PatternAxis::kU, 0, false), 11);
  EXPECT_EQ(s.images.size(), 12u);
}

}  // namespace
}  // namespace polescan
