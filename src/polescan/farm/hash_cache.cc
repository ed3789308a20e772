#include "polescan/farm/hash_cache.h"

#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include <fmt/format.h>

#include "polescan/farm/process.h"
#include "polescan/util/atomic_file.h"
#include "polescan/util/error.h"
#include "polescan/util/sha256.h"

namespace polescan::farm {
namespace {

std::string StatLine(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) throw InputError::At(path, "", "cannot be read (missing)");
  if (!S_ISREG(st.st_mode)) throw InputError::At(path, "", "not a regular file");
  return fmt::format("{} {} {}.{:09d} {}.{:09d}", st.st_size, st.st_ino, st.st_mtim.tv_sec, st.st_mtim.tv_nsec,
                     st.st_ctim.tv_sec, st.st_ctim.tv_nsec);
}

// "captures/S0001.h5" -> "captures%2FS0001.h5": '/' and '%' percent-encoded,
// so that two paths never share an entry.
std::string EntryName(const std::string& path) {
  std::string name;
  for (char c : std::filesystem::path(path).lexically_normal().string()) {
    if (c == '/') name += "%2F";
    else if (c == '%') name += "%25";
    else name += c;
  }
  return name;
}

}  // namespace

HashCache::HashCache(std::string directory) : directory_(std::move(directory)) {}

std::string HashCache::Remembered(const std::string& path, const std::string& suffix,
                                  std::string (*compute)(const std::string& path)) const {
  const std::string before = StatLine(path);
  const std::string entry = (std::filesystem::path(directory_) / (EntryName(path) + suffix)).string();
  {
    std::ifstream in(entry);
    std::string stat_line, value;
    if (std::getline(in, stat_line) && std::getline(in, value) && stat_line == before && !value.empty()) {
      return value;
    }
  }
  const std::string value = compute(path);
  // A file that changed while it was read is read again next time.
  if (StatLine(path) == before) {
    std::filesystem::create_directories(directory_);
    WriteFileAtomically(entry, before + "\n" + value + "\n");
  }
  return value;
}

std::string HashCache::Sha256(const std::string& path) const { return Remembered(path, ".sha256", Sha256OfFile); }

std::string HashCache::ToolVersion(const std::string& tool) const {
  return Remembered(tool, ".version", [](const std::string& path) {
    const std::string out = (std::filesystem::temp_directory_path() /
                             ("polescan-farm-version-" + std::to_string(::getpid()))).string();
    const ProcessResult r = RunProcess({path, "--version"}, out, "");
    const std::string line = LastLine(out);
    std::filesystem::remove(out);
    if (!r.ok() || line.empty()) throw InputError::At(path, "--version", "the tool does not run (" + r.Describe() + ")");
    return line;
  });
}

}  // namespace polescan::farm
