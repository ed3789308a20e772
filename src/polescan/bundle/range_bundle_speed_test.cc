// A full-size range bundle: the paper's 12 VGA rangefinders, written and read
// back. Prints the times and the file size; fails only when far too slow.
#include <chrono>
#include <cstdio>
#include <filesystem>

#include <gtest/gtest.h>

#include "polescan/bundle/range_bundle.h"
#include "polescan/bundle/range_sample.h"

namespace polescan {
namespace {

namespace fs = std::filesystem;

double MillisecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

TEST(RangeBundleSpeed, TwelveVgaRangefinders) {
  CaptureHeader header;
  header.created_utc = "2026-12-14T10:00:00Z";
  header.writer = "range_bundle_speed_test";
  header.subject_id = "S001";
  header.session_id = "session-1";
  const Rig rig = LoadRig(std::string(POLESCAN_SOURCE_DIR) + "/datasets/rigs/yamauchi2007.json");
  const RangeBundle bundle = MakeSampleRangeBundle(MakeCaptureMetadata(rig, header, Provenance::ForTool("speed")));
  ASSERT_EQ(bundle.rangefinders.size(), 12u);
  ASSERT_EQ(bundle.rangefinders[0].width, 640);
  ASSERT_EQ(bundle.rangefinders[0].height, 480);

  const fs::path dir = fs::path(::testing::TempDir()) / "range_bundle_speed";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string path = (dir / "range.h5").string();

  auto start = std::chrono::steady_clock::now();
  WriteRangeBundle(path, bundle);
  const double write_ms = MillisecondsSince(start);
  start = std::chrono::steady_clock::now();
  const RangeBundle read = ReadRangeBundle(path);
  const double read_ms = MillisecondsSince(start);
  start = std::chrono::steady_clock::now();
  const RangeBundle header_only = ReadRangeBundle(path, RangeReadOptions{false});
  const double header_ms = MillisecondsSince(start);

  std::int64_t valid = 0;
  for (const RangeImage& r : read.rangefinders) valid += r.counts.valid;
  const double megabytes = double(fs::file_size(path)) / 1e6;
  std::printf("12 x 640 x 480 range bundle: %.1f MB, %lld valid points; write %.0f ms, read %.0f ms "
              "(validated), header only %.1f ms\n",
              megabytes, static_cast<long long>(valid), write_ms, read_ms, header_ms);
  RecordProperty("write_ms", int(write_ms));
  RecordProperty("read_ms", int(read_ms));
  RecordProperty("file_kb", int(fs::file_size(path) / 1000));
  EXPECT_EQ(read.rangefinders[11].mask, bundle.rangefinders[11].mask);
  EXPECT_EQ(header_only.rangefinders.size(), 12u);
  // Generous bounds for a shared 2-core machine: a per-pixel chunking or
  // a slow deflate level would be far beyond them.
  EXPECT_LT(write_ms, 4000);
  EXPECT_LT(read_ms, 3000);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace polescan

namespace polescan {
namespace {

// Worst case for compression: every pixel valid, coordinates with noise in
// every mantissa bit. A benchmark (about 3 s), not run by ctest:
//   build/tests/test_bundle_range_bundle_speed --gtest_also_run_disabled_tests
TEST(RangeBundleSpeed, DISABLED_TwelveVgaAllValidNoisy) {
  CaptureHeader header;
  header.created_utc = "2026-12-14T10:00:00Z";
  header.writer = "range_bundle_speed_test";
  header.subject_id = "S001";
  header.session_id = "session-1";
  const Rig rig = LoadRig(std::string(POLESCAN_SOURCE_DIR) + "/datasets/rigs/yamauchi2007.json");
  RangeBundle bundle = MakeRangeBundleHeader(MakeCaptureMetadata(rig, header, Provenance::ForTool("speed")), "c.h5",
                                             std::string(64, '0'), "speed", Provenance::ForTool("speed"));
  std::uint64_t state = 12345;
  auto noise = [&] {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return float((state >> 40) & 0xffff) / 65536.0f;
  };
  for (RangeImage& r : bundle.rangefinders) {
    for (std::size_t i = 0; i < r.num_pixels(); ++i) {
      r.mask[i] = kRangeValid;
      r.xyz_mm[3 * i] = 100 * noise() - 50;
      r.xyz_mm[3 * i + 1] = 100 * noise() - 50;
      r.xyz_mm[3 * i + 2] = 1000 + 100 * noise();
      r.projector_px[0][i] = 1000 * noise();
      r.contrast[i] = noise();
      r.residual_px[i] = noise();
      r.texture.data[3 * i] = std::uint16_t(255 * noise());
    }
    r.UpdateCounts();
  }
  const fs::path dir = fs::path(::testing::TempDir()) / "range_bundle_speed_noisy";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string path = (dir / "range.h5").string();
  auto start = std::chrono::steady_clock::now();
  WriteRangeBundle(path, bundle);
  const double write_ms = MillisecondsSince(start);
  start = std::chrono::steady_clock::now();
  const RangeBundle read = ReadRangeBundle(path);
  const double read_ms = MillisecondsSince(start);
  std::printf("12 x 640 x 480 all valid, noisy: %.1f MB; write %.0f ms, read %.0f ms\n",
              double(fs::file_size(path)) / 1e6, write_ms, read_ms);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace polescan
