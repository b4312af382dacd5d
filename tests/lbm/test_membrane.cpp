// IB on both fluids: a tensed elliptic membrane relaxes towards the circle of
// the same area. The steps are the couplings vpump_lbm and vpump_spectral use.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <numbers>

#include "apps/coupling.hpp"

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

constexpr double semi_a = 0.25, semi_b = 0.15, mu = 0.01;

/// The ellipse in the unit box, tensed: rest lengths half the initial spacings.
Structure<2> membrane(double h) {
  const int n = static_cast<int>(std::ceil(2 * std::numbers::pi * semi_a / (0.5 * h)));
  Points<2> pts(2, n);
  for (int k = 0; k < n; ++k) {
    const double th = 2 * std::numbers::pi * k / n;
    pts(0, k) = 0.5 + semi_a * std::cos(th);
    pts(1, k) = 0.5 + semi_b * std::sin(th);
  }
  Structure<2> s;
  const double ds = 2 * std::numbers::pi * std::sqrt(0.5 * (semi_a * semi_a + semi_b * semi_b)) / n;
  s.add_fiber("membrane", pts, ds, 0.0, 0.0, true);
  // c_s is chosen so that the peak Mach number of the LBM stays near 0.05.
  for (auto& l : s.links) {
    l.rest *= 0.5;
    l.stiffness = 0.015;
  }
  return s;
}

double radius_spread(const Structure<2>& s) {
  const Eigen::Vector2d c = s.position.rowwise().mean();
  const Eigen::VectorXd r = (s.position.colwise() - c).colwise().norm();
  return (r.maxCoeff() - r.minCoeff()) / std::sqrt(semi_a * semi_b);
}

struct MembraneResult {
  double area_drift = 0, spread_initial = 0, spread_final = 0, max_mach = 0;
  Points<2> at_one_second;  // marker positions at t = 1 s, mid-relaxation
};

Grid<2> unit_box(int cells) {
  Grid<2> g;
  g.cells = {cells, cells};
  g.h = 1.0 / cells;
  return g;
}

/// The LBM at tau = 1 (dt = h^2 / (6 nu)).
MembraneResult relax_lbm(int cells, double t_end) {
  const Grid<2> g = unit_box(cells);
  const lbm::UnitConverter units(g.h, g.h * g.h / (6.0 * mu), mu, 1.0);
  Structure<2> s = membrane(g.h);
  LbmCoupling<lbm::D2Q9> run(s, g, units, {lbm::CollisionKind::regularized, 1.0, 3.0 / 16}, make_kernel("cosine4"), {});
  MembraneResult r;
  r.spread_initial = radius_spread(s);
  const double area0 = polygon_area(s.position);
  const long steps = std::lround(t_end / units.dt()), one = std::lround(1.0 / units.dt());
  for (long n = 1; n <= steps; ++n) {
    run.step();
    if (n % 50 == 0) r.max_mach = std::max(r.max_mach, std::sqrt(3.0) * run.fluid().max_speed());
    if (n == one) r.at_one_second = s.position;
  }
  r.area_drift = std::abs(polygon_area(s.position) - area0) / area0;
  r.spread_final = radius_spread(s);
  return r;
}

/// The spectral MAC fluid at the same dt, with Peskin's staggered IB coupling or the collocated one.
MembraneResult relax_spectral(int cells, double t_end, bool collocated = false) {
  const Grid<2> g = unit_box(cells);
  const double dt = g.h * g.h / (6.0 * mu);
  Structure<2> s = membrane(g.h);
  SpectralCoupling<2> run(s, g, 1.0, mu, dt, make_kernel("cosine4"), {}, collocated);
  MembraneResult r;
  r.spread_initial = radius_spread(s);
  const double area0 = polygon_area(s.position);
  const long steps = std::lround(t_end / dt), one = std::lround(1.0 / dt);
  for (long n = 1; n <= steps; ++n) {
    run.step();
    if (n == one) r.at_one_second = s.position;
  }
  r.area_drift = std::abs(polygon_area(s.position) - area0) / area0;
  r.spread_final = radius_spread(s);
  return r;
}
}  // namespace

TEST(MembraneLBM, EllipseRelaxesToACircleOfTheSameArea) {
  // t_end is about 40 relaxation times mu R / T; both grids resolve the same physics.
  const MembraneResult coarse = relax_lbm(64, 8.0);
  const MembraneResult fine = relax_lbm(128, 8.0);
  for (const auto& r : {coarse, fine}) {
    EXPECT_GT(r.spread_initial, 0.5);
    EXPECT_LT(r.spread_final, 0.01) << "did not relax to a circle";
    EXPECT_LT(r.max_mach, 0.1);
  }
  // Area bound. An IB membrane loses area because the interpolated velocity is
  // only discretely divergence-free on the grid, not on the membrane, and the
  // weakly compressible LBM adds an O(Ma^2) density change; both are O(h) for
  // the cosine kernel (Peskin & Printz 1993). So the bound is 2% on the coarse
  // grid and first-order convergence: refining h by 2 must cut the drift by 40%+.
  EXPECT_LT(coarse.area_drift, 0.02);
  EXPECT_LT(fine.area_drift, 0.6 * coarse.area_drift) << coarse.area_drift << " -> " << fine.area_drift;
  std::printf("LBM area drift: 64^2 %.4g, 128^2 %.4g\n", coarse.area_drift, fine.area_drift);
}

