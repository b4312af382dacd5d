#pragma once
// A live progress line on stderr: simulated time, percentage, steps/s, ETA.
#include <chrono>
#include <cstdio>

namespace vpump {

class Progress {
 public:
  /// `first`: the step the run starts from (a restart's checkpoint).
  Progress(double t_end, long steps, bool quiet, long first = 0) : t_end_(t_end), steps_(steps), first_(first), quiet_(quiet) {}
  void update(double t, long step) {
    if (quiet_) return;
    const auto now = std::chrono::steady_clock::now();
    if (step != steps_ && now - last_ < std::chrono::milliseconds(500)) return;
    last_ = now;
    const double wall = std::chrono::duration<double>(now - start_).count();
    const double rate = wall > 0 ? (step - first_) / wall : 0.0;
    const double eta = rate > 0 ? (steps_ - step) / rate : 0.0;
    const int e = static_cast<int>(eta);
    std::fprintf(stderr, "\r  t = %8.4f / %g s  %5.1f%%  %8.0f steps/s  ETA %02d:%02d:%02d ", t, t_end_,
                 100.0 * step / steps_, rate, e / 3600, e / 60 % 60, e % 60);
    if (step == steps_) std::fprintf(stderr, "\n");
  }

 private:
  double t_end_;
  long steps_;
  long first_;
  bool quiet_;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
  std::chrono::steady_clock::time_point last_{};
};

}  // namespace vpump
