#pragma once
/// Wall-clock stage timings for the statistics the libraries return and the
/// reports print (timings_ms).

#include <chrono>

namespace geom {

class Stopwatch {
 public:
  /// Milliseconds since construction or the last lap.
  double ms() const {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0_).count();
  }
  /// ms(), then starts the next lap.
  double lap_ms() {
    const auto now = std::chrono::steady_clock::now();
    const double d = std::chrono::duration<double, std::milli>(now - t0_).count();
    t0_ = now;
    return d;
  }

 private:
  std::chrono::steady_clock::time_point t0_ = std::chrono::steady_clock::now();
};

}  // namespace geom
