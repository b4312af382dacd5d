// IB-LBM: a tensed elliptic membrane relaxes towards the circle of the same area.
// The step is the one vpump_lbm uses: interpolate, move, forces, spread, LBM.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

#include "ib/forces.hpp"
#include "ib/interaction.hpp"
#include "lbm/fluid.hpp"
#include "lbm/units.hpp"

using namespace vpump;

namespace {
double polygon_area(const Points<2>& X) {
  double a = 0.0;
  const int n = static_cast<int>(X.cols());
  for (int k = 0; k < n; ++k) {
    const int l = (k + 1) % n;
    a += X(0, k) * X(1, l) - X(0, l) * X(1, k);
  }
  return 0.5 * a;
}

struct MembraneResult {
  double area_drift, radius_spread_initial, radius_spread_final, max_mach;
};

MembraneResult relax(int cells, double t_end) {
  // Physical set-up: unit box, rho = 1, mu = 0.01, ellipse 0.25 x 0.15 at the centre.
  Grid<2> g;
  g.cells = {cells, cells};
  g.h = 1.0 / cells;
  const double nu = 0.01, dt = (1.0 / 6.0) * g.h * g.h / nu;  // tau = 1
  const lbm::UnitConverter units(g.h, dt, nu, 1.0);
  lbm::Fluid<lbm::D2Q9> fluid(g, {lbm::CollisionKind::regularized, units.tau(), 3.0 / 16});
  const DeltaKernel kernel = make_kernel("cosine4");

  const double a = 0.25, b = 0.15;
  const int n = static_cast<int>(std::ceil(2 * std::numbers::pi * a / (0.5 * g.h)));
  Points<2> pts(2, n);
  for (int k = 0; k < n; ++k) {
    const double th = 2 * std::numbers::pi * k / n;
    pts(0, k) = 0.5 + a * std::cos(th);
    pts(1, k) = 0.5 + b * std::sin(th);
  }
  Structure<2> s;
  const double ds = 2 * std::numbers::pi * std::sqrt(0.5 * (a * a + b * b)) / n;
  s.add_fiber("membrane", pts, ds, 0.0, 0.0, true);
  // Tension: each link's rest length is half its initial length, c_s chosen so
  // that the peak Mach number stays near 0.05.
  for (auto& l : s.links) {
    l.rest *= 0.5;
    l.stiffness = 0.015;
  }

  auto radius_spread = [&] {
    const Eigen::Vector2d c = s.position.rowwise().mean();
    const Eigen::VectorXd r = (s.position.colwise() - c).colwise().norm();
    return (r.maxCoeff() - r.minCoeff()) / std::sqrt(a * b);
  };
  MembraneResult res{0, radius_spread(), 0, 0};
  const double area0 = polygon_area(s.position);
  Points<2> U, F;
  const long steps = std::lround(t_end / dt);
  for (long step = 0; step < steps; ++step) {
    interpolate(kernel, fluid.velocity(), s.position, U);
    s.position += dt * units.velocity_to_physical(1.0) * U;
    compute_forces(s, F);
    fluid.force().fill(0.0);
    F *= units.force_density_to_lattice(1.0);
    spread(kernel, s.position, F, s.measure, fluid.force());
    fluid.step();
    if (step % 50 == 0) res.max_mach = std::max(res.max_mach, std::sqrt(3.0) * fluid.max_speed());
  }
  res.area_drift = std::abs(polygon_area(s.position) - area0) / area0;
  res.radius_spread_final = radius_spread();
  return res;
}
}  // namespace

TEST(MembraneLBM, EllipseRelaxesToACircleOfTheSameArea) {
  // t_end is about 40 relaxation times mu R / T; both grids resolve the same physics.
  const MembraneResult coarse = relax(64, 8.0);
  const MembraneResult fine = relax(128, 8.0);
  for (const auto& r : {coarse, fine}) {
    EXPECT_GT(r.radius_spread_initial, 0.5);
    EXPECT_LT(r.radius_spread_final, 0.01) << "did not relax to a circle";
    EXPECT_LT(r.max_mach, 0.1);
  }
  // Area bound. An IB membrane loses area because the interpolated velocity is
  // only discretely divergence-free on the grid, not on the membrane, and the
  // weakly compressible LBM adds an O(Ma^2) density change; both are O(h) for
  // the cosine kernel (Peskin & Printz 1993). So the bound is 2% on the coarse
  // grid and first-order convergence: refining h by 2 must cut the drift by 40%+.
  EXPECT_LT(coarse.area_drift, 0.02);
  EXPECT_LT(fine.area_drift, 0.6 * coarse.area_drift) << coarse.area_drift << " -> " << fine.area_drift;
  RecordProperty("area_drift_64", std::to_string(coarse.area_drift));
  RecordProperty("area_drift_128", std::to_string(fine.area_drift));
  std::printf("area drift: 64^2 %.4g, 128^2 %.4g\n", coarse.area_drift, fine.area_drift);
}
