#include "polescan/import/import.h"

#include <functional>

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include "polescan/import/internal/import_test_data.h"
#include "polescan/util/error.h"
#include "polescan/util/sha256.h"
#include "tests/support/testing.h"

namespace polescan {
namespace {

using testing::ErrorOf;

using namespace import_testing;

constexpr int kWidth = 64, kHeight = 48;
const char* const kOpenCv = R"({"preset": "opencv-graycode", "projector_width": 1024, "projector_height": 768})";

// A folder of images, a sequence description and a calibration beside it.
struct Capture {
  fs::path root;
  PatternSequence sequence;
  std::vector<ImageU8> frames;
  ImportOptions options;

  Capture(const std::string& name, const std::string& sequence_json, bool write_images = true) {
    root = FreshDir(name);
    fs::create_directories(root / "images");
    WriteText(root / "seq.json", sequence_json);
    const ImportSequence s = LoadImportSequence((root / "seq.json").string());
    sequence = s.sequence;
    if (write_images) frames = WriteCapture(root / "images", sequence, kWidth, kHeight, s.projector_width, s.projector_height);
    CalibrationText().Write(root / "cal.xml");
    options.image_dir = (root / "images").string();
    options.sequence_path = (root / "seq.json").string();
    options.calibration_path = (root / "cal.xml").string();
    options.out_path = (root / "out.h5").string();
    options.created_utc = "2026-03-01T12:00:00Z";
  }
  std::string Run() const { return ErrorOf([&] { RunImport(options); }); }
};

void ExpectFramesAre(const std::string& bundle, const std::vector<ImageU8>& frames) {
  const CaptureReader reader(bundle);
  ASSERT_EQ(reader.rangefinder(0).num_frames(), int(frames.size()));
  for (int f = 0; f < int(frames.size()); ++f) {
    EXPECT_EQ(reader.ReadFrame<std::uint8_t>(0, f).data, frames[std::size_t(f)].data) << "frame " << f;
  }
}

TEST(Import, OpenCvPresetInNaturalOrder) {
  // graycode_0 .. graycode_41 without zero padding: only natural order gets them right.
  const Capture c("opencv", kOpenCv);
  const ImportSummary summary = RunImport(c.options);
  EXPECT_EQ(summary.num_frames, 42);
  EXPECT_EQ(summary.first_image, "graycode_0.png");
  EXPECT_EQ(summary.last_image, "graycode_41.png");
  EXPECT_EQ(summary.rotation_key, "roration");
  EXPECT_TRUE(ValidateCaptureBundle(c.options.out_path).empty());

  ExpectFramesAre(c.options.out_path, c.frames);
  const CaptureReader reader(c.options.out_path);
  const CaptureMetadata& m = reader.metadata();
  EXPECT_EQ(m.header.created_utc, "2026-03-01T12:00:00Z");
  EXPECT_EQ(m.header.subject_id, "out");
  EXPECT_EQ(m.header.rig_id, "import");
  EXPECT_EQ(m.rig_description_json, "");
  ASSERT_EQ(m.poles.size(), 1u);
  EXPECT_EQ(m.poles[0].id, "P1");
  const RangefinderCapture& rf = reader.rangefinder(0);
  EXPECT_EQ(rf.id, "P1-1");
  EXPECT_EQ(rf.pole, "P1");
  EXPECT_EQ(rf.sequence, MakeOpenCvGrayCodeSequence(1024, 768));
  EXPECT_EQ(rf.camera.width, kWidth);
  EXPECT_EQ(rf.camera.height, kHeight);
  EXPECT_EQ(rf.camera.fx, 80);
  EXPECT_EQ(rf.camera.distortion[4], 0.003);
  EXPECT_EQ(rf.bit_depth, 8);
  EXPECT_EQ(rf.projector.kind, ProjectorKind::kProjector);
  EXPECT_EQ(rf.projector.coded_axes, CodedAxes::kUV);
  EXPECT_EQ(rf.projector.lens.width, 1024);
  EXPECT_EQ(rf.projector.lens.height, 768);
  EXPECT_EQ(rf.projector.lens.fx, 1200);
  // R, T map camera to projector; the bundle holds their inverse.
  const ProcamCalibration calibration = LoadProcamCalibration(c.options.calibration_path, {});
  EXPECT_LT((rf.camera_from_projector.ToMatrix() - calibration.camera_from_projector.ToMatrix()).norm(), 1e-12);
  EXPECT_EQ((rf.nominal_world_from_camera.ToMatrix() - Eigen::Matrix4d::Identity()).norm(), 0);
  EXPECT_DOUBLE_EQ(rf.timestamps_s[1] - rf.timestamps_s[0], Timing().frame_period_s);
  EXPECT_EQ(rf.texture_channels, 1);
  EXPECT_EQ(reader.ReadTexture<std::uint8_t>(0).data, c.frames[40].data);  // the white frame
  // Provenance: every input hashed, the options recorded.
  EXPECT_EQ(m.provenance.tool, "polescan-import");
  ASSERT_EQ(m.provenance.inputs.size(), 44u);
  EXPECT_EQ(m.provenance.inputs[2].role, "image");
  EXPECT_EQ(m.provenance.inputs[2].sha256, Sha256OfFile((fs::path(c.options.image_dir) / "graycode_0.png").string()));
  EXPECT_EQ(m.provenance.options["calibration"]["translation_unit"], "mm");  // ToJson(ImportOptions)
  EXPECT_EQ(m.provenance.options["image_dir"], c.options.image_dir);
  EXPECT_FALSE(m.provenance.options.contains("out_path"));  // the output's place does not change its bytes
}

TEST(Import, SameInputsGiveTheSameBytesAtAnyThreadCount) {
  const Capture c("bytes", kOpenCv);
  ImportOptions a = c.options, b = c.options;
  fs::create_directories(c.root / "a");
  fs::create_directories(c.root / "b");
  a.out_path = (c.root / "a" / "x.h5").string();
  b.out_path = (c.root / "b" / "x.h5").string();
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    RunImport(a);
  }
  {
    tbb::global_control two(tbb::global_control::max_allowed_parallelism, 2);
    RunImport(b);
  }
  EXPECT_EQ(Sha256OfFile(a.out_path), Sha256OfFile(b.out_path));
  // Another created_utc: other bytes.
  b.created_utc = "2026-03-01T12:00:01Z";
  RunImport(b);
  EXPECT_NE(Sha256OfFile(a.out_path), Sha256OfFile(b.out_path));
}

TEST(Import, WhiteBlackFirstWithoutInversesAndWideStripes) {
  // One axis, 8 bits of 4-pixel stripes on a 1024-pixel projector, no inverses, white and black first.
  const Capture c("general", R"({"projector_width": 1024, "projector_height": 768, "generator": "gray-code",
      "axes": [{"axis": "u", "code_bits": 8, "stripe_width_px": 4}], "inverses": false, "white_black": "first"})");
  const ImportSummary summary = RunImport(c.options);
  EXPECT_EQ(summary.num_frames, 10);
  EXPECT_EQ(summary.coded_axes, "u");
  EXPECT_TRUE(ValidateCaptureBundle(c.options.out_path).empty());
  ExpectFramesAre(c.options.out_path, c.frames);
  const CaptureReader reader(c.options.out_path);
  EXPECT_EQ(reader.rangefinder(0).sequence.axes[0].stripe_width_px, 4);
  EXPECT_EQ(reader.rangefinder(0).projector.coded_axes, CodedAxes::kU);
  EXPECT_EQ(reader.ReadTexture<std::uint8_t>(0).data, c.frames[0].data);  // white is frame 0
}

