#include "polescan/util/sha256.h"

#include <cstdio>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "polescan/util/error.h"

namespace polescan {
namespace {

// FIPS 180-4 / NIST CSHA test vectors.
TEST(Sha256, KnownVectors) {
  EXPECT_EQ(Sha256Hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(Sha256Hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(Sha256Hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  EXPECT_EQ(Sha256Hex(std::string(1000000, 'a')),
            "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

TEST(Sha256, IncrementalUpdatesMatchOneShot) {
  std::string text;
  for (int i = 0; i < 1000; ++i) text += static_cast<char>((i * 131) % 251);
  for (std::size_t split : {0u, 1u, 55u, 56u, 63u, 64u, 65u, 500u, 999u}) {
    Sha256 hash;
    hash.Update(text.substr(0, split));
    hash.Update(text.substr(split));
    EXPECT_EQ(hash.HexDigest(), Sha256Hex(text)) << "split " << split;
  }
}

TEST(Sha256, FileDigestMatchesBytes) {
  const std::string path = ::testing::TempDir() + "/sha256_test.bin";
  std::string bytes(3 * 1024 * 1024 + 17, '\0');
  for (std::size_t i = 0; i < bytes.size(); ++i) bytes[i] = static_cast<char>(i * 7 + (i >> 10));
  {
    std::ofstream out(path, std::ios::binary);
    out.write(bytes.data(), std::streamsize(bytes.size()));
  }
  EXPECT_EQ(Sha256OfFile(path), Sha256Hex(bytes));
  std::remove(path.c_str());
  EXPECT_THROW(Sha256OfFile(path), InputError);
}

}  // namespace
}  // namespace polescan
