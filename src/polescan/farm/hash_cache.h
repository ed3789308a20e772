// The sha256 of study files, remembered by each file's stat (size, inode,
// modification and change times in nanoseconds), so that a stage's identity
// can be checked on every make run without reading unchanged captures again.
// A file whose stat changed is read again: touching it costs one hash, and an
// unchanged digest then rebuilds nothing.
//
//   HashCache cache("work/.farm/sha256");
//   const std::string digest = cache.Sha256("captures/S0001.h5");
//
// Entries are small files written atomically, one per hashed path, so that
// concurrent stages (make -j) never corrupt one another's entries; a damaged
// entry is ignored and rewritten.
#pragma once

#include <string>

namespace polescan::farm {

class HashCache {
 public:
  explicit HashCache(std::string directory);
  // 64 lowercase hex digits of the file's bytes; throws InputError naming the
  // file when it cannot be read.
  std::string Sha256(const std::string& path) const;
  // The first line `tool --version` prints ("polescan-fuse 0.1.0 (abc123)"),
  // remembered by the executable's stat like a digest; throws InputError when
  // the tool is missing or prints nothing.
  std::string ToolVersion(const std::string& tool) const;

 private:
  // The value remembered for `path` under `suffix`, or compute(path) remembered.
  std::string Remembered(const std::string& path, const std::string& suffix,
                         std::string (*compute)(const std::string& path)) const;
  std::string directory_;
};

}  // namespace polescan::farm
