#include "polescan/util/atomic_file.h"

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "polescan/util/error.h"

namespace polescan {
namespace {

namespace fs = std::filesystem;

fs::path FreshDir(const std::string& name) {
  const fs::path dir = fs::path(::testing::TempDir()) / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

TEST(AtomicOutput, NothingAtFinalPathUntilCommit) {
  const fs::path dir = FreshDir("atomic_commit");
  const std::string final_path = (dir / "out.txt").string();
  {
    AtomicOutput out(final_path);
    EXPECT_TRUE(IsPartialOutputName(fs::path(out.temp_path()).filename().string()));
    std::ofstream(out.temp_path()) << "hello";
    EXPECT_FALSE(fs::exists(final_path));
    out.Commit();
    EXPECT_FALSE(fs::exists(out.temp_path()));
  }
  EXPECT_EQ(ReadFileToString(final_path), "hello");
}

TEST(AtomicOutput, AbandonedOutputLeavesNothing) {
  const fs::path dir = FreshDir("atomic_abandon");
  const std::string final_path = (dir / "out.txt").string();
  std::ofstream(final_path) << "old";
  {
    AtomicOutput out(final_path);
    std::ofstream(out.temp_path()) << "half-written";
  }
  EXPECT_EQ(ReadFileToString(final_path), "old");  // the previous output is untouched
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);
}

TEST(AtomicOutput, MissingFolderIsAnInputError) {
  EXPECT_THROW(AtomicOutput("/nonexistent-folder-polescan/x.h5"), InputError);
}

TEST(WriteFileAtomically, ReplacesContents) {
  const fs::path dir = FreshDir("atomic_write");
  const std::string path = (dir / "a.json").string();
  WriteFileAtomically(path, "1");
  WriteFileAtomically(path, "22");
  EXPECT_EQ(ReadFileToString(path), "22");
  EXPECT_FALSE(IsPartialOutputName("a.json"));
}

}  // namespace
}  // namespace polescan
