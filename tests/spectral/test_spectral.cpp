// The spectral MAC fluid: decay at the discrete operator's rate, and a velocity
// that is discretely divergence-free to rounding after every step.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <vector>

#include <omp.h>

#include "spectral/fluid.hpp"

using namespace vpump;

namespace {
constexpr double pi = std::numbers::pi;

double l2(const VectorField<2>& u) {
  double s = 0.0;
  for (int a = 0; a < 2; ++a)
    for (std::size_t i = 0; i < u.grid().size(); ++i) s += u.component(a)[i] * u.component(a)[i];
  return std::sqrt(s);
}

Grid<2> box(int nx, int ny, double h) {
  Grid<2> g;
  g.cells = {nx, ny};
  g.h = h;
  return g;
}
}  // namespace

TEST(SpectralFluid, TaylorGreenDecaysAtTheDiscreteOperatorsRate) {
  // A mode with wavenumbers (1, 2): in the linear limit the midpoint scheme is
  // Crank-Nicolson on the MAC Laplacian, so the amplitude ratio per step is
  // g = (1 + a lam) / (1 - a lam), a = nu dt / 2, lam the 5-point symbol.
  const Grid<2> g = box(32, 16, 0.1);
  const double nu = 0.05, dt = 0.01, U = 1e-9;  // U tiny: advection is ~1e-9 of the decay
  spectral::Fluid<2> fluid(g, 1.0, nu, dt);
  VectorField<2> u(g), zero(g);
  const double kx = 2 * pi / (32 * 0.1), ky = 2 * 2 * pi / (16 * 0.1);
  for (int j = 0; j < 16; ++j)
    for (int i = 0; i < 32; ++i) {
      // Stream function psi = sin(kx x) sin(ky y) at the nodes; MAC curl gives u exactly divergence-free.
      auto psi = [&](int ii, int jj) { return U * std::sin(kx * ii * g.h) * std::sin(ky * jj * g.h); };
      // u_x at (i h, (j + 1/2) h) = (psi(i, j+1) - psi(i, j)) / h;  u_y at ((i + 1/2) h, j h) = -(psi(i+1, j) - psi(i, j)) / h.
      u.component(0)[g.index(i, j)] = (psi(i, j + 1) - psi(i, j)) / g.h;
      u.component(1)[g.index(i, j)] = -(psi(i + 1, j) - psi(i, j)) / g.h;
    }
  fluid.set_velocity(u);
  const double e0 = l2(fluid.velocity());
  const double lam = fluid.laplacian_symbol({1, 2});
  const double a = 0.5 * nu * dt;
  const double gain = (1 + a * lam) / (1 - a * lam);
  const int steps = 200;
  for (int n = 0; n < steps; ++n) {
    fluid.half_step(zero);
    fluid.full_step(zero);
  }
  const double ratio = l2(fluid.velocity()) / e0;
  EXPECT_NEAR(ratio / std::pow(gain, steps), 1.0, 1e-8) << "ratio " << ratio;
  // And the continuous rate exp(-nu |k|^2 t) differs by the operator's O(h^2) error only.
  EXPECT_NEAR(ratio, std::exp(-nu * (kx * kx + ky * ky) * steps * dt), 0.02);
  EXPECT_GT(std::abs(ratio - std::exp(-nu * (kx * kx + ky * ky) * steps * dt)), 1e-6);  // not the continuous rate
}

