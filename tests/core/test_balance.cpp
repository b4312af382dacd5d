// The adaptive split of a parallel loop's work (core/balance.hpp).
#include <gtest/gtest.h>

#include <random>

#include "core/balance.hpp"

using namespace vpump;

namespace {
/// The parts of n items for a team of `threads`, checked to tile [0, n) in thread order.
std::vector<long> parts(const LoadBalance& b, int threads, long n) {
  std::vector<long> size;
  long next = 0;
  for (int t = 0; t < threads; ++t) {
    const auto [first, last] = b.range(t, threads, n);
    EXPECT_EQ(first, next) << "thread " << t << " of " << threads << ", " << n << " items";
    EXPECT_LE(first, last);
    size.push_back(last - first);
    next = last;
  }
  EXPECT_EQ(next, n);
  return size;
}
}  // namespace

TEST(LoadBalance, StartsEqualAndTilesTheItemsWhateverTheSpeeds) {
  LoadBalance b;
  b.prepare(2);
  EXPECT_EQ(parts(b, 2, 64), (std::vector<long>{32, 32}));
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> speed(0.1, 10.0);
  for (int threads : {2, 3, 5}) {
    b.prepare(threads);
    for (int step = 0; step < 50; ++step) {
      for (long n : {0L, 1L, 7L, 64L, 45192L}) parts(b, threads, n);
      for (int t = 0; t < threads; ++t) b.record(t, threads, 1000, 1000.0 / speed(rng));
      b.update();
    }
  }
}

TEST(LoadBalance, GivesTheFasterOneMoreAndSettlesAtTheSpeedRatio) {
  LoadBalance b;
  b.prepare(2);
  // Thread 1 takes 1.5 times as long per item as thread 0.
  for (int step = 0; step < 100; ++step) {
    const auto size = parts(b, 2, 64000);
    b.record(0, 2, size[0], 1.0 * size[0]);
    b.record(1, 2, size[1], 1.5 * size[1]);
    b.update();
  }
  const auto size = parts(b, 2, 64000);
  EXPECT_NEAR(static_cast<double>(size[0]) / size[1], 1.5, 0.01);
  EXPECT_NEAR(b.weight(0) / b.weight(1), 1.5, 0.01);
}

TEST(LoadBalance, AnotherTeamSizeOrNoMeasureKeepsTheSplit) {
  LoadBalance b;
  b.prepare(2);
  b.record(0, 2, 10, 1.0);
  b.record(1, 2, 10, 4.0);
  b.update();
  const auto moved = parts(b, 2, 1000);
  EXPECT_GT(moved[0], moved[1]);
  // A team of another size (nested, limited) gets the equal split and records nothing.
  EXPECT_EQ(parts(b, 4, 1000), (std::vector<long>{250, 250, 250, 250}));
  b.record(0, 4, 10, 100.0);
  // A thread that had nothing to do leaves the split as it is.
  b.record(0, 2, 0, 0.0);
  b.update();
  EXPECT_EQ(parts(b, 2, 1000), moved);
}
