// LBM validation with asserted orders of convergence (diffusive scaling:
// tau fixed, u_lb ~ h, steps ~ 1/h^2), for each collision operator.
//  - Kolmogorov flow driven by F0 sin(2 pi y / Ly): checks Guo forcing.
//  - Taylor-Green vortex decay.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

#include <omp.h>

#include "lbm/fluid.hpp"

using namespace vpump;
using namespace vpump::lbm;

namespace {
constexpr double pi = std::numbers::pi;

/// Relative L2 error of the steady Kolmogorov flow on an N-high grid.
double kolmogorov_error(CollisionKind kind, int N, Precision precision = Precision::double_) {
  Grid<2> g;
  g.cells = {4, N};
  const double tau = 0.8, nu = (tau - 0.5) / 3;
  const double k = 2 * pi / N;
  const double umax = 0.02 * 16.0 / N;  // diffusive scaling
  const double F0 = umax * nu * k * k;
  Fluid<D2Q9> fluid(g, {kind, tau, 3.0 / 16, precision});
  for (int j = 0; j < N; ++j)
    for (int i = 0; i < 4; ++i) fluid.force().component(0)[g.index(i, j)] = F0 * std::sin(k * j);
  const long steps = std::lround(30.0 / (nu * k * k));  // 30 viscous e-folds from rest
  for (long n = 0; n < steps; ++n) fluid.step();
  double num = 0, den = 0;
  for (int j = 0; j < N; ++j) {
    const double exact = umax * std::sin(k * j);
    const double ux = fluid.velocity().component(0)[g.index(1, j)];
    num += (ux - exact) * (ux - exact);
    den += exact * exact;
  }
  return std::sqrt(num / den);
}

/// Relative L2 velocity error of the decaying Taylor-Green vortex at one e-fold of decay.
double taylor_green_error(CollisionKind kind, int N, double* mass_drift = nullptr,
                          Precision precision = Precision::double_) {
  Grid<2> g;
  g.cells = {N, N};
  const double tau = 0.8, nu = (tau - 0.5) / 3;
  const double k = 2 * pi / N;
  const double U = 0.04 * 16.0 / N;
  ScalarField<2> rho(g);
  VectorField<2> u(g);
  auto exact = [&](int i, int j, double t, double& ux, double& uy, double& p) {
    const double decay = std::exp(-2 * nu * k * k * t);
    ux = -U * std::cos(k * i) * std::sin(k * j) * decay;
    uy = U * std::sin(k * i) * std::cos(k * j) * decay;
    p = -0.25 * U * U * (std::cos(2 * k * i) + std::cos(2 * k * j)) * decay * decay;
  };
  for (int j = 0; j < N; ++j)
    for (int i = 0; i < N; ++i) {
      double ux, uy, p;
      exact(i, j, 0.0, ux, uy, p);
      rho.component(0)[g.index(i, j)] = 1.0 + 3.0 * p;
      u.component(0)[g.index(i, j)] = ux;
      u.component(1)[g.index(i, j)] = uy;
    }
  Fluid<D2Q9> fluid(g, {kind, tau, 3.0 / 16, precision});
  fluid.initialize(rho, u);
  const double m0 = fluid.total_mass();
  const long steps = std::lround(1.0 / (2 * nu * k * k));
  for (long n = 0; n < steps; ++n) fluid.step();
  if (mass_drift) *mass_drift = std::abs(fluid.total_mass() - m0) / m0;
  double num = 0, den = 0;
  for (int j = 0; j < N; ++j)
    for (int i = 0; i < N; ++i) {
      double ux, uy, p;
      exact(i, j, static_cast<double>(steps), ux, uy, p);
      const double ex = fluid.velocity().component(0)[g.index(i, j)] - ux;
      const double ey = fluid.velocity().component(1)[g.index(i, j)] - uy;
      num += ex * ex + ey * ey;
      den += ux * ux + uy * uy;
    }
  return std::sqrt(num / den);
}

double order(double coarse, double fine) { return std::log2(coarse / fine); }
}  // namespace

class CollisionTest : public ::testing::TestWithParam<CollisionKind> {};

TEST_P(CollisionTest, KolmogorovFlowConvergesAtSecondOrder) {
  const double e16 = kolmogorov_error(GetParam(), 16), e32 = kolmogorov_error(GetParam(), 32),
               e64 = kolmogorov_error(GetParam(), 64);
  std::printf("Kolmogorov %s: L2 errors %.3e %.3e %.3e at N = 16 32 64, orders %.2f %.2f\n",
              collision_name(GetParam()).c_str(), e16, e32, e64, order(e16, e32), order(e32, e64));
  EXPECT_LT(e16, 0.05);
  EXPECT_GT(order(e16, e32), 1.8) << e16 << " " << e32;
  EXPECT_GT(order(e32, e64), 1.8) << e32 << " " << e64;
}

