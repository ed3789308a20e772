// SHA-256 (FIPS 180-4), for provenance: every output records the digest of
// each of its inputs.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

namespace polescan {

class Sha256 {
 public:
  Sha256();
  void Update(const void* data, std::size_t size);
  void Update(const std::string& text) { Update(text.data(), text.size()); }
  // The digest as 64 lowercase hex digits. The object may not be updated after.
  std::string HexDigest();

 private:
  void ProcessBlock(const std::uint8_t* block);
  std::array<std::uint32_t, 8> state_;
  std::array<std::uint8_t, 64> buffer_;
  std::size_t buffered_ = 0;
  std::uint64_t total_bytes_ = 0;
  bool finished_ = false;
};

std::string Sha256Hex(const std::string& bytes);
// Streams the file; throws InputError naming it when it cannot be read.
std::string Sha256OfFile(const std::string& path);

}  // namespace polescan