TEST(MembraneSpectral, EllipseRelaxesAndAgreesWithTheLbm) {
  const MembraneResult sp = relax_spectral(64, 8.0);
  EXPECT_GT(sp.spread_initial, 0.5);
  EXPECT_LT(sp.spread_final, 0.01) << "did not relax to a circle";
  // The spectral velocity is exactly divergence-free on the MAC grid, so only
  // the kernel-smoothed leak remains: the same O(h) bound as the LBM's.
  EXPECT_LT(sp.area_drift, 0.02);
  // Agreement with the LBM mid-relaxation (t = 1 s, spread still ~20%). Both
  // solve the same IB equations; they differ by the LBM's O(Ma^2) compressibility
  // and by collocated vs staggered spreading, an O(h) difference of the IB
  // velocity. So the markers must agree to a fraction of a meshwidth.
  const MembraneResult lb = relax_lbm(64, 1.0);
  const double h = 1.0 / 64;
  const double gap = (sp.at_one_second - lb.at_one_second).colwise().norm().maxCoeff();
  std::printf("spectral area drift 64^2 %.4g; max marker gap to the LBM at t = 1 s: %.4g h\n", sp.area_drift, gap / h);
  EXPECT_LT(gap, 0.25 * h);
  // and they did move: the gap is small against the distance travelled.
  const double travelled = (lb.at_one_second - membrane(h).position).colwise().norm().maxCoeff();
  EXPECT_GT(travelled, 2 * h);
}

TEST(MembraneSpectral, CollocatedCouplingMovesTheMarkersAsTheStaggeredOne) {
  // The IB at the nodes, shifted to and from the MAC faces spectrally: the
  // same IB equations at the same order as Peskin's staggered coupling, so
  // the two differ by O(h) in the markers' velocity, and the membrane keeps
  // its area to the same bound.
  const double h = 1.0 / 64;
  const MembraneResult staggered = relax_spectral(64, 1.0), collocated = relax_spectral(64, 1.0, true);
  const double gap = (collocated.at_one_second - staggered.at_one_second).colwise().norm().maxCoeff();
  const double travelled = (staggered.at_one_second - membrane(h).position).colwise().norm().maxCoeff();
  std::printf("collocated against staggered at t = 1 s: max marker gap %.4g h (travelled %.3g h); area drift %.4g "
              "against %.4g\n", gap / h, travelled / h, collocated.area_drift, staggered.area_drift);
  EXPECT_GT(travelled, 2 * h);
  EXPECT_LT(gap, 0.1 * h);
  EXPECT_GT(gap, 1e-6 * h);  // a different coupling, not the same code path
  EXPECT_LT(collocated.area_drift, 0.02);
}

// The coupling's steps that make the moments only where the IB (and
// always_needed()) reads them move the markers exactly as the full steps do:
// the stencils it marks while spreading are the ones the next interpolation
// reads. The fields, completed, are the full steps' too.
TEST(LbmCoupling, StepsWithTheNeededMomentsOnlyGiveTheSameBits) {
  const Grid<2> g = unit_box(64);
  const lbm::UnitConverter units(g.h, g.h * g.h / (6.0 * mu), mu, 1.0);
  Structure<2> a = membrane(g.h), b = membrane(g.h);
  const lbm::CollisionParams params{lbm::CollisionKind::regularized, 1.0, 3.0 / 16};
  LbmCoupling<lbm::D2Q9> full(a, g, units, params, make_kernel("cosine4"), {});
  LbmCoupling<lbm::D2Q9> needed(b, g, units, params, make_kernel("cosine4"), {});
  for (int n = 1; n <= 300; ++n) {
    full.step(true);
    needed.step(n % 7 == 0);  // now and then a full step, as at the runs' checks
  }
  EXPECT_GT((a.position - membrane(g.h).position).cwiseAbs().maxCoeff(), 1e-3 * g.h);  // the markers did move
  EXPECT_EQ(std::memcmp(a.position.data(), b.position.data(), sizeof(double) * a.position.size()), 0);
  for (int d = 0; d < 2; ++d)
    EXPECT_EQ(std::memcmp(full.fluid().velocity().component(d), needed.fluid().velocity().component(d),
                          sizeof(double) * g.storage_size()),
              0);
}
