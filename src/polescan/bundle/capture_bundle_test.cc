#include "polescan/bundle/capture_bundle.h"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <thread>
#include <functional>

#include <gtest/gtest.h>

#include "polescan/bundle/test_card.h"
#include "polescan/util/atomic_file.h"
#include "polescan/util/error.h"
#include "polescan/util/sha256.h"
#include "tests/support/testing.h"
#include "tests/support/tiny_capture.h"

namespace polescan {
namespace {

using testing::ErrorOf;

namespace fs = std::filesystem;
const std::string kRigs = std::string(POLESCAN_SOURCE_DIR) + "/datasets/rigs/";

fs::path FreshDir(const std::string& name) { return testing::FreshDir("bundle", name); }

CaptureMetadata TinyMetadata() {
  CaptureMetadata m = testing::TinyCaptureMetadata("capture_bundle_test");
  m.provenance.options = {{"a", 1}};
  return m;
}

TEST(CaptureBundle, RoundTripMetadataAndPixels) {
  const fs::path dir = FreshDir("round_trip");
  const std::string path = (dir / "S001.h5").string();
  const CaptureMetadata written = TinyMetadata();
  WriteTestCardBundle(path, written);

  const CaptureReader reader(path);
  const CaptureMetadata& m = reader.metadata();
  EXPECT_EQ(m.header.subject_id, "S001");
  EXPECT_EQ(m.header.rig_id, "tiny2");
  EXPECT_EQ(m.header.kind, CaptureKind::kSubject);
  EXPECT_EQ(m.rig_description_json, written.rig_description_json);
  EXPECT_EQ(m.num_time_slots, 2);
  ASSERT_EQ(m.poles.size(), 2u);
  ASSERT_EQ(reader.num_rangefinders(), 2);
  for (int r = 0; r < 2; ++r) {
    const RangefinderCapture& a = written.rangefinders[r];
    const RangefinderCapture& b = reader.rangefinder(r);
    EXPECT_EQ(a.id, b.id);
    EXPECT_EQ(a.time_slot, b.time_slot);
    EXPECT_EQ(a.camera.K(), b.camera.K());
    EXPECT_EQ(a.camera.distortion, b.camera.distortion);
    EXPECT_EQ(a.projector.lens.K(), b.projector.lens.K());
    EXPECT_EQ(a.projector.coded_axes, b.projector.coded_axes);
    EXPECT_EQ(a.camera_from_projector.ToMatrix(), b.camera_from_projector.ToMatrix());
    EXPECT_EQ(a.nominal_world_from_camera.ToMatrix(), b.nominal_world_from_camera.ToMatrix());
    EXPECT_EQ(a.sequence, b.sequence);
    EXPECT_EQ(a.timestamps_s, b.timestamps_s);
    EXPECT_EQ(a.exposure_s, b.exposure_s);
    for (int f = 0; f < a.num_frames(); ++f) {
      EXPECT_EQ(reader.ReadFrame<std::uint8_t>(r, f).data, RenderTestCardFrame<std::uint8_t>(a, f).data) << f;
    }
    const std::vector<std::uint16_t> stack = reader.ReadStack<std::uint16_t>(r);
    ASSERT_EQ(stack.size(), std::size_t(a.num_frames()) * 48 * 36);
    EXPECT_EQ(stack[5 * 48 * 36 + 100], RenderTestCardFrame<std::uint8_t>(a, 5).data[100]);
    EXPECT_EQ(reader.ReadTexture<std::uint8_t>(r).data, RenderTestCardTexture<std::uint8_t>(a).data);
  }
  EXPECT_EQ(m.provenance.options, written.provenance.options);
  EXPECT_TRUE(ValidateCaptureBundle(path).empty());
}

TEST(CaptureBundle, SameInputsGiveIdenticalBytes) {
  const fs::path dir = FreshDir("identical");
  WriteTestCardBundle((dir / "a.h5").string(), TinyMetadata());
  // A second apart: nothing in the file may depend on the clock (HDF5 stamps
  // object headers with times unless told not to).
  std::this_thread::sleep_for(std::chrono::milliseconds(1100));
  WriteTestCardBundle((dir / "b.h5").string(), TinyMetadata());
  EXPECT_EQ(Sha256OfFile((dir / "a.h5").string()), Sha256OfFile((dir / "b.h5").string()));
}

TEST(CaptureBundle, UncommittedWriterLeavesNothing) {
  const fs::path dir = FreshDir("uncommitted");
  const std::string path = (dir / "S001.h5").string();
  {
    CaptureWriter writer(path, TinyMetadata());
    writer.WriteFrame(0, 0, RenderTestCardFrame<std::uint8_t>(TinyMetadata().rangefinders[0], 0));
    EXPECT_NE(ErrorOf([&] { writer.Commit(); }).find("frame 1 of rangefinder A1 was never written"), std::string::npos);
  }
  EXPECT_FALSE(fs::exists(path));
  EXPECT_TRUE(fs::is_empty(dir));
}

TEST(CaptureBundle, WriterRefusesBadImagesAndMetadata) {
  const fs::path dir = FreshDir("refuse");
  const std::string path = (dir / "S001.h5").string();
  CaptureWriter writer(path, TinyMetadata());
  EXPECT_NE(ErrorOf([&] { writer.WriteFrame(0, 0, ImageU8(47, 36)); }).find("image is 47 x 36 x 1, expected 48 x 36 x 1"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] { writer.WriteFrame(0, 0, ImageU16(48, 36)); }).find("a uint16 image for a uint8 stack"),
            std::string::npos);