TEST(Import, WithoutWhiteTheTextureIsTheFirstPairsMaximum) {
  const Capture c("no_white", R"({"projector_width": 1024, "projector_height": 768, "generator": "gray-code",
      "axes": [{"axis": "v", "code_bits": 10}], "white_black": "none"})");
  const ImportSummary summary = RunImport(c.options);
  EXPECT_NE(summary.texture_source.find("maximum of frames 0 and 1"), std::string::npos);
  ImageU8 expected = c.frames[0];
  for (std::size_t i = 0; i < expected.data.size(); ++i) expected.data[i] = std::max(c.frames[0].data[i], c.frames[1].data[i]);
  EXPECT_EQ(CaptureReader(c.options.out_path).ReadTexture<std::uint8_t>(0).data, expected.data);
}

TEST(Import, CountMismatchNamesFolderFoundAndExpected) {
  Capture c("count", kOpenCv);
  fs::remove(fs::path(c.options.image_dir) / "graycode_17.png");
  const std::string e = c.Run();
  EXPECT_NE(e.find(c.options.image_dir + ": found 41 image files, the sequence " + c.options.sequence_path +
                   " expects 42"), std::string::npos) << e;
  EXPECT_EQ(e.find('\n'), std::string::npos);
  EXPECT_FALSE(fs::exists(c.options.out_path));
  // With a pattern that matches nothing.
  c.options.pattern = "pattern_*.png";
  EXPECT_NE(c.Run().find("found 0 image files matching \"pattern_*.png\""), std::string::npos);
}

