#include "polescan/util/timer.h"

#include <chrono>
#include <thread>

#include <gtest/gtest.h>

namespace polescan {
namespace {

TEST(Stopwatch, CountsSecondsAndRestarts) {
  Stopwatch watch;
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  const double first = watch.Seconds();
  EXPECT_GE(first, 0.019);
  EXPECT_LT(first, 5.0);
  watch.Restart();
  EXPECT_LT(watch.Seconds(), first);
  EXPECT_GE(watch.Seconds(), 0.0);
}

}  // namespace
}  // namespace polescan
