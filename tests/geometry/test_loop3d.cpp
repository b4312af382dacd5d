// loop3d geometry (docs/model.md §3): point counts, closure, spacing, rest
// state, the Eq. 11 drive, the loop's mirror symmetries and its volume.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <map>
#include <omp.h>
#include <set>
#include <tuple>

#include "geometry/loop3d.hpp"
#include "ib/forces.hpp"

using namespace vpump;

namespace {
constexpr double pi = std::numbers::pi;

std::tuple<long, long, long> key(const Eigen::Vector3d& x) {
  return {std::lround(x.x() * 1e8), std::lround(x.y() * 1e8), std::lround(x.z() * 1e8)};
}
}  // namespace

TEST(Loop3D, PointCountsAndSpacingAt32x128x64) {
  const Loop3D m = build_loop3d(Loop3DParams{});
  EXPECT_DOUBLE_EQ(m.grid.h, 0.125);
  // Rings: 2 pi 0.8 / (h/2) = 80.4 -> 84 (a multiple of 4); axial: 8 / (h/2) = 128
  // per tube and pi (2 + 0.8) / (h/2) = 140.7 -> 141 per torus.
  EXPECT_EQ(m.ring_points, 84);
  EXPECT_EQ(m.segment_rings, (std::array<int, 4>{128, 141, 128, 141}));
  EXPECT_EQ(m.rings, 538);
  EXPECT_EQ(m.structure.size(), 538 * 84);
  EXPECT_EQ(m.structure.group("soft").count, 129 * 84);  // both end rings: y = 4 and y = 12
  EXPECT_EQ(m.structure.group("torus_right").count, 140 * 84);
  // Two links and two bends per point; every link at most h/2 long.
  EXPECT_EQ(m.structure.links.size(), 2u * m.structure.size());
  EXPECT_EQ(m.structure.bends.size(), 2u * m.structure.size());
  double longest = 0.0, shortest = 1e9;
  for (const auto& l : m.structure.links) {
    longest = std::max(longest, l.rest);
    shortest = std::min(shortest, l.rest);
  }
  EXPECT_LE(longest, 0.0625 * (1 + 1e-12));
  EXPECT_GT(shortest, 0.02);  // the inner side of the tori: (2 - 0.8) pi / 141
  // The tethers by part.
  const auto& soft = m.structure.group("soft");
  EXPECT_EQ(m.structure.tether(soft.first), 10.0);
  EXPECT_EQ(m.structure.tether(m.structure.group("rigid").first), 1000.0);
  EXPECT_EQ(m.structure.tether(m.structure.group("torus_left").first), 1000.0);
}

TEST(Loop3D, EveryPointHasFourNeighboursAndEveryFiberCloses) {
  const Loop3D m = build_loop3d(Loop3DParams{});
  std::vector<std::set<int>> nb(m.structure.size());
  for (const auto& l : m.structure.links) {
    nb[l.i].insert(l.j);
    nb[l.j].insert(l.i);
  }
  for (int k = 0; k < m.structure.size(); ++k) ASSERT_EQ(nb[k].size(), 4u) << "point " << k;
  // The closing links (last ring to the first, last point of a ring to its first)
  // are as short as the others: the fibers close without a gap.
  const int nc = m.ring_points;
  for (int c = 0; c < nc; ++c) {
    const double gap = (m.structure.position.col((m.rings - 1) * nc + c) - m.structure.position.col(c)).norm();
    EXPECT_LT(gap, 0.0625 * (1 + 1e-12));
    EXPECT_GT(gap, 0.02);
  }
  const double ring_gap = (m.structure.position.col(nc - 1) - m.structure.position.col(0)).norm();
  EXPECT_NEAR(ring_gap, 2 * 0.8 * std::sin(pi / nc), 1e-12);
}

TEST(Loop3D, RestStateFeelsZeroForce) {
  const Loop3D m = build_loop3d(Loop3DParams{});
  Points<3> F;
  compute_forces(m.structure, F);
  EXPECT_LT(F.cwiseAbs().maxCoeff(), 1e-9);
  // And a perturbation is restored: the forces' work on it is negative.
  Structure<3> s = m.structure;
  for (int k = 0; k < s.size(); ++k) s.position(0, k) += 1e-3 * std::sin(0.37 * k);
  compute_forces(s, F);
  double work = 0.0;
  for (int k = 0; k < s.size(); ++k) work += F(0, k) * s.measure(k) * 1e-3 * std::sin(0.37 * k);
  EXPECT_LT(work, 0.0);
}

