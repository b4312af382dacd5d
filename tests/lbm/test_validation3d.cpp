// D3Q19 validation with asserted orders of convergence (diffusive scaling:
// tau fixed, u_lb ~ h, steps ~ 1/h^2), for each collision operator.
//  - The Arnold-Beltrami-Childress flow: a fully 3D exact Navier-Stokes
//    solution. It is a Beltrami field (u x curl u = 0), so advection is a
//    pure gradient, balanced by p = -|u|^2/2, and u decays as exp(-nu k^2 t).
//  - Kolmogorov flow along z, driven by F0 sin(2 pi z / Lz): Guo forcing on
//    the third axis.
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

/// Relative L2 velocity error of the ABC flow on an N^3 grid after one e-fold of decay.
double abc_error(CollisionKind kind, int N, double* mass_drift = nullptr) {
  Grid<3> g;
  g.cells = {N, N, N};
  const double tau = 0.8, nu = (tau - 0.5) / 3;
  const double k = 2 * pi / N;
  const double U = 0.03 * 8.0 / N;
  const double A = U, B = 0.8 * U, C = 0.6 * U;
  auto exact = [&](int i, int j, int l, double t, double* u) {
    const double decay = std::exp(-nu * k * k * t);
    u[0] = (A * std::sin(k * l) + C * std::cos(k * j)) * decay;
    u[1] = (B * std::sin(k * i) + A * std::cos(k * l)) * decay;
    u[2] = (C * std::sin(k * j) + B * std::cos(k * i)) * decay;
  };
  ScalarField<3> rho(g);
  VectorField<3> u(g);
  for (int l = 0; l < N; ++l)
    for (int j = 0; j < N; ++j)
      for (int i = 0; i < N; ++i) {
        double v[3];
        exact(i, j, l, 0.0, v);
        const double p = -0.5 * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
        rho.component(0)[g.index(i, j, l)] = 1.0 + 3.0 * p;
        for (int a = 0; a < 3; ++a) u.component(a)[g.index(i, j, l)] = v[a];
      }
  Fluid<D3Q19> fluid(g, {kind, tau, 3.0 / 16});
  fluid.initialize(rho, u);
  const double m0 = fluid.total_mass();
  const long steps = std::lround(1.0 / (nu * k * k));
  for (long n = 0; n < steps; ++n) fluid.step();
  if (mass_drift) *mass_drift = std::abs(fluid.total_mass() - m0) / m0;
  double num = 0, den = 0;
  for (int l = 0; l < N; ++l)
    for (int j = 0; j < N; ++j)
      for (int i = 0; i < N; ++i) {
        double v[3];
        exact(i, j, l, static_cast<double>(steps), v);
        for (int a = 0; a < 3; ++a) {
          const double e = fluid.velocity().component(a)[g.index(i, j, l)] - v[a];
          num += e * e;
          den += v[a] * v[a];
        }
      }
  return std::sqrt(num / den);
}

/// Relative L2 error of the steady Kolmogorov flow u_x(z) on a 4 x 4 x N grid.
double kolmogorov_z_error(CollisionKind kind, int N) {
  Grid<3> g;
  g.cells = {4, 4, N};
  const double tau = 0.8, nu = (tau - 0.5) / 3;
  const double k = 2 * pi / N;
  const double umax = 0.02 * 12.0 / N;
  const double F0 = umax * nu * k * k;
  Fluid<D3Q19> fluid(g, {kind, tau, 3.0 / 16});
  for (int l = 0; l < N; ++l)
    for (int j = 0; j < 4; ++j)
      for (int i = 0; i < 4; ++i) fluid.force().component(0)[g.index(i, j, l)] = F0 * std::sin(k * l);
  const long steps = std::lround(15.0 / (nu * k * k));  // 15 viscous e-folds from rest
  for (long n = 0; n < steps; ++n) fluid.step();
  double num = 0, den = 0;
  for (int l = 0; l < N; ++l) {
    const double exact = umax * std::sin(k * l);
    const double ux = fluid.velocity().component(0)[g.index(2, 1, l)];
    num += (ux - exact) * (ux - exact);
    den += exact * exact;
  }
  return std::sqrt(num / den);
}

double order(double coarse, double fine) { return std::log2(coarse / fine); }
}  // namespace

class Collision3DTest : public ::testing::TestWithParam<CollisionKind> {};

TEST_P(Collision3DTest, BeltramiFlowDecayConvergesAtSecondOrder) {
  double drift = 1.0;
  const double e8 = abc_error(GetParam(), 8), e16 = abc_error(GetParam(), 16),
               e32 = abc_error(GetParam(), 32, &drift);
  std::printf("ABC flow %s: L2 errors %.3e %.3e %.3e at N = 8 16 32, orders %.2f %.2f, mass drift %.1e\n",
              collision_name(GetParam()).c_str(), e8, e16, e32, order(e8, e16), order(e16, e32), drift);
  EXPECT_LT(e8, 0.1);
  EXPECT_GT(order(e8, e16), 1.8) << e8 << " " << e16;
  EXPECT_GT(order(e16, e32), 1.8) << e16 << " " << e32;
  EXPECT_LT(drift, 1e-13);
}

TEST_P(Collision3DTest, KolmogorovFlowAlongZConvergesAtSecondOrder) {
  const double e12 = kolmogorov_z_error(GetParam(), 12), e24 = kolmogorov_z_error(GetParam(), 24),
               e48 = kolmogorov_z_error(GetParam(), 48);
  std::printf("Kolmogorov (z) %s: L2 errors %.3e %.3e %.3e at N = 12 24 48, orders %.2f %.2f\n",
              collision_name(GetParam()).c_str(), e12, e24, e48, order(e12, e24), order(e24, e48));
  EXPECT_LT(e12, 0.05);
  EXPECT_GT(order(e12, e24), 1.8) << e12 << " " << e24;
  EXPECT_GT(order(e24, e48), 1.8) << e24 << " " << e48;
}

INSTANTIATE_TEST_SUITE_P(AllCollisions, Collision3DTest,
                         ::testing::Values(CollisionKind::bgk, CollisionKind::trt, CollisionKind::regularized),
                         [](const auto& info) { return collision_name(info.param); });

TEST(Fluid3D, ThreadCountDoesNotChangeTheBits) {
  Grid<3> g;
  g.cells = {10, 8, 6};
  auto run = [&](int threads) {
    omp_set_num_threads(threads);
    Fluid<D3Q19> fluid(g, {CollisionKind::regularized, 0.51, 3.0 / 16});
    for (int l = 0; l < 6; ++l)
      for (int j = 0; j < 8; ++j)
        for (int i = 0; i < 10; ++i) {
          fluid.force().component(0)[g.index(i, j, l)] = 1e-4 * std::sin(0.3 * i + 0.7 * j);
          fluid.force().component(2)[g.index(i, j, l)] = 1e-4 * std::cos(0.5 * i + 0.9 * l);
        }
    for (int n = 0; n < 100; ++n) fluid.step();
    return std::vector<double>(fluid.velocity().component(2), fluid.velocity().component(2) + g.storage_size());
  };
  const auto one = run(1), two = run(2);
  omp_set_num_threads(2);
  EXPECT_EQ(one, two);
}
