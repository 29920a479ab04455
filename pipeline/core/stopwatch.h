// Elapsed wall time for stage timings and progress: the one clock every stage and tool reads.
#pragma once

#include <chrono>

namespace prt {

class Stopwatch {
 public:
  using Clock = std::chrono::steady_clock;

  Stopwatch() : start_(Clock::now()) {}
  // Seconds since construction or the last Restart.
  double Seconds() const { return std::chrono::duration<double>(Clock::now() - start_).count(); }
  void Restart() { start_ = Clock::now(); }

 private:
  Clock::time_point start_;
};

}  // namespace prt
