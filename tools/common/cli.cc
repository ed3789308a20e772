#include "tools/common/cli.h"

#include <malloc.h>
#include <omp.h>

#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <thread>

#include <unistd.h>

#include <tbb/global_control.h>

#include "polescan/util/error.h"
#include "polescan/util/logging.h"
#include "polescan/util/timer.h"
#include "polescan/util/version.h"

namespace polescan::cli {

struct Tool::ThreadLimit {
  explicit ThreadLimit(int n) : control(tbb::global_control::max_allowed_parallelism, std::size_t(n)) {}
  tbb::global_control control;
};

namespace {

// A tool is one batch run that allocates and frees buffers of tens to hundreds
// of MB, stage after stage. By default glibc hands each large block back to the
// kernel when it is freed (blocks from 128 KiB up are mmap'ed, and the heap's top
// is trimmed), so the next stage faults every page in again; on this machine,
// a VM, page faults took 11 % of polescan-poisson-mesh's time. Freed memory is
// kept for reuse instead, and returned at exit (docs/farm.md gives the
// times and peak memory with and without).
void KeepFreedMemory() {
  mallopt(M_MMAP_MAX, 0);        // large blocks from the heap, not from mmap
  mallopt(M_TRIM_THRESHOLD, -1);  // never trim the heap's top
  mallopt(M_TOP_PAD, 64 << 20);   // grow the heap 64 MiB at a time
}

// Transparent huge pages for the heap (one fault per 2 MiB instead of per
// 4 KiB) where the kernel gives them on request (madvise mode, as Debian's
// default). glibc asks for them only under its tunable glibc.malloc.hugetlb,
// which it reads at start-up; so a tool started without GLIBC_TUNABLES starts
// itself again, once, with it set: the same process and arguments. A
// GLIBC_TUNABLES of the caller's own, even empty, is left alone (and so is
// this), and if the new start fails the tool goes on as it is.
void StartWithHugePages(char** argv) {
  if (std::getenv("GLIBC_TUNABLES") != nullptr) return;
  if (::setenv("GLIBC_TUNABLES", "glibc.malloc.hugetlb=1", 1) != 0) return;
  ::execv("/proc/self/exe", argv);
  ::unsetenv("GLIBC_TUNABLES");
}

}  // namespace

Tool::Tool(std::string name, const std::string& description)
    : name_(std::move(name)), app_(description, "polescan-" + name_), summary_("polescan-" + name_) {
  KeepFreedMemory();
  // Every option's default shows in --help (an option without one, such as
  // an output path, shows none).
  app_.option_defaults()->always_capture_default();
  app_.set_version_flag("--version", VersionLine(name_));
  app_.add_option("--threads", threads_, "Worker threads (0 = all cores); outputs do not depend on it")
      ->check(CLI::Range(0, 1024));
  app_.add_option("--log-level", log_level_, "error, warn, info or debug (messages go to stderr)");
  app_.add_option("--summary", summary_path_,
                  "also write the run's figures, times and peak memory here (JSON, format/summary.md)");
  app_.footer(
      "Exit codes: 0 success; 1 internal failure; 2 bad input (the message names the file and field).");
}

Tool::~Tool() = default;

int Tool::Run(int argc, char** argv, const std::function<int()>& body) {
  if (huge_page_start_) StartWithHugePages(argv);
  const Stopwatch stopwatch;
  try {
    app_.parse(argc, argv);
  } catch (const CLI::Success& e) {  // --help and --version
    return app_.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "polescan-" << name_ << ": " << e.what() << " (see --help)\n";
    return kExitBadInput;
  }
  try {
    ConfigureLogging(name_, log_level_);
    const int n = threads_ > 0 ? threads_ : int(std::max(1u, std::thread::hardware_concurrency()));
    thread_limit_ = std::make_unique<ThreadLimit>(n);
    omp_set_num_threads(n);
    const int code = body();
    if (code == kExitOk && !summary_path_.empty()) summary_.Write(summary_path_, stopwatch.Seconds());
    return code;
  } catch (const InputError& e) {
    Fail("polescan-" + name_ + ": error: " + e.what(), kExitBadInput);
  } catch (const std::exception& e) {
    Fail("polescan-" + name_ + ": internal error: " + e.what(), kExitInternal);
  }
  return kExitInternal;
}

// One line on stderr, then the exit without the libraries' teardown: the
// outputs' temporaries are gone already (their destructors ran while the
// exception unwound), and HDF5 crashes closing, at exit, a file that a full
// disk left half-flushed (measured: SIGSEGV in H5F__close_cb from H5_term_library).
[[noreturn]] void Tool::Fail(std::string message, int code) {
  for (char& c : message) {
    if (c == '\n' || c == '\r') c = ' ';
  }
  std::cout.flush();
  std::cerr << message << "\n";
  std::cerr.flush();
  std::fflush(nullptr);
  std::_Exit(code);
}

}  // namespace polescan::cli
