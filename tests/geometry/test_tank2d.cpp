// tank2d geometry (docs/model.md §2): point counts, rest state, drive, symmetry.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "geometry/tank2d.hpp"
#include "ib/forces.hpp"

using namespace vpump;

TEST(Tank2D, PointCountsMatchThePaperAt512x128) {
  const Tank2D m = build_tank2d(Tank2DParams{});
  EXPECT_EQ(m.structure.group("tube_lower").count + m.structure.group("tube_upper").count, 1366);
  EXPECT_EQ(m.structure.group("tank").count, 4704);
  EXPECT_DOUBLE_EQ(m.grid.h, 20.0 / 512);
  // Every spacing is at most h/4, and the measures sum to the fiber lengths.
  for (const auto& l : m.structure.links) EXPECT_LE(l.rest, m.grid.h / 4 * (1 + 1e-12));
  const auto& tank = m.structure.group("tank");
  EXPECT_NEAR(m.structure.measure.segment(tank.first, tank.count).sum(), 45.9375, 1e-10);
  const auto& tube = m.structure.group("tube_upper");
  EXPECT_NEAR(m.structure.measure.segment(tube.first, tube.count).sum(), 20.0 / 3, 1e-10);
}

TEST(Tank2D, GeometryScalesWithTheGrid) {
  Tank2DParams p;
  p.cells = {256, 64};
  const Tank2D m = build_tank2d(p);
  EXPECT_EQ(m.structure.group("tank").count, 2352);  // inset stays 0.5078125 cm = 6.5 h
  EXPECT_EQ(m.structure.group("tube_upper").count, 342);
  p.cells = {500, 125};  // 20/500: no length is a multiple of h/4 any more
  const Tank2D q = build_tank2d(p);
  for (const auto& l : q.structure.links) EXPECT_LE(l.rest, q.grid.h / 4 * (1 + 1e-12));
  EXPECT_DOUBLE_EQ(q.structure.position.row(0).minCoeff(), 0.5078125);
}

TEST(Tank2D, RestStateFeelsZeroForce) {
  const Tank2D m = build_tank2d(Tank2DParams{});
  Points<2> F;
  compute_forces(m.structure, F);
  EXPECT_LT(F.cwiseAbs().maxCoeff(), 1e-9);
}

TEST(Tank2D, GeometryIsMirrorSymmetricAboutXEquals10) {
  const Tank2D m = build_tank2d(Tank2DParams{});
  const auto& X = m.structure.position;
  for (const char* name : {"tube_lower", "tube_upper"}) {
    const auto& g = m.structure.group(name);
    for (int k = 0; k < g.count; ++k) {
      const int mirror = g.first + g.count - 1 - k;
      EXPECT_NEAR(X(0, g.first + k) + X(0, mirror), 20.0, 1e-12);
      EXPECT_NEAR(X(1, g.first + k), X(1, mirror), 1e-12);
    }
  }
  // The tank as a point set: every point has its mirror image in the set.
  const auto& t = m.structure.group("tank");
  int matched = 0;
  for (int k = t.first; k < t.first + t.count; ++k)
    for (int l = t.first; l < t.first + t.count; ++l)
      if (std::abs(20.0 - X(0, k) - X(0, l)) < 1e-9 && std::abs(X(1, k) - X(1, l)) < 1e-9) {
        ++matched;
        break;
      }
  EXPECT_EQ(matched, t.count);
}

TEST(Tank2D, DriveFollowsEq17) {
  Tank2DParams p;
  p.pump.timing = {2.0, 0.5};  // P = 0.5 s, squeeze for 0.25 s
  const Tank2D m = build_tank2d(p);
  const auto& pump = m.pump;
  EXPECT_NEAR(pump.x0(), 25.0 / 3, 1e-12);
  EXPECT_NEAR(pump.length(), 5.0 / 3, 1e-12);
  const double xmid = 25.0 / 3 + 5.0 / 6;
  EXPECT_NEAR(pump.displacement(xmid, 0.125), 0.5, 1e-12);   // peak: a sin(pi/2) sin(pi/2)
  EXPECT_NEAR(pump.displacement(xmid, 0.0625), 0.5 * std::sin(std::numbers::pi / 4), 1e-12);
  EXPECT_NEAR(pump.displacement(25.0 / 3 + 5.0 / 12, 0.125), 0.5 * std::sin(std::numbers::pi / 4), 1e-12);
  EXPECT_NEAR(pump.displacement(xmid, 0.125 + 3 * 0.5), 0.5, 1e-12);  // mod(t, P)
  EXPECT_EQ(pump.displacement(xmid, 0.3), 0.0);                       // rest phase
  EXPECT_EQ(pump.displacement(xmid, 0.49), 0.0);
  EXPECT_EQ(pump.displacement(7.0, 0.125), 0.0);  // outside the pumped section
  EXPECT_EQ(pump.displacement(10.5, 0.125), 0.0);

  Points<2> Z = m.structure.target;
  pump.update_targets(0.125, Z);
  const auto& up = m.structure.group("tube_upper");
  const auto& lo = m.structure.group("tube_lower");
  for (int k = 0; k < up.count; ++k) {
    const double x = Z(0, up.first + k);
    const double A = pump.displacement(x, 0.125);
    EXPECT_NEAR(Z(1, up.first + k), 3.0 - A, 1e-12);
    EXPECT_NEAR(Z(1, lo.first + k), 2.0 + A, 1e-12);
  }
  EXPECT_GT(pump.pumped_points(), 2 * 170);
  Points<2> rest = m.structure.target;
  pump.update_targets(0.4, rest);
  EXPECT_EQ((rest - m.structure.target).cwiseAbs().maxCoeff(), 0.0);
}