TEST(SpectralFluid, HalfCellShiftIsExactBelowTheNyquistWavenumber) {
  // Node fields made of modes below the Nyquist wavenumber, moved to the MAC
  // positions: component a to (i h, (j + 1/2) h) for a = x, ((i + 1/2) h, j h)
  // for a = y, the same functions sampled there, to rounding; and back to the
  // nodes. A Nyquist mode along the shifted direction has no real half-cell
  // shift: it is dropped.
  const int nx = 32, ny = 16;
  const Grid<2> g = box(nx, ny, 0.1);
  spectral::Fluid<2> fluid(g, 1.0, 0.01, 0.001);
  const double Lx = nx * g.h, Ly = ny * g.h;
  auto smooth = [&](int a, double x, double y) {
    return a == 0 ? std::cos(2 * pi * (3 * x / Lx + 2 * y / Ly) + 0.3) + 0.5 * std::sin(2 * pi * 7 * y / Ly)
                  : std::sin(2 * pi * (x / Lx - 5 * y / Ly)) + 0.25 * std::cos(2 * pi * 15 * x / Lx + 1.0);
  };
  VectorField<2> nodes(g), faces(g), back(g);
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i)
      for (int a = 0; a < 2; ++a) {
        // plus a Nyquist mode along the direction component a is shifted in
        const double nyquist = a == 0 ? std::cos(pi * j) : std::cos(pi * i);
        nodes.component(a)[g.index(i, j)] = smooth(a, i * g.h, j * g.h) + nyquist;
      }
  fluid.shift_half_cell(nodes, faces, true);
  double err = 0.0, round_trip = 0.0;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      err = std::max(err, std::abs(faces.component(0)[g.index(i, j)] - smooth(0, i * g.h, (j + 0.5) * g.h)));
      err = std::max(err, std::abs(faces.component(1)[g.index(i, j)] - smooth(1, (i + 0.5) * g.h, j * g.h)));
    }
  fluid.shift_half_cell(faces, back, false);
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i)
      for (int a = 0; a < 2; ++a)
        round_trip = std::max(round_trip, std::abs(back.component(a)[g.index(i, j)] - smooth(a, i * g.h, j * g.h)));
  std::printf("half-cell shift: max error %.3g at the faces, %.3g back at the nodes\n", err, round_trip);
  EXPECT_LT(err, 1e-12);
  EXPECT_LT(round_trip, 1e-12);
}

TEST(SpectralFluid, VelocityIsDivergenceFreeAfterEveryStep) {
  const Grid<2> g = box(48, 24, 0.05);
  spectral::Fluid<2> fluid(g, 1.0, 0.01, 0.002);
  VectorField<2> u(g), f(g);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  for (int a = 0; a < 2; ++a)
    for (std::size_t i = 0; i < g.size(); ++i) {
      u.component(a)[i] = 5.0 * uni(rng);  // rough, strongly nonlinear
      f.component(a)[i] = 100.0 * uni(rng);
    }
  fluid.set_velocity(u);
  const double scale = fluid.max_speed() / g.h;
  EXPECT_LT(fluid.max_divergence(), 1e-12 * scale);
  for (int n = 0; n < 20; ++n) {
    fluid.half_step(f);
    fluid.full_step(f);
    ASSERT_LT(fluid.max_divergence(), 1e-12 * scale) << "step " << n;
  }
  EXPECT_GT(fluid.max_speed(), 0.0);
}

TEST(SpectralFluid, PressureBalancesAGradientForce) {
  // A force f = -grad phi (a pure gradient on the MAC grid) is balanced by the
  // pressure p = -phi + const and leaves the fluid at rest.
  const Grid<2> g = box(32, 32, 0.1);
  spectral::Fluid<2> fluid(g, 1.0, 0.01, 0.01);
  ScalarField<2> phi(g);
  for (int j = 0; j < 32; ++j)
    for (int i = 0; i < 32; ++i)
      phi.component(0)[g.index(i, j)] = std::cos(2 * pi * (i + 0.5) / 32) * std::sin(4 * pi * (j + 0.5) / 32);
  VectorField<2> f(g);
  for (int j = 0; j < 32; ++j)
    for (int i = 0; i < 32; ++i) {
      const double c = phi.component(0)[g.index(i, j)];
      f.component(0)[g.index(i, j)] = -(c - phi.component(0)[g.index(g.wrap(i - 1, 0), j)]) / g.h;
      f.component(1)[g.index(i, j)] = -(c - phi.component(0)[g.index(i, g.wrap(j - 1, 1))]) / g.h;
    }
  fluid.half_step(f);
  fluid.full_step(f);
  EXPECT_LT(fluid.max_speed(), 1e-12);
  const double* p = fluid.pressure().component(0);
  double worst = 0.0;
  for (std::size_t i = 0; i < g.size(); ++i) worst = std::max(worst, std::abs(p[i] + phi.component(0)[i]));
  EXPECT_LT(worst, 1e-10);
}

