#pragma once
// The split of a parallel loop's contiguous work among the threads of a team,
// adapted step by step to how fast each thread went. On a shared machine the
// cores are not equally fast, and which one is slower changes within a run,
// so an equal static share leaves the faster thread waiting at the barrier
// (docs/performance.md). Only the loops whose results do not depend on the
// split use it: each item is computed the same way whichever thread takes
// it, so the bits stay those of the equal split.
#include <algorithm>
#include <chrono>
#include <cstddef>
#include <utility>
#include <vector>

namespace vpump {

/// Structures with fewer markers run their IB loops (and the loop
/// diagnostics over their points) on one thread: an OpenMP region costs more
/// than the work of a few thousand markers (vpump_bench's ib keys measure
/// both). The results do not depend on the switch.
inline constexpr std::size_t kParallelMarkers = 16384;

class LoadBalance {
 public:
  using Clock = std::chrono::steady_clock;

  /// Call before the parallel region, with the team size it will have.
  void prepare(int threads) {
    if (static_cast<int>(weight_.size()) != threads) {
      weight_.assign(static_cast<std::size_t>(threads), 1.0);
      items_.assign(static_cast<std::size_t>(threads), 0);
      seconds_.assign(static_cast<std::size_t>(threads), 0.0);
    }
    team_ = threads;
  }

  /// Thread t's items [first, last) of n, the threads' parts in thread order.
  /// A team of another size than prepared for gets the equal split.
  [[nodiscard]] std::pair<long, long> range(int t, int threads, long n) const {
    if (threads != team_) return {n * t / threads, n * (t + 1) / threads};
    double before = 0.0, total = 0.0;
    for (int s = 0; s < threads; ++s) {
      total += weight_[static_cast<std::size_t>(s)];
      if (s < t) before += weight_[static_cast<std::size_t>(s)];
    }
    // Thread t's end and thread t + 1's start come from the same sum, added
    // in the same order, so the parts tile [0, n) exactly.
    const double upto = before + weight_[static_cast<std::size_t>(t)];
    auto at = [&](double w) { return std::min(n, static_cast<long>(static_cast<double>(n) * (w / total))); };
    return {t == 0 ? 0 : at(before), t + 1 == threads ? n : at(upto)};
  }

  /// Thread t did `items` in `seconds` (call it before the region's barrier).
  void record(int t, int threads, long items, double seconds) {
    if (threads != team_) return;
    items_[static_cast<std::size_t>(t)] = items;
    seconds_[static_cast<std::size_t>(t)] = seconds;
  }

  /// After the region, on one thread: the next split from the recorded speeds,
  /// smoothed, so that a single slow step moves it little.
  void update() {
    const int n = team_;
    if (n < 2) return;
    std::vector<double>& speed = scratch_;
    speed.assign(static_cast<std::size_t>(n), 0.0);
    double mean = 0.0;
    for (int t = 0; t < n; ++t) {
      const auto i = static_cast<std::size_t>(t);
      if (items_[i] <= 0 || seconds_[i] <= 0.0) return;  // nothing measured: keep the split
      speed[i] = static_cast<double>(items_[i]) / seconds_[i];
      mean += speed[i] / n;
    }
    double total = 0.0;
    for (int t = 0; t < n; ++t) {
      const auto i = static_cast<std::size_t>(t);
      weight_[i] = std::clamp((1.0 - kRate) * weight_[i] + kRate * speed[i] / mean, kMinWeight, kMaxWeight);
      total += weight_[i] / n;
    }
    for (double& w : weight_) w /= total;
  }

  [[nodiscard]] static double seconds_since(Clock::time_point t0) {
    return std::chrono::duration<double>(Clock::now() - t0).count();
  }
  /// The current weight of thread t (1: an equal share).
  [[nodiscard]] double weight(int t) const { return weight_.at(static_cast<std::size_t>(t)); }

 private:
  static constexpr double kRate = 0.25, kMinWeight = 0.25, kMaxWeight = 4.0;
  int team_ = 0;
  std::vector<double> weight_, seconds_, scratch_;
  std::vector<long> items_;
};

}  // namespace vpump
