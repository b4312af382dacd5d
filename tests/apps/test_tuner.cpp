// The IB overlap tuner (apps/coupling.hpp): it times both ways in turns and
// keeps the faster, again every period; it never overlaps when it cannot.
#include <gtest/gtest.h>

#include "apps/coupling.hpp"

using vpump::detail::OverlapTuner;

namespace {
/// Runs `steps` steps in which the overlapped way takes `with` s and the other `without` s;
/// returns how many of the last `tail` steps ran overlapped.
long run(OverlapTuner& t, long steps, double with, double without, long tail) {
  long overlapped = 0;
  for (long n = 0; n < steps; ++n) {
    const bool o = t.overlap();
    if (n >= steps - tail) overlapped += o;
    t.record(o ? with : without);
  }
  return overlapped;
}
}  // namespace

TEST(OverlapTuner, KeepsTheFasterWayAndRetunesEveryPeriod) {
  constexpr long round = 2 * OverlapTuner::block * OverlapTuner::blocks;
  OverlapTuner t;
  t.enable(true);
  // The first round tries both ways, half the steps each.
  EXPECT_EQ(run(t, round, 1.0, 2.0, round), round / 2);
  // Overlap faster: kept for the rest of the period.
  EXPECT_EQ(run(t, OverlapTuner::period - round, 1.0, 2.0, 1000), 1000);
  // The machine changes: the next round finds the other way faster, and keeps it.
  run(t, round, 3.0, 2.0, 0);
  EXPECT_EQ(run(t, OverlapTuner::period - round, 3.0, 2.0, 1000), 0);
}

TEST(OverlapTuner, NeverOverlapsWhenItCannot) {
  OverlapTuner t;
  t.enable(false);
  EXPECT_EQ(run(t, 3 * OverlapTuner::period, 1.0, 2.0, 3 * OverlapTuner::period), 0);
}