TEST(Loop3D, DriveFollowsEquation11) {
  Loop3DParams p;  // left third, a = 0.375, f = 3 Hz, d = 0.5
  const Loop3D m = build_loop3d(p);
  const LoopPump& pump = m.pump;
  EXPECT_DOUBLE_EQ(pump.y_start(), 4.0);
  EXPECT_NEAR(pump.y_end(), 4.0 + 8.0 / 3, 1e-12);
  const double P = 1.0 / 3, mid = 4.0 + 4.0 / 3;
  // Full squeeze at the section's middle at tau = dP/2; none at its ends or in the rest phase.
  EXPECT_NEAR(pump.displacement(mid, 0.25 * P), -0.375, 1e-12);
  EXPECT_NEAR(pump.displacement(mid, 0.25 * P + 5 * P), -0.375, 1e-9);
  EXPECT_NEAR(pump.displacement(4.0, 0.25 * P), 0.0, 1e-12);
  EXPECT_NEAR(pump.displacement(mid, 0.75 * P), 0.0, 1e-12);
  EXPECT_NEAR(pump.displacement(mid, 0.125 * P), -0.375 * 0.5, 1e-12);  // (1 - cos(pi/2))/2
  EXPECT_EQ(pump.displacement(9.0, 0.25 * P), 0.0);
  // Pumped points: the soft-tube rings with y in [4, 6.667]: 43 rings (y = 4 + k/16, k = 0..42).
  EXPECT_EQ(pump.pumped_points(), 43 * 84);
  // Targets: a concentric squeeze to radius R + A about the soft tube's axis.
  Points<3> Z = m.structure.target;
  pump.update_targets(0.25 * P, Z);
  double worst = 0.0;
  int moved = 0;
  for (int k = 0; k < m.structure.size(); ++k) {
    const Eigen::Vector3d z0 = m.structure.target.col(k), z = Z.col(k);
    if ((z - z0).norm() > 1e-12) ++moved;
    if (k < m.structure.group("soft").count) {  // the soft tube, end rings included
      const double r = std::hypot(z.x() - 2.0, z.z() - 2.0);
      worst = std::max(worst, std::abs(r - (0.8 + pump.displacement(z0.y(), 0.25 * P))));
      EXPECT_DOUBLE_EQ(z.y(), z0.y());
    }
  }
  EXPECT_LT(worst, 1e-12);
  EXPECT_EQ(moved, 42 * 84);  // the ring at y = 4 has A = 0; the last, at y = 6.625, not quite
  // The middle and right thirds are reachable.
  p.pump.start = 2.0 / 3;
  p.pump.end = 1.0;
  EXPECT_NEAR(build_loop3d(p).pump.y_start(), 4.0 + 16.0 / 3, 1e-12);
}

TEST(Loop3D, MeshHasTheLoopsMirrorSymmetries) {
  // x -> Lx - x and y -> Ly - y map the points onto points with the same tether
  // and measure: the geometry cannot prefer a direction round the loop.
  const Loop3D m = build_loop3d(Loop3DParams{});
  std::map<std::tuple<long, long, long>, std::pair<double, double>> points;
  for (int k = 0; k < m.structure.size(); ++k)
    points[key(m.structure.position.col(k))] = {m.structure.tether(k), m.structure.measure(k)};
  ASSERT_EQ(points.size(), static_cast<std::size_t>(m.structure.size()));  // no duplicates
  int missing_x = 0, missing_y = 0, different = 0;
  for (int k = 0; k < m.structure.size(); ++k) {
    Eigen::Vector3d x = m.structure.position.col(k);
    Eigen::Vector3d mx = x, my = x;
    mx.x() = 4.0 - x.x();   // x -> Lx - x
    my.y() = 16.0 - x.y();  // y -> Ly - y
    for (const auto& [mirror, missing] : {std::pair{mx, &missing_x}, std::pair{my, &missing_y}}) {
      const auto it = points.find(key(mirror));
      if (it == points.end()) {
        ++*missing;
        continue;
      }
      if (it->second.first != m.structure.tether(k) || std::abs(it->second.second - m.structure.measure(k)) > 1e-12)
        ++different;
    }
  }
  EXPECT_EQ(missing_x, 0);
  EXPECT_EQ(missing_y, 0);
  EXPECT_EQ(different, 0);
}

TEST(Loop3D, VolumeConvergesToTheAnalyticLoopVolume) {
  // V = pi R^2 (2 L + 2 pi R_torus), by Pappus for the tori. The inscribed mesh
  // is smaller by O(spacing^2); the error must fall about 4x per halving.
  const double exact = pi * 0.64 * (16.0 + 4 * pi);
  double previous = 0.0;
  for (double sp : {0.5, 0.25}) {
    Loop3DParams p;
    p.spacing_per_h = sp;
    const Loop3D m = build_loop3d(p);
    const double v = m.volume(m.structure.position);
    const double rel = (exact - v) / exact;
    std::printf("loop volume at spacing %.2f h: %.6f, exact %.6f, relative error %.3e\n", sp, v, exact, rel);
    EXPECT_GT(rel, 0.0);  // inscribed
    EXPECT_LT(rel, 2e-3);
    if (previous > 0) EXPECT_NEAR(previous / rel, 4.0, 0.4);
    previous = rel;
    // A closed, consistently oriented surface: the volume does not depend on the origin.
    Points<3> shifted = m.structure.position;
    shifted.colwise() += Eigen::Vector3d(3.0, -7.0, 11.0);
    EXPECT_NEAR(m.volume(shifted), v, 1e-10 * v);
  }
}

TEST(Loop3D, VolumeIsTheSameAtAnyThreadCount) {
  // The quads' terms are made on all threads and summed in quad order on one:
  // the volume's bits do not depend on the thread count.
  const Loop3D m = build_loop3d(Loop3DParams{});
  ASSERT_GE(m.structure.size(), 16384);  // above the size from which the terms are made in parallel
  Points<3> X = m.structure.position;
  for (int k = 0; k < X.cols(); ++k) X(2, k) += 0.01 * std::sin(0.37 * k);
  const int before = omp_get_max_threads();
  omp_set_num_threads(1);
  const double one = m.volume(X);
  for (int threads : {2, 3}) {
    omp_set_num_threads(threads);
    EXPECT_EQ(m.volume(X), one) << threads << " threads";
  }
  omp_set_num_threads(before);
  EXPECT_NEAR(one, m.volume(m.structure.position), 1e-3 * one);  // and it is the loop's volume, moved a little
}
