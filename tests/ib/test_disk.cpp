// The loop3d flux disk (ib/section.hpp): exact for linear fields and for
// Poiseuille flow, convergent for a smooth non-polynomial profile, on node and
// on staggered (MAC) layouts.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <omp.h>

#include "ib/section.hpp"

using namespace vpump;

namespace {
constexpr double pi = std::numbers::pi;

/// Fills a field with f(x) at its nodes ((i, j, k) + offset) h.
template <class F>
ScalarField<3> sample(const Grid<3>& g, F f, const std::array<double, 3>& offset = {0, 0, 0}) {
  ScalarField<3> out(g);
  for (int k = 0; k < g.cells[2]; ++k)
    for (int j = 0; j < g.cells[1]; ++j)
      for (int i = 0; i < g.cells[0]; ++i)
        out.component(0)[g.index(i, j, k)] =
            f(Eigen::Vector3d((i + offset[0]) * g.h, (j + offset[1]) * g.h, (k + offset[2]) * g.h));
  return out;
}
}  // namespace

TEST(Disk, LinearFieldsAreExact) {
  const Loop3D m = build_loop3d(Loop3DParams{});
  // u_y = 3 + 2 (x - 2) - (z - 6): its mean over the centred disk is 3.
  auto u = sample(m.grid, [](const Eigen::Vector3d& x) { return 3.0 + 2.0 * (x.x() - 2.0) - (x.z() - 6.0); });
  auto p = sample(m.grid, [](const Eigen::Vector3d& x) { return 7.0 + x.y(); });
  const DiskSample s = measure_disk(m, m.structure.position, m.grid, u.component(0), p.component(0));
  EXPECT_NEAR(s.radius, 0.8, 1e-12);
  EXPECT_NEAR(s.flux, 3.0 * pi * 0.64, 1e-11);
  EXPECT_NEAR(s.pressure, 7.0 + 8.0, 1e-11);
  EXPECT_NEAR(m.section.y, 8.0, 1e-12);
}

TEST(Disk, PoiseuilleFluxIsExact) {
  // u_y = U (1 - r^2 / R^2) about the rigid tube's axis (x, z) = (2, 6): Q = pi U R^2 / 2.
  const double U = 5.0, R = 0.8, exact = pi * U * R * R / 2;
  const Loop3D m = build_loop3d(Loop3DParams{});
  auto field = [&](const Eigen::Vector3d& x) {
    return U * (1.0 - ((x.x() - 2.0) * (x.x() - 2.0) + (x.z() - 6.0) * (x.z() - 6.0)) / (R * R));
  };
  auto p = sample(m.grid, [](const Eigen::Vector3d&) { return 0.0; });
  auto u = sample(m.grid, field);
  EXPECT_NEAR(measure_disk(m, m.structure.position, m.grid, u.component(0), p.component(0)).flux, exact, 1e-10 * exact);
  auto mac = sample(m.grid, field, {0.5, 0.0, 0.5});  // the MAC u_y at ((i + 1/2) h, j h, (k + 1/2) h)
  EXPECT_NEAR(measure_disk(m, m.structure.position, m.grid, mac.component(0), p.component(0), DiskLayout{{0.5, 0.0, 0.5}})
                  .flux,
              exact, 1e-10 * exact);
}

TEST(Disk, SmoothProfileConverges) {
  // u_y = U cos(pi r / (2 R)): Q = 2 pi U int_0^R cos(pi r / 2R) r dr = 8 U R^2 (pi/2 - 1) / pi.
  const double U = 5.0, R = 0.8, exact = 8.0 * U * R * R * (pi / 2 - 1) / pi;
  auto field = [&](const Eigen::Vector3d& x) {
    return U * std::cos(pi * std::hypot(x.x() - 2.0, x.z() - 6.0) / (2 * R));
  };
  double previous = 0.0;
  for (int scale : {1, 2}) {
    Loop3DParams params;
    params.cells = {32 * scale, 128 * scale, 64 * scale};
    const Loop3D m = build_loop3d(params);
    auto u = sample(m.grid, field);
    auto p = sample(m.grid, [](const Eigen::Vector3d&) { return 0.0; });
    const double err =
        std::abs(measure_disk(m, m.structure.position, m.grid, u.component(0), p.component(0)).flux - exact) / exact;
    std::printf("smooth profile disk flux, h = %.5f: relative error %.3e\n", m.grid.h, err);
    EXPECT_LT(err, 2e-3);
    if (previous > 0) EXPECT_GT(std::log2(previous / err), 1.8) << previous << " " << err;
    previous = err;
  }
}

TEST(Disk, SamplesAreTheSameAtAnyThreadCount) {
  // The disk's samples are taken on all threads and summed in sample order on
  // one: the flux and the pressure do not depend on the thread count.
  const Loop3D m = build_loop3d(Loop3DParams{});
  auto u = sample(m.grid,
                  [](const Eigen::Vector3d& x) { return std::sin(3.0 * x.x()) * std::cos(2.0 * x.z()) + x.y(); });
  auto p = sample(m.grid, [](const Eigen::Vector3d& x) { return std::cos(x.x() + x.y() * x.z()); });
  const int before = omp_get_max_threads();
  omp_set_num_threads(1);
  const DiskSample one = measure_disk(m, m.structure.position, m.grid, u.component(0), p.component(0));
  for (int threads : {2, 3}) {
    omp_set_num_threads(threads);
    const DiskSample s = measure_disk(m, m.structure.position, m.grid, u.component(0), p.component(0));
    EXPECT_EQ(s.flux, one.flux) << threads << " threads";
    EXPECT_EQ(s.pressure, one.pressure) << threads << " threads";
  }
  omp_set_num_threads(before);
  EXPECT_NE(one.flux, 0.0);
}
