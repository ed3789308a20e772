// A writer killed with SIGKILL in the middle of a large write leaves nothing
// at the final path.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <random>
#include <thread>

#include <gtest/gtest.h>

#include "polescan/bundle/capture_bundle.h"
#include "polescan/util/atomic_file.h"

namespace polescan {
namespace {

namespace fs = std::filesystem;

// Writes the paper's rig (12 x 22 frames of 640 x 480) with noisy frames at
// deflate level 9: hundreds of MB of slow writes, plenty of time to be killed.
[[noreturn]] void WriteLargeBundle(const std::string& path) {
  CaptureHeader header;
  header.created_utc = "2026-12-14T10:00:00Z";
  header.writer = "kill_during_write_test";
  header.subject_id = "large";
  header.session_id = "kill";
  const CaptureMetadata m = MakeCaptureMetadata(
      LoadRig(std::string(POLESCAN_SOURCE_DIR) + "/datasets/rigs/yamauchi2007.json"), header,
      Provenance::ForTool("kill_during_write_test"));
  CaptureWriterOptions options;
  options.deflate_level = 9;
  CaptureWriter writer(path, m, options);
  std::mt19937 random(7);
  for (int repeat = 0; repeat < 1000; ++repeat) {  // far longer than the test waits
    for (int r = 0; r < int(m.rangefinders.size()); ++r) {
      for (int f = 0; f < m.rangefinders[r].num_frames(); ++f) {
        ImageU8 image(640, 480);
        for (auto& p : image.data) p = std::uint8_t(random());
        writer.WriteFrame(r, f, image);
      }
    }
  }
  std::_Exit(3);  // never reached in the test
}

TEST(KillDuringWrite, NothingAtTheFinalPath) {
  const fs::path dir = fs::path(::testing::TempDir()) / "kill_during_write";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string path = (dir / "S001.h5").string();

  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) WriteLargeBundle(path);

  // Wait until the temporary file holds several megabytes of frames.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  std::uintmax_t partial_size = 0;
  fs::path partial;
  while (std::chrono::steady_clock::now() < deadline) {
    for (const auto& entry : fs::directory_iterator(dir)) {
      if (IsPartialOutputName(entry.path().filename().string())) {
        partial = entry.path();
        std::error_code ignored;
        partial_size = fs::file_size(partial, ignored);
      }
    }
    if (partial_size > 8u << 20) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_GT(partial_size, 8u << 20) << "the writer never got going";
  ASSERT_EQ(kill(child, SIGKILL), 0);
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFSIGNALED(status));
  EXPECT_EQ(WTERMSIG(status), SIGKILL);

  EXPECT_FALSE(fs::exists(path)) << "a killed writer left a file at the final path";
  // What remains is only the hidden temporary, which no reader takes for a bundle.
  for (const auto& entry : fs::directory_iterator(dir)) {
    EXPECT_TRUE(IsPartialOutputName(entry.path().filename().string())) << entry.path();
  }
  EXPECT_FALSE(ValidateCaptureBundle(partial.string(), {false}).empty());
  fs::remove_all(dir);
}

}  // namespace
}  // namespace polescan
