// Stencil moments: sum w = 1, sum w c = 0, sum w c c = cs2 I, the fourth-order
// isotropy sum w c_a c_b c_c c_d = cs2^2 (d_ab d_cd + d_ac d_bd + d_ad d_bc), and opp.
#include <gtest/gtest.h>

#include <cmath>

#include "lbm/collision.hpp"
#include "lbm/lattice.hpp"

using namespace vpump::lbm;

template <class L>
void check_moments() {
  static_assert(L::opp[L::opp[1]] == 1);
  double w0 = 0.0;
  double w1[3] = {}, w2[3][3] = {}, w3[3][3][3] = {};
  for (int q = 0; q < L::Q; ++q) {
    w0 += L::w[q];
    EXPECT_EQ(L::opp[L::opp[q]], q);
    for (int a = 0; a < 3; ++a) EXPECT_EQ(L::c[L::opp[q]][a], -L::c[q][a]);
    for (int a = 0; a < L::D; ++a) {
      w1[a] += L::w[q] * L::c[q][a];
      for (int b = 0; b < L::D; ++b) {
        w2[a][b] += L::w[q] * L::c[q][a] * L::c[q][b];
        for (int c = 0; c < L::D; ++c) w3[a][b][c] += L::w[q] * L::c[q][a] * L::c[q][b] * L::c[q][c];
      }
    }
  }
  EXPECT_NEAR(w0, 1.0, 1e-15);
  const double cs4 = L::cs2 * L::cs2;
  for (int a = 0; a < L::D; ++a) {
    EXPECT_NEAR(w1[a], 0.0, 1e-15);
    for (int b = 0; b < L::D; ++b) {
      EXPECT_NEAR(w2[a][b], a == b ? L::cs2 : 0.0, 1e-15);
      for (int c = 0; c < L::D; ++c) {
        EXPECT_NEAR(w3[a][b][c], 0.0, 1e-15);
        for (int d = 0; d < L::D; ++d) {
          double w4 = 0.0;
          for (int q = 0; q < L::Q; ++q) w4 += L::w[q] * L::c[q][a] * L::c[q][b] * L::c[q][c] * L::c[q][d];
          const double iso = cs4 * ((a == b) * (c == d) + (a == c) * (b == d) + (a == d) * (b == c));
          EXPECT_NEAR(w4, iso, 1e-15) << a << b << c << d;
        }
      }
    }
  }
}

TEST(Lattice, D2Q9Moments) { check_moments<D2Q9>(); }
TEST(Lattice, D3Q19Moments) { check_moments<D3Q19>(); }

template <class L>
void check_equilibrium_and_source() {
  const std::array<double, 3> u{0.03, -0.02, L::D == 3 ? 0.01 : 0.0};
  const std::array<double, 3> F{1e-3, 2e-3, L::D == 3 ? -1e-3 : 0.0};
  std::array<double, L::Q> feq, S;
  equilibrium<L>(1.1, u, feq);
  guo_source<L>(u, F, S);
  double rho = 0, s0 = 0;
  std::array<double, 3> j{}, s1{};
  for (int q = 0; q < L::Q; ++q) {
    rho += feq[q];
    s0 += S[q];
    for (int a = 0; a < 3; ++a) {
      j[a] += feq[q] * L::c[q][a];
      s1[a] += S[q] * L::c[q][a];
    }
  }
  EXPECT_NEAR(rho, 1.1, 1e-15);
  EXPECT_NEAR(s0, 0.0, 1e-17);
  for (int a = 0; a < L::D; ++a) {
    EXPECT_NEAR(j[a], 1.1 * u[a], 1e-15);
    EXPECT_NEAR(s1[a], F[a], 1e-17);
  }
}

TEST(Lattice, EquilibriumAndGuoSourceMoments) {
  check_equilibrium_and_source<D2Q9>();
  check_equilibrium_and_source<D3Q19>();
}

// The regularised collision keeps BGK's post-collision moments of order 0, 1 and 2.
template <class L>
void check_regularized_matches_bgk_moments() {
  std::array<double, L::Q> f;
  for (int q = 0; q < L::Q; ++q) f[q] = L::w[q] * (1.0 + 0.05 * std::sin(1.7 * q + 0.3));
  NodeMoments m;
  m.rho = 0.0;
  std::array<double, 3> j{};
  for (int q = 0; q < L::Q; ++q) {
    m.rho += f[q];
    for (int a = 0; a < 3; ++a) j[a] += L::c[q][a] * f[q];
  }
  m.F = {2e-3, -1e-3, L::D == 3 ? 5e-4 : 0.0};
  for (int a = 0; a < 3; ++a) m.u[a] = (j[a] + 0.5 * m.F[a]) / m.rho;
  auto bgk = f, reg = f;
  BGK{0.53}.apply<L>(bgk, m);
  Regularized{0.53}.apply<L>(reg, m);
  for (int a = -1; a < L::D; ++a)
    for (int b = -1; b < L::D; ++b) {
      double mb = 0, mr = 0;  // a = -1 means no factor
      for (int q = 0; q < L::Q; ++q) {
        const double w = (a < 0 ? 1 : L::c[q][a]) * (b < 0 ? 1 : L::c[q][b]);
        mb += w * bgk[q];
        mr += w * reg[q];
      }
      EXPECT_NEAR(mb, mr, 1e-15) << a << " " << b;
    }
  double post = 0;
  for (int q = 0; q < L::Q; ++q) post += L::c[q][0] * reg[q];
  EXPECT_NEAR(post, j[0] + m.F[0], 1e-15);  // momentum gains exactly the force
}

TEST(Collision, RegularizedKeepsBgkMomentsUpToSecondOrder) {
  check_regularized_matches_bgk_moments<D2Q9>();
  check_regularized_matches_bgk_moments<D3Q19>();
}