TEST_P(CollisionTest, TaylorGreenDecayConvergesAtSecondOrder) {
  double drift = 1.0;
  const double e16 = taylor_green_error(GetParam(), 16), e32 = taylor_green_error(GetParam(), 32),
               e64 = taylor_green_error(GetParam(), 64, &drift);
  std::printf("Taylor-Green %s: L2 errors %.3e %.3e %.3e at N = 16 32 64, orders %.2f %.2f, mass drift %.1e\n",
              collision_name(GetParam()).c_str(), e16, e32, e64, order(e16, e32), order(e32, e64), drift);
  EXPECT_LT(e16, 0.05);
  EXPECT_GT(order(e16, e32), 1.8) << e16 << " " << e32;
  EXPECT_GT(order(e32, e64), 1.8) << e32 << " " << e64;
  EXPECT_LT(drift, 1e-13);
}

INSTANTIATE_TEST_SUITE_P(AllCollisions, CollisionTest,
                         ::testing::Values(CollisionKind::bgk, CollisionKind::trt, CollisionKind::regularized),
                         [](const auto& info) { return collision_name(info.param); });

// Single-precision storage of the populations (f_q - w_q in float, the
// arithmetic in double): the same orders of convergence, and errors that
// differ from double storage's by far less than the discretisation error,
// on the finest grid too (where the storage rounding matters most). Storage
// rounds each population to 24 bits of its deviation, so mass is conserved
// to that rounding only, not to double rounding. The decaying Taylor-Green
// vortex agrees with double to 1e-4 of its error. The steady Kolmogorov flow
// agrees less well (2% of its error at N = 64): near its steady state the
// change per step falls below half a float ulp of the populations, so they
// stop at about ulp / (relaxation rate per step), ~1e-7 in u against 5e-3,
// the known stagnation of low-precision storage on slow viscous approaches.
TEST(SinglePrecision, ConvergesAtSecondOrderAndMatchesDouble) {
  for (CollisionKind kind : {CollisionKind::bgk, CollisionKind::regularized}) {
    double drift = 1.0, drift_double = 1.0;
    const double s16 = taylor_green_error(kind, 16, nullptr, Precision::single),
                 s32 = taylor_green_error(kind, 32, nullptr, Precision::single),
                 s64 = taylor_green_error(kind, 64, &drift, Precision::single);
    const double d64 = taylor_green_error(kind, 64, &drift_double);
    const double k32 = kolmogorov_error(kind, 32, Precision::single), k64 = kolmogorov_error(kind, 64, Precision::single);
    const double kd64 = kolmogorov_error(kind, 64);
    std::printf("single %s: Taylor-Green %.4e %.4e %.4e (double %.4e at 64), mass drift %.1e (double %.1e); "
                "Kolmogorov %.4e %.4e (double %.4e at 64)\n",
                collision_name(kind).c_str(), s16, s32, s64, d64, drift, drift_double, k32, k64, kd64);
    EXPECT_GT(order(s16, s32), 1.8) << collision_name(kind);
    EXPECT_GT(order(s32, s64), 1.8) << collision_name(kind);
    EXPECT_GT(order(k32, k64), 1.8) << collision_name(kind);
    EXPECT_LT(std::abs(s64 - d64), 1e-3 * d64) << collision_name(kind);
    EXPECT_LT(std::abs(k64 - kd64), 0.05 * kd64) << collision_name(kind);
    EXPECT_LT(drift, 1e-8) << collision_name(kind);
  }
}

TEST(Fluid, ThreadCountDoesNotChangeTheBits) {
  Grid<2> g;
  g.cells = {24, 20};
  auto run = [&](int threads) {
    omp_set_num_threads(threads);
    Fluid<D2Q9> fluid(g, {CollisionKind::regularized, 0.51, 3.0 / 16});
    for (int j = 0; j < 20; ++j)
      for (int i = 0; i < 24; ++i) {
        fluid.force().component(0)[g.index(i, j)] = 1e-4 * std::sin(0.3 * i + 0.7 * j);
        fluid.force().component(1)[g.index(i, j)] = 1e-4 * std::cos(0.5 * i);
      }
    for (int n = 0; n < 200; ++n) fluid.step();
    return std::vector<double>(fluid.velocity().component(0), fluid.velocity().component(0) + g.storage_size());
  };
  const auto one = run(1), two = run(2);
  omp_set_num_threads(2);
  EXPECT_EQ(one, two);
}
