#include "polescan/util/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "polescan/util/error.h"

namespace polescan {
namespace {

std::atomic<int> g_temp_counter{0};
constexpr const char* kPartialMarker = ".partial-";

void FsyncPath(const std::string& path, bool directory) {
  const int fd = ::open(path.c_str(), directory ? (O_RDONLY | O_DIRECTORY) : O_RDONLY);
  if (fd < 0) return;  // best effort: the rename itself is what guarantees atomicity
  ::fsync(fd);
  ::close(fd);
}

}  // namespace

AtomicOutput::AtomicOutput(std::string final_path) : final_path_(std::move(final_path)) {
  namespace fs = std::filesystem;
  const fs::path final_fs(final_path_);
  if (final_path_.empty()) throw InputError("output path is empty");
  const fs::path parent = final_fs.has_parent_path() ? final_fs.parent_path() : fs::path(".");
  if (!fs::is_directory(parent)) {
    throw InputError::At(final_path_, "", "output folder " + parent.string() + " does not exist");
  }
  temp_path_ = (parent / ("." + final_fs.filename().string() + kPartialMarker + std::to_string(::getpid()) + "-" +
                          std::to_string(g_temp_counter.fetch_add(1))))
                   .string();
  std::remove(temp_path_.c_str());
}

AtomicOutput::~AtomicOutput() {
  if (!committed_) std::remove(temp_path_.c_str());
}

void AtomicOutput::Commit() {
  if (committed_) return;
  FsyncPath(temp_path_, false);
  if (std::rename(temp_path_.c_str(), final_path_.c_str()) != 0) {
    const std::string reason = std::strerror(errno);
    std::remove(temp_path_.c_str());
    throw InternalError(final_path_ + ": cannot move the finished output into place: " + reason);
  }
  committed_ = true;
  const std::filesystem::path parent = std::filesystem::path(final_path_).parent_path();
  FsyncPath(parent.empty() ? "." : parent.string(), true);
}

void WriteFileAtomically(const std::string& path, const std::string& contents) {
  AtomicOutput out(path);
  {
    std::ofstream file(out.temp_path(), std::ios::binary | std::ios::trunc);
    if (!file) throw InternalError(path + ": cannot create " + out.temp_path());
    file.write(contents.data(), std::streamsize(contents.size()));
    file.flush();
    if (!file) throw InternalError(path + ": write failed: " + std::strerror(errno));
  }
  out.Commit();
}

std::string ReadFileToString(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError::At(path, "", "cannot open for reading");
  std::ostringstream buffer;
  buffer << in.rdbuf();
  if (in.bad()) throw InputError::At(path, "", "read failed");
  return buffer.str();
}

bool IsPartialOutputName(const std::string& file_name) {
  return !file_name.empty() && file_name[0] == '.' && file_name.find(kPartialMarker) != std::string::npos;
}

}  // namespace polescan
