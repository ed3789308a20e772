// Helpers shared by polescan's unit tests (header-only, test code only).
#pragma once

#include <filesystem>
#include <functional>
#include <string>

#include <gtest/gtest.h>

#include "polescan/util/error.h"

namespace polescan::testing {

// An empty folder for one test: <gtest temp dir>/<prefix>_<name>, removed and recreated.
inline std::filesystem::path FreshDir(const std::string& prefix, const std::string& name) {
  const std::filesystem::path dir = std::filesystem::path(::testing::TempDir()) / (prefix + "_" + name);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

// The message of the polescan error `f` throws, "(no error)" when it throws
// none; ErrorOf<InputError>(f) catches only that kind (any other escapes and
// fails the test).
template <typename E = Error>
std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace polescan::testing