namespace {
/// The ABC (Beltrami) flow sampled on the 3D MAC faces. Each component varies
/// only across its own face normal, so it is discretely divergence-free, and
/// every term is a unit-wavenumber mode: one eigenvalue of the discrete Laplacian.
VectorField<3> abc_flow(const Grid<3>& g, double U) {
  VectorField<3> u(g);
  const double k = 2 * pi / (g.cells[0] * g.h);
  const double A = U, B = 0.8 * U, C = 0.6 * U;
  for (int l = 0; l < g.cells[2]; ++l)
    for (int j = 0; j < g.cells[1]; ++j)
      for (int i = 0; i < g.cells[0]; ++i) {
        // u_a lives at the node shifted by -h/2 along a: u_x at ((i - 1/2) h, j h, l h), and so on.
        const double x = i * g.h, y = j * g.h, z = l * g.h;
        u.component(0)[g.index(i, j, l)] = A * std::sin(k * z) + C * std::cos(k * y);
        u.component(1)[g.index(i, j, l)] = B * std::sin(k * x) + A * std::cos(k * z);
        u.component(2)[g.index(i, j, l)] = C * std::sin(k * y) + B * std::cos(k * x);
      }
  return u;
}

double l2(const VectorField<3>& u) {
  double s = 0.0;
  for (int a = 0; a < 3; ++a)
    for (std::size_t i = 0; i < u.grid().size(); ++i) s += u.component(a)[i] * u.component(a)[i];
  return std::sqrt(s);
}
}  // namespace

TEST(SpectralFluid3D, HalfCellShiftIsExactBelowTheNyquistWavenumber) {
  // As in 2D: component a moved by half a cell along the two other directions.
  Grid<3> g;
  g.cells = {8, 12, 16};
  g.h = 0.2;
  spectral::Fluid<3> fluid(g, 1.0, 0.01, 0.001);
  const std::array<double, 3> L{8 * g.h, 12 * g.h, 16 * g.h};
  auto f = [&](int a, const std::array<double, 3>& x) {
    const double phase = 2 * pi * ((a + 1) * x[0] / L[0] + (3 - a) * x[1] / L[1] + (a + 5) * x[2] / L[2]);
    return std::cos(phase + 0.2 * a) + 0.5 * std::sin(2 * pi * 7 * x[2] / L[2]);
  };
  VectorField<3> nodes(g), faces(g);
  for (int k = 0; k < 16; ++k)
    for (int j = 0; j < 12; ++j)
      for (int i = 0; i < 8; ++i)
        for (int a = 0; a < 3; ++a) nodes.component(a)[g.index(i, j, k)] = f(a, {i * g.h, j * g.h, k * g.h});
  fluid.shift_half_cell(nodes, faces, true);
  double err = 0.0;
  for (int k = 0; k < 16; ++k)
    for (int j = 0; j < 12; ++j)
      for (int i = 0; i < 8; ++i)
        for (int a = 0; a < 3; ++a) {
          std::array<double, 3> x{(i + 0.5) * g.h, (j + 0.5) * g.h, (k + 0.5) * g.h};
          x[a] -= 0.5 * g.h;
          err = std::max(err, std::abs(faces.component(a)[g.index(i, j, k)] - f(a, x)));
        }
  EXPECT_LT(err, 1e-12);
}

TEST(SpectralFluid3D, BeltramiModeDecaysAtTheDiscreteOperatorsRate) {
  Grid<3> g;
  g.cells = {16, 16, 16};
  g.h = 0.1;
  const double nu = 0.05, dt = 0.01;
  spectral::Fluid<3> fluid(g, 1.0, nu, dt);
  fluid.set_velocity(abc_flow(g, 1e-9));  // linear limit
  const double e0 = l2(fluid.velocity());
  const double lam = fluid.laplacian_symbol({1, 0, 0});
  const double a = 0.5 * nu * dt, gain = (1 + a * lam) / (1 - a * lam);
  VectorField<3> zero(g);
  const int steps = 100;
  for (int n = 0; n < steps; ++n) {
    fluid.half_step(zero);
    fluid.full_step(zero);
  }
  EXPECT_NEAR(l2(fluid.velocity()) / e0 / std::pow(gain, steps), 1.0, 1e-8);
}

