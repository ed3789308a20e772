// A steady-clock stopwatch for the times the stages report, in seconds.
//
//   const Stopwatch total;
//   Stopwatch step;
//   ...;
//   summary.solve_seconds = step.Seconds();
//   step.Restart();
#pragma once

#include <chrono>

namespace polescan {

class Stopwatch {
 public:
  Stopwatch() : start_(std::chrono::steady_clock::now()) {}
  // Seconds since construction or the last Restart().
  double Seconds() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count(); }
  void Restart() { start_ = std::chrono::steady_clock::now(); }

 private:
  std::chrono::steady_clock::time_point start_;
};

}  // namespace polescan