TEST(Import, PatternChoosesTheFrames) {
  Capture c("pattern", kOpenCv);
  // Other images in the folder: the projected patterns, a preview.
  WriteImage(fs::path(c.options.image_dir) / "pattern_0.png", ImageU8(1024, 768, 1, 0));
  WriteImage(fs::path(c.options.image_dir) / "preview.jpg", ImageU8(8, 8, 1, 0));
  EXPECT_NE(c.Run().find("found 44 image files"), std::string::npos);
  c.options.pattern = "graycode_*.png";
  RunImport(c.options);
  ExpectFramesAre(c.options.out_path, c.frames);
}

TEST(Import, ExplicitImageListInTheDescription) {
  Capture c("listed", R"({"projector_width": 1024, "projector_height": 768, "generator": "gray-code",
      "axes": [{"axis": "u", "code_bits": 1, "stripe_width_px": 512}],
      "images": ["z_plain.png", "a_inverse.png", "m_white.bmp", "b_black.tif"]})", false);
  const char* names[] = {"z_plain.png", "a_inverse.png", "m_white.bmp", "b_black.tif"};
  for (int f = 0; f < 4; ++f) {
    c.frames.push_back(ToU8(RenderFrame(c.sequence, f, kWidth, kHeight, 1024, 768)));
    WriteImage(fs::path(c.options.image_dir) / names[f], c.frames.back());
  }
  RunImport(c.options);
  ExpectFramesAre(c.options.out_path, c.frames);
  c.options.pattern = "*.png";
  EXPECT_NE(c.Run().find("seq.json: images: the description lists the images, so --pattern"), std::string::npos);
  c.options.pattern = "";
  fs::remove(fs::path(c.options.image_dir) / "m_white.bmp");
  const std::string e = c.Run();
  EXPECT_NE(e.find("seq.json: images[2]: "), std::string::npos) << e;
  EXPECT_NE(e.find("m_white.bmp does not exist"), std::string::npos) << e;
}

TEST(Import, SizeAndDepthMismatchesNameTheFile) {
  Capture c("mismatch", kOpenCv);
  const fs::path odd = fs::path(c.options.image_dir) / "graycode_12.png";
  WriteImage(odd, ImageU8(32, 24, 1, 0));
  std::string e = c.Run();
  EXPECT_NE(e.find(odd.string() + ": 32 x 24 pixels, expected 64 x 48 like graycode_0.png"), std::string::npos) << e;
  WriteImage(odd, ImageU16(kWidth, kHeight, 1, 0));
  e = c.Run();
  EXPECT_NE(e.find(odd.string() + ": 16-bit samples, expected 8-bit like graycode_0.png"), std::string::npos) << e;
  EXPECT_FALSE(fs::exists(c.options.out_path));
}

