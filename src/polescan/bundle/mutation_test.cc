// Corrupt bundles never crash a reader (issue 22): mutated copies of a small
// capture bundle and of a range bundle, each validated and read in a child
// process, must end in success, a bad-input error naming the file, or an
// internal error naming the file; never in a signal, a hang or unbounded
// memory. A mutation overwrites 1 to 16 bytes with random values (each at a
// random offset, half of them in the first 4 KB, where HDF5 keeps the
// superblock, the root group and most object headers) or cuts the file short.
// The seeds are fixed: the same files every run. For a longer hunt,
// POLESCAN_MUTATIONS=N mutations per kind from seed offset
// POLESCAN_MUTATION_OFFSET=K, of the files POLESCAN_MUTATION_CAPTURE and
// POLESCAN_MUTATION_RANGE instead of the fixture and the sample; with
// POLESCAN_MUTATION_KEEP=DIR each file that fails is kept there as <seed>.h5.
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "polescan/bundle/capture_bundle.h"
#include "polescan/bundle/range_bundle.h"
#include "polescan/bundle/range_sample.h"
#include "polescan/util/error.h"

namespace polescan {
namespace {

namespace fs = std::filesystem;

constexpr int kMutationsPerKind = 1000;  // CI: 2 x 1000 in about 22 s

long long FromEnvironment(const char* name, long long fallback) {
  const char* value = std::getenv(name);
  return value ? std::stoll(value) : fallback;
}
constexpr int kChildSeconds = 30;                       // a child still running then hangs
constexpr rlim_t kChildMemory = rlim_t(2) << 30;        // address space of a child: 2 GiB
#if defined(__SANITIZE_ADDRESS__)
constexpr bool kAddressSanitizer = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
constexpr bool kAddressSanitizer = true;
#else
constexpr bool kAddressSanitizer = false;
#endif
#else
constexpr bool kAddressSanitizer = false;
#endif

std::string ReadBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void WriteBytes(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
}

std::string Mutate(std::string bytes, std::uint64_t seed) {
  std::mt19937_64 random(seed);
  if (random() % 8 == 0) {
    bytes.resize(std::size_t(random() % bytes.size()));
    return bytes;
  }
  const int count = 1 + int(random() % 16);
  for (int k = 0; k < count; ++k) {
    const std::size_t span = random() % 2 == 0 ? std::min<std::size_t>(4096, bytes.size()) : bytes.size();
    bytes[std::size_t(random() % span)] = char(random() % 256);
  }
  return bytes;
}

enum class Outcome { kRead, kBadInput, kInternalError, kUnnamedError, kCrash, kHang };
const char* Name(Outcome o) {
  switch (o) {
    case Outcome::kRead: return "read";
    case Outcome::kBadInput: return "bad input (exit 2)";
    case Outcome::kInternalError: return "internal error naming the file (exit 1)";
    case Outcome::kUnnamedError: return "error not naming the file";
    case Outcome::kCrash: return "signal";
    case Outcome::kHang: return "hang";
  }
  return "?";
}

// Runs `read` on `path` in a child; its error message comes back through a pipe.
Outcome ReadInChild(const std::string& path, const std::function<void(const std::string&)>& read,
                    std::string* message) {
  int pipe_fds[2];
  if (::pipe(pipe_fds) != 0) throw InternalError("pipe failed");
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::close(pipe_fds[0]);
    if (!kAddressSanitizer) {  // its shadow memory needs terabytes of address space
      const rlimit memory{kChildMemory, kChildMemory};
      ::setrlimit(RLIMIT_AS, &memory);
    }
    ::alarm(kChildSeconds);
    int code = 0;
    std::string text;
    try {
      read(path);
    } catch (const InputError& e) {
      text = e.what();
      code = text.find(path) != std::string::npos ? 2 : 3;
    } catch (const std::exception& e) {
      text = e.what();
      code = text.find(path) != std::string::npos ? 1 : 3;
    }
    [[maybe_unused]] const ssize_t written = ::write(pipe_fds[1], text.data(), text.size());
    ::_exit(code);
  }
  ::close(pipe_fds[1]);
  message->clear();
  char buffer[4096];
  for (ssize_t n; (n = ::read(pipe_fds[0], buffer, sizeof buffer)) > 0;) message->append(buffer, std::size_t(n));
  ::close(pipe_fds[0]);
  int status = 0;
  ::waitpid(pid, &status, 0);
  if (WIFSIGNALED(status)) {
    *message = "signal " + std::to_string(WTERMSIG(status)) + " (" + strsignal(WTERMSIG(status)) + ")";
    return WTERMSIG(status) == SIGALRM ? Outcome::kHang : Outcome::kCrash;
  }
  switch (WEXITSTATUS(status)) {
    case 0: return Outcome::kRead;
    case 2: return Outcome::kBadInput;
    case 1: return Outcome::kInternalError;
    default: return Outcome::kUnnamedError;
  }
}

class Mutation : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(::testing::TempDir()) / ("polescan-mutation-" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // Mutates `source` kMutationsPerKind times (seeds base + i) and reads each copy.
  void Run(const std::string& source, std::uint64_t base, const std::function<void(const std::string&)>& read) {
    const std::string bytes = ReadBytes(source);
    ASSERT_GT(bytes.size(), 4096u) << source;
    std::string message;
    ASSERT_EQ(ReadInChild(source, read, &message), Outcome::kRead) << "the unmutated file: " << message;
    std::map<Outcome, int> counts;
    const std::string path = (dir_ / "mutated.h5").string();
    base += std::uint64_t(FromEnvironment("POLESCAN_MUTATION_OFFSET", 0));
    const long long n = FromEnvironment("POLESCAN_MUTATIONS", kMutationsPerKind);
    for (long long i = 0; i < n; ++i) {
      WriteBytes(path, Mutate(bytes, base + std::uint64_t(i)));
      const Outcome outcome = ReadInChild(path, read, &message);
      ++counts[outcome];
      const bool ok = outcome == Outcome::kRead || outcome == Outcome::kBadInput || outcome == Outcome::kInternalError;
      if (!ok && std::getenv("POLESCAN_MUTATION_KEEP")) {
        fs::copy_file(path, fs::path(std::getenv("POLESCAN_MUTATION_KEEP")) / (std::to_string(base + std::uint64_t(i)) + ".h5"),
                      fs::copy_options::overwrite_existing);
      }
      EXPECT_TRUE(outcome == Outcome::kRead || outcome == Outcome::kBadInput || outcome == Outcome::kInternalError)
          << "seed " << base + std::uint64_t(i) << ": " << Name(outcome) << ": " << message;
    }
    for (const auto& [outcome, n] : counts) std::printf("  %-40s %5d\n", Name(outcome), n);
  }
  fs::path dir_;
};

std::string SourceFromEnvironment(const char* name, const std::string& fallback) {
  const char* value = std::getenv(name);
  return value ? std::string(value) : fallback;
}

TEST_F(Mutation, CaptureBundlesNeverCrashTheReader) {
  const std::string fixture = std::string(POLESCAN_SOURCE_DIR) + "/format/fixtures/valid/tiny2-uint8.h5";
  Run(SourceFromEnvironment("POLESCAN_MUTATION_CAPTURE", fixture), 1000000, [](const std::string& path) {
    ValidateCaptureBundle(path);
    const CaptureReader reader(path);
    for (int r = 0; r < reader.num_rangefinders(); ++r) {
      reader.ReadStack<std::uint16_t>(r);
      reader.ReadTexture<std::uint16_t>(r);
    }
  });
}

TEST_F(Mutation, RangeBundlesNeverCrashTheReader) {
  // The source is written in a child too, so that this process starts no
  // thread pool before it forks.
  std::string source = (dir_ / "range.h5").string();
  const std::string capture = std::string(POLESCAN_SOURCE_DIR) + "/format/fixtures/valid/tiny2-uint8.h5";
  std::string message;
  ASSERT_EQ(ReadInChild(capture, [&](const std::string& path) {
              WriteRangeBundle(source, MakeSampleRangeBundle(CaptureReader(path).metadata()));
            }, &message), Outcome::kRead) << message;
  source = SourceFromEnvironment("POLESCAN_MUTATION_RANGE", source);
  Run(source, 2000000, [](const std::string& path) {
    ValidateRangeBundle(path);
    ReadRangeBundle(path);
  });
}

}  // namespace
}  // namespace polescan