  CaptureMetadata bad = TinyMetadata();
  bad.rangefinders[1].timestamps_s.pop_back();
  EXPECT_EQ(ErrorOf([&] { CaptureWriter w((dir / "bad.h5").string(), bad); }),
            (dir / "bad.h5").string() + ": /rangefinders/B1/timestamps_s: 13 timestamps for 14 frames in the sequence");
  EXPECT_FALSE(fs::exists(dir / "bad.h5"));
}

TEST(CaptureBundle, SixteenBitStacks) {
  const fs::path dir = FreshDir("sixteen");
  const std::string path = (dir / "S.h5").string();
  CaptureMetadata m = TinyMetadata();
  for (RangefinderCapture& rf : m.rangefinders) rf.bit_depth = 12;
  WriteTestCardBundle(path, m);
  const CaptureReader reader(path);
  EXPECT_EQ(reader.rangefinder(0).pixel_type(), PixelType::kUint16);
  const ImageU16 white = reader.ReadFrame<std::uint16_t>(0, 0);
  EXPECT_GT(*std::max_element(white.data.begin(), white.data.end()), 2000);
  EXPECT_LE(*std::max_element(white.data.begin(), white.data.end()), 4095);
  EXPECT_NE(ErrorOf([&] { reader.ReadFrame<std::uint8_t>(0, 0); }).find("cannot be read as 8-bit"), std::string::npos);
  CaptureWriter writer((dir / "T.h5").string(), m);
  EXPECT_NE(ErrorOf([&] { writer.WriteFrame(0, 0, ImageU16(48, 36, 1, 4096)); }).find("sample above 4095 in a 12-bit stack"),
            std::string::npos);
}

TEST(CaptureBundle, StacksInflatedInParallelMatchHdf5sOwnFilters) {
  // ReadStack undoes the stack's filters (Fletcher32, deflate, shuffle) itself
  // on every core; ReadFrame goes through H5Dread. The same samples, for 8-
  // and 16-bit stacks, read in their own type and an 8-bit one as 16 bits.
  const fs::path dir = FreshDir("parallel_inflate");
  for (const int bits : {8, 12}) {
    const std::string path = (dir / ("S" + std::to_string(bits) + ".h5")).string();
    CaptureMetadata m = TinyMetadata();
    for (RangefinderCapture& rf : m.rangefinders) rf.bit_depth = bits;
    WriteTestCardBundle(path, m);
    const CaptureReader reader(path);
    for (int r = 0; r < reader.num_rangefinders(); ++r) {
      const RangefinderCapture& rf = reader.rangefinder(r);
      const std::size_t frame_size = std::size_t(rf.camera.width) * std::size_t(rf.camera.height);
      const std::vector<std::uint16_t> wide = reader.ReadStack<std::uint16_t>(r);
      ASSERT_EQ(wide.size(), frame_size * std::size_t(rf.num_frames()));
      std::vector<std::uint8_t> narrow;
      if (bits == 8) narrow = reader.ReadStack<std::uint8_t>(r);
      for (int f = 0; f < rf.num_frames(); ++f) {
        const ImageU16 frame = reader.ReadFrame<std::uint16_t>(r, f);
        const auto begin = wide.begin() + std::ptrdiff_t(frame_size * std::size_t(f));
        EXPECT_TRUE(std::equal(frame.data.begin(), frame.data.end(), begin)) << bits << " bits, frame " << f;
        if (bits == 8) {
          const ImageU8 frame8 = reader.ReadFrame<std::uint8_t>(r, f);
          EXPECT_TRUE(std::equal(frame8.data.begin(), frame8.data.end(),
                                 narrow.begin() + std::ptrdiff_t(frame_size * std::size_t(f))))
              << "8 bits read as 8, frame " << f;
        }
      }
    }
  }
}

TEST(CaptureBundle, TestCardStripesFollowTheSequence) {
  // On the test card, a plain pattern and its inverse are complementary
  // wherever the projector reaches: exactly one of the two is lit.
  const RangefinderCapture rf = TinyMetadata().rangefinders[0];
  const ImageU8 black = RenderTestCardFrame<std::uint8_t>(rf, rf.sequence.FindRole(FrameRole::kBlack));
  const ImageU8 white = RenderTestCardFrame<std::uint8_t>(rf, rf.sequence.FindRole(FrameRole::kWhite));
  for (int bit = 0; bit < 6; ++bit) {
    const ImageU8 plain = RenderTestCardFrame<std::uint8_t>(rf, rf.sequence.FindCodeFrame(PatternAxis::kV, bit, false));
    const ImageU8 inverse = RenderTestCardFrame<std::uint8_t>(rf, rf.sequence.FindCodeFrame(PatternAxis::kV, bit, true));
    for (std::size_t i = 0; i < plain.data.size(); ++i) {
      if (white.data[i] - black.data[i] < 20) continue;  // outside the projector's field
      EXPECT_NEAR(int(plain.data[i]) + int(inverse.data[i]), int(white.data[i]) + int(black.data[i]), 1);
      EXPECT_NE(plain.data[i] > inverse.data[i], plain.data[i] < inverse.data[i]);
    }
  }
}

}  // namespace
}  // namespace polescan