TEST(SpectralFluid3D, NonlinearBeltramiFlowConvergesAtSecondOrder) {
  // At U = 1 (cell Reynolds number U h / nu up to 2) the advection is strong, but
  // for the exact Beltrami flow it is a pure gradient that the projection removes.
  // The discrete field must follow the decaying initial field, with an error that
  // falls at second order in h (dt ~ h), and stay divergence-free.
  std::vector<double> errors;
  for (int N : {8, 16, 32}) {
    Grid<3> g;
    g.cells = {N, N, N};
    g.h = 1.6 / N;
    const double nu = 0.05, dt = 0.2 * g.h, t_end = 0.8;
    spectral::Fluid<3> fluid(g, 1.0, nu, dt);
    const VectorField<3> u0 = abc_flow(g, 1.0);
    fluid.set_velocity(u0);
    VectorField<3> zero(g);
    const int steps = static_cast<int>(std::lround(t_end / dt));
    for (int n = 0; n < steps; ++n) {
      fluid.half_step(zero);
      fluid.full_step(zero);
    }
    const double k = 2 * pi / 1.6, decay = std::exp(-nu * k * k * steps * dt);
    double num = 0.0, den = 0.0;
    for (int a = 0; a < 3; ++a)
      for (std::size_t i = 0; i < g.size(); ++i) {
        const double e = fluid.velocity().component(a)[i] - decay * u0.component(a)[i];
        num += e * e;
        den += decay * decay * u0.component(a)[i] * u0.component(a)[i];
      }
    errors.push_back(std::sqrt(num / den));
    EXPECT_LT(fluid.max_divergence(), 1e-11 * fluid.max_speed() / g.h);
  }
  std::printf("Beltrami flow: relative L2 errors %.3e %.3e %.3e at N = 8 16 32, orders %.2f %.2f\n", errors[0],
              errors[1], errors[2], std::log2(errors[0] / errors[1]), std::log2(errors[1] / errors[2]));
  EXPECT_LT(errors[0], 0.1);
  EXPECT_GT(std::log2(errors[0] / errors[1]), 1.7);
  EXPECT_GT(std::log2(errors[1] / errors[2]), 1.7);
}

TEST(SpectralFluid3D, VelocityIsDivergenceFreeAfterEveryStep) {
  Grid<3> g;
  g.cells = {12, 16, 10};
  g.h = 0.05;
  spectral::Fluid<3> fluid(g, 1.0, 0.01, 0.002);
  VectorField<3> u(g), f(g);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  for (int a = 0; a < 3; ++a)
    for (std::size_t i = 0; i < g.size(); ++i) {
      u.component(a)[i] = 5.0 * uni(rng);
      f.component(a)[i] = 100.0 * uni(rng);
    }
  fluid.set_velocity(u);
  const double scale = fluid.max_speed() / g.h;
  for (int n = 0; n < 10; ++n) {
    fluid.half_step(f);
    fluid.full_step(f);
    ASSERT_LT(fluid.max_divergence(), 1e-12 * scale) << "step " << n;
  }
}

namespace {
/// Fast advection against the per-access reference on a random field; returns the largest difference
/// relative to the largest |N|.
template <int D>
double advection_mismatch(const std::array<int, D>& cells, unsigned seed) {
  Grid<D> g;
  for (int d = 0; d < D; ++d) g.cells[d] = cells[d];
  g.h = 0.1;
  spectral::Fluid<D> fluid(g, 1.0, 0.01, 1e-3);
  VectorField<D> u(g), fast(g), ref(g);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  for (int a = 0; a < D; ++a)
    for (std::size_t i = 0; i < g.size(); ++i) u.component(a)[i] = uni(rng);
  fluid.advection(u, fast);
  fluid.advection_reference(u, ref);
  double diff = 0.0, scale = 0.0;
  for (int a = 0; a < D; ++a)
    for (std::size_t i = 0; i < g.size(); ++i) {
      diff = std::max(diff, std::abs(fast.component(a)[i] - ref.component(a)[i]));
      scale = std::max(scale, std::abs(ref.component(a)[i]));
    }
  EXPECT_GT(scale, 1.0);  // the field is not trivial
  return diff / scale;
}
}  // namespace

