#pragma once
// Equilibrium, Guo forcing and collision policies, composed per node.
//
// Contract of a collision policy C (all in lattice units, dt = 1):
//  1. `C::apply<L>(f, m)` replaces the Q pre-collision populations f of one
//     node by their post-collision values, given the node's moments m
//     (density, Guo velocity u = (sum f c + F/2) / rho, force density F).
//  2. It conserves mass exactly and momentum up to the force it adds.
//  3. It reads only its own parameters and its arguments, so it may be called
//     from any number of OpenMP threads at once.
#include <array>

#include "lbm/lattice.hpp"

namespace vpump::lbm {

struct NodeMoments {
  double rho = 1.0;
  std::array<double, 3> u{};  // Guo velocity, half force included
  std::array<double, 3> F{};  // body force density
};

/// Second-order Hermite equilibrium.
template <class L>
inline void equilibrium(double rho, const std::array<double, 3>& u, std::array<double, L::Q>& feq) {
  const double usq = u[0] * u[0] + u[1] * u[1] + u[2] * u[2];
  _Pragma("GCC unroll 19") for (int q = 0; q < L::Q; ++q) {
    const double cu = cr<L>[q][0] * u[0] + cr<L>[q][1] * u[1] + cr<L>[q][2] * u[2];
    feq[q] = L::w[q] * rho * (1.0 + 3.0 * cu + 4.5 * cu * cu - 1.5 * usq);
  }
}

/// Guo et al. (2002) source, without its (1 - omega/2) prefactor:
/// S_q = w_q [ (c_q - u) / cs2 + (c_q . u) c_q / cs2^2 ] . F
template <class L>
inline void guo_source(const std::array<double, 3>& u, const std::array<double, 3>& F, std::array<double, L::Q>& S) {
  const double uF = u[0] * F[0] + u[1] * F[1] + u[2] * F[2];
  _Pragma("GCC unroll 19") for (int q = 0; q < L::Q; ++q) {
    const double cu = cr<L>[q][0] * u[0] + cr<L>[q][1] * u[1] + cr<L>[q][2] * u[2];
    const double cF = cr<L>[q][0] * F[0] + cr<L>[q][1] * F[1] + cr<L>[q][2] * F[2];
    S[q] = L::w[q] * (3.0 * (cF - uF) + 9.0 * cu * cF);
  }
}

/// BGK: f <- f - (f - feq) / tau + (1 - 1/(2 tau)) S.
struct BGK {
  double tau = 1.0;
  template <class L>
  void apply(std::array<double, L::Q>& f, const NodeMoments& m) const {
    std::array<double, L::Q> feq, S;
    equilibrium<L>(m.rho, m.u, feq);
    guo_source<L>(m.u, m.F, S);
    const double omega = 1.0 / tau, pref = 1.0 - 0.5 * omega;
    _Pragma("GCC unroll 19") for (int q = 0; q < L::Q; ++q) f[q] += -omega * (f[q] - feq[q]) + pref * S[q];
  }
};

/// Two-relaxation-time: symmetric parts relax with 1/tau, antisymmetric with
/// 1/tau_minus, tau_minus = 1/2 + magic / (tau - 1/2). Guo's source is split the same way.
struct TRT {
  double tau = 1.0;
  double magic = 3.0 / 16.0;
  [[nodiscard]] double tau_minus() const { return 0.5 + magic / (tau - 0.5); }
  template <class L>
  void apply(std::array<double, L::Q>& f, const NodeMoments& m) const {
    std::array<double, L::Q> feq, S, out;
    equilibrium<L>(m.rho, m.u, feq);
    guo_source<L>(m.u, m.F, S);
    const double wp = 1.0 / tau, wm = 1.0 / tau_minus();
    _Pragma("GCC unroll 19") for (int q = 0; q < L::Q; ++q) {
      const int o = L::opp[q];
      const double fp = 0.5 * (f[q] + f[o]), fm = 0.5 * (f[q] - f[o]);
      const double ep = 0.5 * (feq[q] + feq[o]), em = 0.5 * (feq[q] - feq[o]);
      const double sp = 0.5 * (S[q] + S[o]), sm = 0.5 * (S[q] - S[o]);
      out[q] = f[q] - wp * (fp - ep) - wm * (fm - em) + (1.0 - 0.5 * wp) * sp + (1.0 - 0.5 * wm) * sm;
    }
    f = out;
  }
};

/// Regularised BGK (Latt & Chopard 2006) with Guo forcing: the non-equilibrium
/// part is replaced by its projection on the second-order Hermite polynomials,
///   f <- feq + (1 - 1/tau) w_q Q_q : Pi / (2 cs2^2) + S / 2,
/// with Q_q = c_q c_q - cs2 I and the Guo-corrected stress
///   Pi = sum_q c_q c_q (f_q - feq_q) + (u F + F u) / 2.
/// The forcing prefactor is 1/2, not BGK's 1 - 1/(2 tau): the projection drops
/// the first moment of f - feq (which is -F/2), and the corrected Pi already
/// carries part of the force's stress. With 1/2 the post-collision moments of
/// order 0, 1 and 2 equal BGK's exactly (rho, rho u + F/2, and the stress).
struct Regularized {
  double tau = 1.0;
  template <class L>
  void apply(std::array<double, L::Q>& f, const NodeMoments& m) const {
    std::array<double, L::Q> feq, S;
    equilibrium<L>(m.rho, m.u, feq);
    guo_source<L>(m.u, m.F, S);
    double pi[3][3] = {};
    _Pragma("GCC unroll 19") for (int q = 0; q < L::Q; ++q) {
      const double neq = f[q] - feq[q];
      for (int a = 0; a < L::D; ++a)
        for (int b = a; b < L::D; ++b) pi[a][b] += cr<L>[q][a] * cr<L>[q][b] * neq;
    }
    for (int a = 0; a < L::D; ++a)
      for (int b = a; b < L::D; ++b) pi[a][b] += 0.5 * (m.u[a] * m.F[b] + m.F[a] * m.u[b]);
    const double keep = 1.0 - 1.0 / tau, pref = 0.5;
    _Pragma("GCC unroll 19") for (int q = 0; q < L::Q; ++q) {
      double qpi = 0.0;  // Q_q : Pi, using the symmetry of Pi
      for (int a = 0; a < L::D; ++a) {
        qpi += (cr<L>[q][a] * cr<L>[q][a] - L::cs2) * pi[a][a];
        for (int b = a + 1; b < L::D; ++b) qpi += 2.0 * cr<L>[q][a] * cr<L>[q][b] * pi[a][b];
      }
      f[q] = feq[q] + keep * L::w[q] * 4.5 * qpi + pref * S[q];
    }
  }
};

}  // namespace vpump::lbm
