// Wall-clock time of a stage, for the figures tools print and record
// (--summary). Monotonic (std::chrono::steady_clock): never runs backwards
// when the system clock is set.
//
//   Stopwatch stopwatch;
//   Decode(...);
//   summary.decode_seconds = stopwatch.Seconds();
//   stopwatch.Restart();
#pragma once

#include <chrono>

namespace polescan {

class Stopwatch {
 public:
  Stopwatch() : start_(std::chrono::steady_clock::now()) {}
  // Seconds since construction or the last Restart().
  double Seconds() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count(); }
  void Restart() { start_ = std::chrono::steady_clock::now(); }
  // Seconds since construction or the last Restart() or Lap(), and restarts.
  double Lap() {
    const double seconds = Seconds();
    Restart();
    return seconds;
  }

 private:
  std::chrono::steady_clock::time_point start_;
};

}  // namespace polescan
