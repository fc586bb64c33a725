#pragma once
/// Progress and cancellation for long computations. The library never
/// prints: an algorithm that runs long takes a `const Progress*` (nullptr =
/// none), calls `report()` now and then from its calling thread, and returns
/// `Status(Error::kCancelled, ...)` once `cancelled()` turns true. The CLI
/// turns reports into a bar on a terminal (cli::Run::progress_sink()).

#include <atomic>
#include <functional>
#include <string>

namespace geom {

class Progress {
 public:
  /// `fraction` in [0, 1]; `stage` names the current step ("rasterize").
  using Callback = std::function<void(double fraction, const std::string& stage)>;

  Progress() = default;
  explicit Progress(Callback cb) : cb_(std::move(cb)) {}

  /// Thread-safe as long as the callback is; callers report from one thread.
  void report(double fraction, const std::string& stage) const {
    if (cb_) cb_(fraction, stage);
  }
  void cancel() { cancelled_.store(true, std::memory_order_relaxed); }
  bool cancelled() const { return cancelled_.load(std::memory_order_relaxed); }

 private:
  Callback cb_;
  std::atomic<bool> cancelled_{false};
};

}  // namespace geom