TEST(SpectralFluid, FastAdvectionMatchesTheReference) {
  // Same terms in the same order; FMA contraction may differ between the two
  // loops, so the bound is a few ulps, not zero. Odd shapes catch the wraps:
  // rows of 2 (no interior), and a row length that is no multiple of a vector;
  // rows of whole 8-node blocks go by blocks (16, 24: the ends rotated in).
  for (const auto& cells :
       {std::array<int, 2>{16, 8}, std::array<int, 2>{24, 4}, std::array<int, 2>{2, 6}, std::array<int, 2>{22, 4}})
    EXPECT_LT(advection_mismatch<2>(cells, 7), 1e-14) << cells[0] << "x" << cells[1];
}

TEST(SpectralFluid3D, FastAdvectionMatchesTheReference) {
  for (const auto& cells : {std::array<int, 3>{8, 6, 4}, std::array<int, 3>{24, 4, 6}, std::array<int, 3>{2, 4, 6},
                            std::array<int, 3>{14, 4, 2}})
    EXPECT_LT(advection_mismatch<3>(cells, 11), 1e-14) << cells[0] << "x" << cells[1] << "x" << cells[2];
}

namespace {
/// Velocity after a few full steps of a rough, forced flow, on `threads` threads.
template <int D>
std::vector<double> stepped_velocity(const std::array<int, D>& cells, int threads) {
  Grid<D> g;
  g.cells = cells;
  g.h = 0.1;
  spectral::Fluid<D> fluid(g, 1.0, 0.05, 1e-3);
  VectorField<D> u(g), f(g);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  for (int a = 0; a < D; ++a)
    for (std::size_t i = 0; i < g.size(); ++i) {
      u.component(a)[i] = 2.0 * uni(rng);
      f.component(a)[i] = 50.0 * uni(rng);
    }
  const int before = omp_get_max_threads();
  omp_set_num_threads(threads);
  fluid.set_velocity(u);
  for (int s = 0; s < 4; ++s) {
    fluid.half_step(f);
    fluid.full_step(f);
  }
  omp_set_num_threads(before);
  const VectorField<D>& v = fluid.velocity();
  std::vector<double> out(v.component(0), v.component(0) + D * g.size());
  return out;
}
}  // namespace

TEST(SpectralFluid, StepGivesTheSameBitsOnBothThreadingPaths) {
  // A stage runs whole components per thread when the thread count divides D
  // (1 and 2 threads here), and every pass parallel over nodes otherwise (3
  // threads): the same arithmetic node by node, so the same bits.
  const std::array<int, 2> cells{24, 10};
  const auto one = stepped_velocity<2>(cells, 1);
  EXPECT_EQ(one, stepped_velocity<2>(cells, 2));
  EXPECT_EQ(one, stepped_velocity<2>(cells, 3));
  EXPECT_GT(*std::max_element(one.begin(), one.end()), 0.5);  // the flow is not trivial
}

TEST(SpectralFluid3D, StepGivesTheSameBitsOnBothThreadingPaths) {
  const std::array<int, 3> cells{10, 6, 8};
  const auto one = stepped_velocity<3>(cells, 1);  // by component
  EXPECT_EQ(one, stepped_velocity<3>(cells, 2));   // by node
  EXPECT_EQ(one, stepped_velocity<3>(cells, 3));   // by component, one each
  EXPECT_GT(*std::max_element(one.begin(), one.end()), 0.5);
}

TEST(SpectralFluid3D, TransformsOnFftwThreadsGiveTheSameBits) {
  // Three components on two threads: each transform on FFTW's threads, kept
  // only if they round as the serial plans do. On a grid of the loop3d
  // model's shape, the step is bitwise the one-thread step, and the threaded
  // plans are the ones used.
  const std::array<int, 3> cells{32, 64, 32};
  const auto one = stepped_velocity<3>(cells, 1);
  EXPECT_EQ(one, stepped_velocity<3>(cells, 2));
  EXPECT_GT(*std::max_element(one.begin(), one.end()), 0.5);
  Grid<3> g;
  g.cells = cells;
  g.h = 0.1;
  spectral::Fluid<3> fluid(g, 1.0, 0.05, 1e-3);
  const int before = omp_get_max_threads();
  omp_set_num_threads(1);
  EXPECT_FALSE(fluid.threaded_plans());  // one thread divides 3: one component at a time
  omp_set_num_threads(2);
  EXPECT_TRUE(fluid.threaded_plans());
  omp_set_num_threads(3);
  EXPECT_FALSE(fluid.threaded_plans());  // three threads: one component each
  omp_set_num_threads(before);
}
