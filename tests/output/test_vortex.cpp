// Vortex diagnostics against a periodic field with known discrete gradients:
// u = (-sin ky, sin kx, 0). With central differences, d/dx sin kx = s cos kx,
// s = sin(kh)/h, so omega_z = s (cos kx + cos ky). Where cos kx = cos ky = 1 the
// flow is a pure rotation (Q = s^2 > 0, lambda_2 = -s^2 < 0: a vortex core);
// where cos kx = 1, cos ky = -1 it is a pure strain (Q = -s^2, lambda_2 = s^2).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "output/vortex.hpp"

using namespace vpump;

namespace {
constexpr double pi = std::numbers::pi;

template <int D>
VectorField<D> cellular(const Grid<D>& g, double k) {
  VectorField<D> u(g);
  const int nz = D == 3 ? g.cells[2] : 1;
  for (int l = 0; l < nz; ++l)
    for (int j = 0; j < g.cells[1]; ++j)
      for (int i = 0; i < g.cells[0]; ++i) {
        u.component(0)[g.index(i, j, l)] = -std::sin(k * j * g.h);
        u.component(1)[g.index(i, j, l)] = std::sin(k * i * g.h);
      }
  return u;
}
}  // namespace

TEST(Vortex, VorticityQAndLambda2OfACellularFlow3D) {
  Grid<3> g;
  g.cells = {16, 16, 4};
  g.h = 0.1;
  const double k = 2 * pi / 1.6, s = std::sin(k * g.h) / g.h;
  const VortexFields v = vortex_fields(cellular(g, k));
  auto at = [&](int i, int j, int l) { return static_cast<std::size_t>(i + 16 * (j + 16 * l)); };
  double worst = 0.0;
  for (int l = 0; l < 4; ++l)
    for (int j = 0; j < 16; ++j)
      for (int i = 0; i < 16; ++i) {
        const std::size_t o = at(i, j, l);
        const double wz = s * (std::cos(k * i * g.h) + std::cos(k * j * g.h));
        worst = std::max({worst, std::abs(v.vorticity[3 * o + 2] - wz), std::abs(v.vorticity[3 * o]),
                          std::abs(v.vorticity[3 * o + 1]), std::abs(v.vorticity_magnitude[o] - std::abs(wz))});
      }
  EXPECT_LT(worst, 1e-12);
  // The rotation at the origin and the strain at (0, Ly/2).
  EXPECT_NEAR(v.q_criterion[at(0, 0, 1)], s * s, 1e-10);
  EXPECT_NEAR(v.lambda2[at(0, 0, 1)], -s * s, 1e-10);
  EXPECT_NEAR(v.q_criterion[at(0, 8, 2)], -s * s, 1e-10);
  EXPECT_NEAR(v.lambda2[at(0, 8, 2)], s * s, 1e-10);
}

TEST(Vortex, TwoDimensionalFieldHasOnlyOmegaZ) {
  Grid<2> g;
  g.cells = {16, 16};
  g.h = 0.1;
  const double k = 2 * pi / 1.6, s = std::sin(k * g.h) / g.h;
  const VortexFields v = vortex_fields(cellular(g, k));
  EXPECT_TRUE(v.lambda2.empty());
  EXPECT_NEAR(v.vorticity[2], 2 * s, 1e-12);           // (0, 0)
  EXPECT_NEAR(v.vorticity[3 * (8 * 16) + 2], 0.0, 1e-12);  // (0, Ly/2): cos 0 + cos pi
  EXPECT_NEAR(v.q_criterion[0], s * s, 1e-10);
}