TEST(Import, CorruptImageLeavesNothing) {
  Capture c("corrupt", kOpenCv);
  // A truncated PNG: its header reads, its pixels do not.
  const fs::path bad = fs::path(c.options.image_dir) / "graycode_30.png";
  std::string bytes;
  {
    std::ifstream in(bad, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  WriteText(bad, bytes.substr(0, bytes.size() / 2));
  const std::string e = c.Run();
  EXPECT_NE(e.find(bad.string() + ": cannot read the pixels"), std::string::npos) << e;
  for (const auto& entry : fs::directory_iterator(c.root)) {
    EXPECT_EQ(entry.path().extension() == ".h5" || entry.path().filename().string().find("partial") != std::string::npos,
              false) << entry.path();
  }
}

TEST(Import, ColourSixteenBitAndOtherFormats) {
  // 16-bit RGB TIFFs, converted to grey with the luma weights; the texture stays in colour.
  Capture c("colour16", R"({"projector_width": 1024, "projector_height": 768, "generator": "gray-code",
      "axes": [{"axis": "u", "code_bits": 2, "stripe_width_px": 256}]})", false);
  std::vector<ImageU16> greys;
  ImageU16 white_rgb;
  for (int f = 0; f < c.sequence.num_frames(); ++f) {
    const ImageU16 grey = RenderFrame(c.sequence, f, kWidth, kHeight, 1024, 768, 50000, 3000);
    ImageU16 rgb(kWidth, kHeight, 3);
    for (std::size_t i = 0; i < grey.data.size(); ++i) {
      rgb.data[3 * i] = grey.data[i];
      rgb.data[3 * i + 1] = std::uint16_t(grey.data[i] / 2);
      rgb.data[3 * i + 2] = std::uint16_t(grey.data[i] / 4);
    }
    if (c.sequence.frames[std::size_t(f)].role == FrameRole::kWhite) white_rgb = rgb;
    greys.push_back(grey);
    WriteImage(fs::path(c.options.image_dir) / ("f" + std::to_string(f) + ".tif"), rgb);
  }
  RunImport(c.options);
  const CaptureReader reader(c.options.out_path);
  EXPECT_EQ(reader.rangefinder(0).bit_depth, 16);
  EXPECT_EQ(reader.rangefinder(0).texture_channels, 3);
  EXPECT_EQ(reader.ReadTexture<std::uint16_t>(0).data, white_rgb.data);
  const ImageU16 frame0 = reader.ReadFrame<std::uint16_t>(0, 0);
  const std::uint16_t r = greys[0].data[0];
  EXPECT_EQ(frame0.data[0], std::uint16_t((299u * r + 587u * (r / 2) + 114u * (r / 4) + 500u) / 1000u));
  EXPECT_TRUE(ValidateCaptureBundle(c.options.out_path).empty());
  c.options.color = ColorToGrey::kRefuse;
  EXPECT_NE(c.Run().find("f0.tif: a colour image"), std::string::npos);

  // --bit-depth 12 with a sample above 4095: an error naming the file.
  c.options.color = ColorToGrey::kLuma;
  c.options.bit_depth = 12;
  const std::string e = c.Run();
  EXPECT_NE(e.find("f0.tif: sample "), std::string::npos) << e;
  EXPECT_NE(e.find("is above 4095 for 12-bit samples"), std::string::npos) << e;
  c.options.bit_depth = 8;
  EXPECT_NE(c.Run().find("--bit-depth 8 does not fit 16-bit samples"), std::string::npos);
}

TEST(Import, TextureChoices) {
  Capture c("texture", kOpenCv);
  c.options.texture = "3";
  RunImport(c.options);
  EXPECT_EQ(CaptureReader(c.options.out_path).ReadTexture<std::uint8_t>(0).data, c.frames[3].data);
  c.options.texture = "42";
  EXPECT_NE(c.Run().find("--texture: frame 42 is outside 0..41"), std::string::npos);
  // A colour photo taken separately.
  ImageU8 photo(kWidth, kHeight, 3, 99);
  WriteImage(c.root / "photo.png", photo);
  c.options.texture = (c.root / "photo.png").string();
  c.options.color = ColorToGrey::kRefuse;  // concerns the frames, not a colour texture
  RunImport(c.options);
  const CaptureReader reader(c.options.out_path);
  EXPECT_EQ(reader.rangefinder(0).texture_channels, 3);
  EXPECT_EQ(reader.ReadTexture<std::uint8_t>(0).data, photo.data);
  EXPECT_EQ(reader.metadata().provenance.inputs.back().role, "texture");
  WriteImage(c.root / "small.png", ImageU8(8, 8, 1, 0));
  c.options.texture = (c.root / "small.png").string();
  EXPECT_NE(c.Run().find("small.png: texture is 8 x 8 8-bit, the frames are 64 x 48 8-bit"), std::string::npos);
}

TEST(Import, BadOptionsAndPaths) {
  Capture c("bad", kOpenCv);
  ImportOptions o = c.options;
  o.image_dir = (c.root / "absent").string();
  EXPECT_NE(ErrorOf([&] { RunImport(o); }).find("absent: image folder does not exist"), std::string::npos);
  o = c.options;
  o.created_utc = "yesterday";
  EXPECT_NE(ErrorOf([&] { RunImport(o); }).find("--created-utc \"yesterday\" is not ISO 8601 UTC"), std::string::npos);
  o = c.options;
  o.out_path = o.calibration_path;
  EXPECT_NE(ErrorOf([&] { RunImport(o); }).find("cal.xml: the output would overwrite an input file"), std::string::npos);
  o = c.options;
  o.out_path = (c.root / "no-such-folder" / "x.h5").string();
  EXPECT_NE(ErrorOf([&] { RunImport(o); }).find("does not exist"), std::string::npos);
  o = c.options;
  o.exposure_s = 1;
  EXPECT_NE(ErrorOf([&] { RunImport(o); }).find("--exposure-s"), std::string::npos);
  // A missing calibration key and a rational distortion, through the import.
  CalibrationText text;
  text.leave_out = {"proj_int"};
  text.Write(c.root / "cal.xml");
  EXPECT_NE(c.Run().find("cal.xml: proj_int: missing"), std::string::npos);
  text = CalibrationText();
  text.proj_dist = {0, 0, 0, 0, 0, 0.5, 0, 0};
  text.Write(c.root / "cal.xml");
  EXPECT_NE(c.Run().find("cal.xml: proj_dist: 8 coefficients: OpenCV's rational lens model"), std::string::npos);
  EXPECT_FALSE(fs::exists(c.options.out_path));
}

}  // namespace
}  // namespace polescan
