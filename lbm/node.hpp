#pragma once
// The fast per-node LBM kernels: the collision policies of collision.hpp,
// written once for a value type T that is either one double or a GCC vector
// of W doubles (several nodes at once), with every lattice sum unrolled
// at compile time.
//
// Why they exist beside collision.hpp. The reference policies loop over the
// velocities with run-time products c_qa * f_q. Most of those factors are 0,
// and IEEE arithmetic does not let the compiler drop x * 0, so D3Q19 spends
// most of its flops multiplying by zero, one node at a time. Here each term
// with c_qa = 0 is skipped at compile time, c_qa = +-1 becomes an add or a
// subtract, and the same code runs on W nodes per instruction.
//
// The arithmetic is the reference's, term by term and in the same order,
// minus the terms that are exactly zero. The results therefore equal the
// reference to the last bit, up to the sign of zeros, as long as the compiler
// does not contract a * b + c into FMAs (it would do so differently in the
// scalar, the vector and the AA pattern's two sweeps): lbm/CMakeLists.txt
// compiles the kernels with -ffp-contract=off. `FastKernel.*` asserts it.
#include <array>
#include <utility>

#include "lbm/lattice.hpp"

namespace vpump::lbm::node {

/// W doubles processed per vector operation (W nodes at once). Spelled out
/// per width: GCC drops a vector_size attribute that depends on an alias
/// template's parameter, and the "vector" would silently be one double.
template <int W>
struct VecOf;
template <>
struct VecOf<4> {
  using type = double __attribute__((vector_size(4 * sizeof(double))));
};
template <>
struct VecOf<8> {
  using type = double __attribute__((vector_size(8 * sizeof(double))));
};
template <int W>
using VecW = typename VecOf<W>::type;
static_assert(sizeof(VecW<4>) == 4 * sizeof(double) && sizeof(VecW<8>) == 8 * sizeof(double));
/// The widest block of a lattice's sweep. Measured on the project's AVX-512
/// machine (docs/performance.md): 8 lanes help D2Q9 on one and two threads;
/// for D3Q19 they spill (19 populations and their equilibria in 32 vector
/// registers) and lose on two threads, so D3Q19 stays at 4.
template <class L>
inline constexpr int kWideLanes = L::Q <= 9 ? 8 : 4;

/// Compile-time loop over q = 0..N-1: body(std::integral_constant<int, q>).
template <int N, class Body>
inline __attribute__((always_inline)) void unroll(Body&& body) {
  [&]<int... q>(std::integer_sequence<int, q...>) __attribute__((always_inline)) {
    (body(std::integral_constant<int, q>{}), ...);
  }(std::make_integer_sequence<int, N>{});
}

/// acc += c * x for an integer lattice factor c known at compile time.
template <int c, class T>
inline __attribute__((always_inline)) void add_scaled(T& acc, const T& x) {
  static_assert(c >= -1 && c <= 1);
  if constexpr (c == 1) acc += x;
  else if constexpr (c == -1) acc -= x;
}

/// sum_a c_qa v_a over the D components, in the reference's order, zero terms dropped.
template <class L, int q, class T>
inline __attribute__((always_inline)) void dot_c(const std::array<T, 3>& v, T& s) {
  s = T{};
  bool first = true;
  unroll<L::D>([&](auto a) {
    constexpr int c = L::c[q][a];
    if constexpr (c != 0) {
      if (first) s = c == 1 ? v[a] : -v[a];
      else add_scaled<c>(s, v[a]);
      first = false;
    }
  });
}

template <class T>
struct Moments {
  T rho{};
  std::array<T, 3> u{};  // Guo velocity, half force included
  std::array<T, 3> F{};
};

/// rho and the Guo velocity (sum f c + F/2) / rho of one set of populations.
template <class L, class T>
inline __attribute__((always_inline)) void moments(const std::array<T, L::Q>& f, const std::array<T, 3>& F,
                                                  Moments<T>& m) {
  m.rho = T{};
  std::array<T, 3> mom{};
  unroll<L::Q>([&](auto q) {
    m.rho += f[q];
    unroll<L::D>([&](auto a) { add_scaled<L::c[q][a]>(mom[a], f[q]); });
  });
  m.F = F;
  for (int d = 0; d < L::D; ++d) m.u[d] = (mom[d] + 0.5 * F[d]) / m.rho;
}

template <class L, class T>
inline __attribute__((always_inline)) void dot(const std::array<T, 3>& a, const std::array<T, 3>& b, T& s) {
  s = a[0] * b[0];
  unroll<L::D - 1>([&](auto d) { s += a[d + 1] * b[d + 1]; });
}

template <class L, class T>
inline __attribute__((always_inline)) void equilibrium(const Moments<T>& m, std::array<T, L::Q>& feq) {
  T usq;
  dot<L>(m.u, m.u, usq);
  unroll<L::Q>([&](auto q) {
    T cu;
    dot_c<L, q>(m.u, cu);
    feq[q] = L::w[q] * m.rho * (1.0 + 3.0 * cu + 4.5 * cu * cu - 1.5 * usq);
  });
}

template <class L, class T>
inline __attribute__((always_inline)) void guo_source(const Moments<T>& m, std::array<T, L::Q>& S) {
  T uF, cu, cF;
  dot<L>(m.u, m.F, uF);
  unroll<L::Q>([&](auto q) {
    dot_c<L, q>(m.u, cu);
    dot_c<L, q>(m.F, cF);
    S[q] = L::w[q] * (3.0 * (cF - uF) + 9.0 * cu * cF);
  });
}

/// The policies, with the parameters of their collision.hpp counterparts.
struct BGK {
  double tau = 1.0;
  template <class L, class T>
  inline __attribute__((always_inline)) void apply(std::array<T, L::Q>& f, const Moments<T>& m) const {
    std::array<T, L::Q> feq, S;
    equilibrium<L>(m, feq);
    guo_source<L>(m, S);
    const double omega = 1.0 / tau, pref = 1.0 - 0.5 * omega;
    unroll<L::Q>([&](auto q) { f[q] += -omega * (f[q] - feq[q]) + pref * S[q]; });
  }
};

struct TRT {
  double tau = 1.0;
  double magic = 3.0 / 16.0;
  template <class L, class T>
  inline __attribute__((always_inline)) void apply(std::array<T, L::Q>& f, const Moments<T>& m) const {
    std::array<T, L::Q> feq, S, out;
    equilibrium<L>(m, feq);
    guo_source<L>(m, S);
    const double wp = 1.0 / tau, wm = 1.0 / (0.5 + magic / (tau - 0.5));
    unroll<L::Q>([&](auto q) {
      constexpr int o = L::opp[q];
      const T fp = 0.5 * (f[q] + f[o]), fm = 0.5 * (f[q] - f[o]);
      const T ep = 0.5 * (feq[q] + feq[o]), em = 0.5 * (feq[q] - feq[o]);
      const T sp = 0.5 * (S[q] + S[o]), sm = 0.5 * (S[q] - S[o]);
      out[q] = f[q] - wp * (fp - ep) - wm * (fm - em) + (1.0 - 0.5 * wp) * sp + (1.0 - 0.5 * wm) * sm;
    });
    f = out;
  }
};

struct Regularized {
  double tau = 1.0;
  template <class L, class T>
  inline __attribute__((always_inline)) void apply(std::array<T, L::Q>& f, const Moments<T>& m) const {
    std::array<T, L::Q> feq, S;
    equilibrium<L>(m, feq);
    guo_source<L>(m, S);
    // pi[a][b], a <= b, packed: (0,0) (0,1) (0,2) (1,1) (1,2) (2,2).
    constexpr auto slot = [](int a, int b) { return a * 3 - a * (a - 1) / 2 + (b - a); };
    std::array<T, 6> pi{};
    unroll<L::Q>([&](auto q) {
      const T neq = f[q] - feq[q];
      unroll<L::D>([&](auto a) {
        unroll<L::D - a>([&](auto bb) {
          constexpr int b = a + bb;
          add_scaled<L::c[q][a] * L::c[q][b]>(pi[slot(a, b)], neq);
        });
      });
    });
    unroll<L::D>([&](auto a) {
      unroll<L::D - a>([&](auto bb) {
        constexpr int b = a + bb;
        pi[slot(a, b)] += 0.5 * (m.u[a] * m.F[b] + m.F[a] * m.u[b]);
      });
    });
    const double keep = 1.0 - 1.0 / tau, pref = 0.5;
    unroll<L::Q>([&](auto q) {
      T qpi{};
      unroll<L::D>([&](auto a) {
        constexpr double diag = cr<L>[q][a] * cr<L>[q][a] - L::cs2;
        qpi += diag * pi[slot(a, a)];
        unroll<L::D - a - 1>([&](auto bb) {
          constexpr int b = a + 1 + bb;
          constexpr int cc = L::c[q][a] * L::c[q][b];
          if constexpr (cc != 0) qpi += (2.0 * cc) * pi[slot(a, b)];
        });
      });
      f[q] = feq[q] + keep * L::w[q] * 4.5 * qpi + pref * S[q];
    });
  }
};

}  // namespace vpump::lbm::node
