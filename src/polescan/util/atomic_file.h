// Outputs are written to a temporary name beside the final path and renamed
// into place only when complete, so a failed or killed run never leaves a
// half-written file at the final path.
//
//   AtomicOutput out(final_path);          // picks out.temp_path()
//   WriteSomething(out.temp_path());
//   out.Commit();                          // fsync + rename(temp, final)
//   // destroyed without Commit(): the temporary file is removed.
//
// After SIGKILL the temporary file (".<name>.partial-<pid>-<n>") may remain;
// it never has the final name, and `polescan-verify` reports such leftovers.
#pragma once

#include <string>

namespace polescan {

class AtomicOutput {
 public:
  explicit AtomicOutput(std::string final_path);
  ~AtomicOutput();
  AtomicOutput(const AtomicOutput&) = delete;
  AtomicOutput& operator=(const AtomicOutput&) = delete;

  const std::string& temp_path() const { return temp_path_; }
  const std::string& final_path() const { return final_path_; }
  // Flushes the temporary file to disk and renames it to the final path.
  // Throws InternalError when the rename fails (the temporary is then removed).
  void Commit();
  bool committed() const { return committed_; }

 private:
  std::string final_path_;
  std::string temp_path_;
  bool committed_ = false;
};

// Writes `contents` to `path` atomically (through AtomicOutput).
void WriteFileAtomically(const std::string& path, const std::string& contents);

// Reads a whole file; throws InputError naming it when it cannot be read.
std::string ReadFileToString(const std::string& path);

// True when a file with the prefix of a temporary output lies at `path`.
bool IsPartialOutputName(const std::string& file_name);

}  // namespace polescan
