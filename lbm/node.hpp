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
// The collisions are rewritten in Hermite form, pair by pair of opposite
// velocities, to need about a third of the reference's flops (see two_rate
// and Regularized below); they agree with the reference to rounding. The
// kernels are compiled without contraction of a * b + c into FMAs
// (lbm/CMakeLists.txt): the compiler would contract the same node code
// differently in the scalar, the vector and the AA pattern's two sweeps, and
// a run's bits would depend on how often its layout is put back.
#include <array>
#include <utility>

#include "core/simd.hpp"
#include "lbm/lattice.hpp"

namespace vpump::lbm::node {

// The vector types and lane rotations are core/simd.hpp's.
using simd::FloatVecW;
using simd::kLanes;
using simd::rotate_in_first;
using simd::rotate_in_last;
using simd::VecW;

/// Loads a block of kLanes<T> stored values of type S (double or float) as T.
template <class T, class S>
inline __attribute__((always_inline)) T load_as(const S* p) {
  if constexpr (kLanes<T> == 1) {
    return static_cast<T>(*p);
  } else if constexpr (sizeof(S) == sizeof(double)) {
    T v;
    __builtin_memcpy(&v, p, sizeof(T));
    return v;
  } else {
    FloatVecW<kLanes<T>> v;
    __builtin_memcpy(&v, p, sizeof(v));
    return __builtin_convertvector(v, T);
  }
}

/// Stores a block T as kLanes<T> values of type S (rounded to nearest for float).
template <class T, class S>
inline __attribute__((always_inline)) void store_as(S* p, const T& v) {
  if constexpr (kLanes<T> == 1) {
    *p = static_cast<S>(v);
  } else if constexpr (sizeof(S) == sizeof(double)) {
    __builtin_memcpy(p, &v, sizeof(T));
  } else {
    const FloatVecW<kLanes<T>> narrow = __builtin_convertvector(v, FloatVecW<kLanes<T>>);
    __builtin_memcpy(p, &narrow, sizeof(narrow));
  }
}
/// The widest block of a lattice's sweep: 8 doubles, one 64-byte line per
/// population and block in the aligned rows (walk_row in lbm/sweep_rows.hpp),
/// one AVX-512 vector. For D3Q19 the 19 populations and their equilibria
/// spill from 32 vector registers at this width; with the blocks on whole
/// lines no load or store takes two lines, and the lines' full use outweighs
/// the spills (docs/performance.md).
template <class L>
inline constexpr int kWideLanes = 8;

/// Compile-time loop over q = 0..N-1: body(std::integral_constant<int, q>).
template <int N, class Body>
inline __attribute__((always_inline)) void unroll(Body&& body) {
  [&]<int... q>(std::integer_sequence<int, q...>) __attribute__((always_inline)) {
    (body(std::integral_constant<int, q>{}), ...);
  }(std::make_integer_sequence<int, N>{});
}

template <class T>
struct Moments {
  T rho{};
  std::array<T, 3> u{};  // Guo velocity, half force included
  std::array<T, 3> F{};
};

/// A set of velocities, in increasing q: the terms of one lattice sum.
struct Terms {
  std::array<int, 27> q{};
  int n = 0;
};

/// The q with c_qa c_qb = sign (b < 0: with c_qa = sign).
template <class L>
constexpr Terms terms_with(int a, int b, int sign) {
  Terms t;
  for (int q = 0; q < L::Q; ++q)
    if (L::c[q][a] * (b < 0 ? 1 : L::c[q][b]) == sign) t.q[t.n++] = q;
  return t;
}

/// sum of f[q] over the terms [lo, hi) of t, as a balanced tree of adds: its
/// depth is log2 of its terms, not their number, and the sums over c_qa = +1
/// and -1 (axis_sums) serve the momentum, P_aa and rho together. The order of
/// the adds is not the reference kernel's (q order): the two agree to rounding.
template <Terms t, int lo = 0, int hi = t.n, class T, std::size_t Q>
inline __attribute__((always_inline)) T tree_sum(const std::array<T, Q>& f) {
  static_assert(hi > lo);
  if constexpr (hi - lo == 1) {
    return f[t.q[lo]];
  } else {
    constexpr int mid = lo + (hi - lo) / 2;
    return tree_sum<t, lo, mid>(f) + tree_sum<t, mid, hi>(f);
  }
}

/// The sums over the velocities with c_qa = +1 and with c_qa = -1: the
/// momentum's component a is their difference, P_aa = sum c_qa^2 f_q their sum.
template <class L, int a, class T>
inline __attribute__((always_inline)) void axis_sums(const std::array<T, L::Q>& f, T& plus, T& minus) {
  plus = tree_sum<terms_with<L>(a, -1, 1)>(f);
  minus = tree_sum<terms_with<L>(a, -1, -1)>(f);
}

/// rho and the Guo velocity (sum f c + F/2) / rho of one set of populations.
/// rho = P_xx + the sum over c_qx = 0 (the same adds as Regularized's P_xx,
/// which the compiler shares).
template <class L, class T>
inline __attribute__((always_inline)) void moments(const std::array<T, L::Q>& f, const std::array<T, 3>& F,
                                                  Moments<T>& m) {
  std::array<T, 3> mom{};
  T pxx{};
  unroll<L::D>([&](auto a) __attribute__((always_inline)) {
    T plus, minus;
    axis_sums<L, a>(f, plus, minus);
    mom[a] = plus - minus;
    if constexpr (a == 0) pxx = plus + minus;
  });
  m.rho = pxx + tree_sum<terms_with<L>(0, -1, 0)>(f);
  m.F = F;
  for (int d = 0; d < L::D; ++d) m.u[d] = (mom[d] + 0.5 * F[d]) / m.rho;
}

/// Symmetric tensors packed, a <= b: (0,0) (0,1) (0,2) (1,1) (1,2) (2,2).
constexpr int sym_slot(int a, int b) { return a * 3 - a * (a - 1) / 2 + (b - a); }

/// The Hermite parts of every pair q < opp(q) of velocities, handed to
/// body(q, even, odd): even = w_q (t + 4.5 c_q.A.c_q), odd = 3 w_q c_q.B, so
/// that f_q takes even + odd and f_opp(q) even - odd (A symmetric, packed).
/// An axis velocity along a has c.A.c = A_aa; a diagonal one in the plane
/// (a, b) A_aa + A_bb + 2 s A_ab, s = c_qa c_qb, and c.B = c_qa (B_a + s B_b).
/// The sums t + 4.5 A_aa and t + 4.5 A_aa + 4.5 A_bb are shared by the pairs
/// that need them (the compiler keeps one of each), and the sign of c_qa is
/// a negation.
template <class L, class T, class Body>
inline __attribute__((always_inline)) void hermite_pairs(const std::array<T, 6>& A, const std::array<T, 3>& B,
                                                         const T& t, Body&& body) {
  auto h = [&](int a) __attribute__((always_inline)) { return 4.5 * A[sym_slot(a, a)]; };
  unroll<L::Q>([&](auto q) __attribute__((always_inline)) {
    if constexpr (q > 0 && q < L::opp[q]) {
      constexpr int qi = decltype(q)::value;
      constexpr auto axes = [] {
        std::array<int, 2> ab{-1, -1};
        for (int d = 0, n = 0; d < 3; ++d)
          if (L::c[qi][d] != 0) ab[n++] = d;
        return ab;
      }();
      constexpr int a = axes[0], b = axes[1];
      T even, sigma;
      if constexpr (b < 0) {
        even = L::w[q] * (t + h(a));
        sigma = B[a];
      } else {
        constexpr int sign = L::c[q][a] * L::c[q][b];
        const T g = (t + h(a)) + h(b), k = 9.0 * A[sym_slot(a, b)];
        even = L::w[q] * (sign > 0 ? g + k : g - k);
        sigma = sign > 0 ? B[a] + B[b] : B[a] - B[b];
      }
      const T odd = (3.0 * L::w[q]) * sigma;
      body(q, even, L::c[q][a] > 0 ? odd : -odd);
    }
  });
}

/// BGK and TRT in the Hermite form of the regularised policy below: the
/// equilibrium is w (rho + 3 c.(rho u) + 4.5 Q : rho u u) and Guo's source
/// w (3 c.F + 4.5 Q : (u F + F u)), Q_q = c_q c_q - cs2 I. With even and odd
/// rates wp and wm (BGK: both 1/tau) and source weights pp = 1 - wp/2,
/// pm = 1 - wm/2, the post-collision pair q, opp(q) is
///   f_q = (1 - wp) f+ + (1 - wm) f- + w (t + 4.5 c.A.c) + 3 w c.B,
///   f_o = (1 - wp) f+ - (1 - wm) f- + w (t + 4.5 c.A.c) - 3 w c.B,
/// f+- = (f_q +- f_o) / 2, A = wp rho u u + pp (u F + F u), B = wm rho u + pm F,
/// t = wp rho - 4.5 cs2 tr A: A, B and t once per node, a handful of flops per
/// pair (the plain form costs about three times as many). Equal to the plain
/// policies in exact arithmetic; in floating point to rounding (FastKernel.*).
template <class L, class T>
inline __attribute__((always_inline)) void two_rate(std::array<T, L::Q>& f, const Moments<T>& m, double wp,
                                                    double wm) {
  constexpr int D = L::D;
  const double pp = 1.0 - 0.5 * wp, pm = 1.0 - 0.5 * wm;
  std::array<T, 6> A{};
  std::array<T, 3> B{};
  T trace{};
  unroll<D>([&](auto a) {
    B[a] = wm * (m.rho * m.u[a]) + pm * m.F[a];
    unroll<D - a>([&](auto bb) {
      constexpr int b = a + bb;
      A[sym_slot(a, b)] = wp * (m.rho * m.u[a] * m.u[b]) + pp * (m.u[a] * m.F[b] + m.F[a] * m.u[b]);
      if constexpr (a == b) trace += A[sym_slot(a, b)];
    });
  });
  const T t = wp * m.rho - 4.5 * L::cs2 * trace;
  const double keep_p = 1.0 - wp, keep_m = 1.0 - wm;
  f[0] = keep_p * f[0] + L::w[0] * t;
  hermite_pairs<L>(A, B, t, [&](auto q, const T& even, const T& odd) __attribute__((always_inline)) {
    constexpr int o = L::opp[q];
    const T fp = keep_p * (0.5 * (f[q] + f[o])), fm = keep_m * (0.5 * (f[q] - f[o]));
    f[q] = (fp + fm) + (even + odd);
    f[o] = (fp - fm) + (even - odd);
  });
}

/// The policies, with the parameters of their collision.hpp counterparts.
struct BGK {
  double tau = 1.0;
  template <class L, class T>
  inline __attribute__((always_inline)) void apply(std::array<T, L::Q>& f, const Moments<T>& m) const {
    two_rate<L>(f, m, 1.0 / tau, 1.0 / tau);
  }
};

struct TRT {
  double tau = 1.0;
  double magic = 3.0 / 16.0;
  template <class L, class T>
  inline __attribute__((always_inline)) void apply(std::array<T, L::Q>& f, const Moments<T>& m) const {
    two_rate<L>(f, m, 1.0 / tau, 1.0 / (0.5 + magic / (tau - 0.5)));
  }
};

/// The regularised collision of collision.hpp, in an equivalent form that
/// costs about a third of the flops. Every term of the plain version is a
/// second-order Hermite expansion in c_q: the equilibrium is
/// w (rho + 3 c.(rho u) + 4.5 Q_q : rho u u), Guo's source
/// S = w (3 c.F + 4.5 Q_q : (u F + F u)) (its -3 u.F cancels against the
/// trace part of 9 (c.u)(c.F)), and the kept non-equilibrium part is
/// 4.5 w Q_q : Pi with Pi = P - rho cs2 I - rho u u + (u F + F u) / 2, where
/// P = sum_q c_q c_q f_q (the equilibrium's second moment is rho cs2 I + rho u u
/// on both lattices). So the post-collision population is
///   f_q = w_q (rho + 3 c_q . B + 4.5 Q_q : A),
///   B = rho u + F/2,  A = rho u u + keep Pi + (u F + F u) / 2,
/// with Q_q : A = c_q . A . c_q - cs2 tr A. A and B are made once per node;
/// each pair q, opp(q) then shares its even part and flips the sign of
/// 3 w c_q . B. Equal to the plain policy in exact arithmetic; in floating
/// point it agrees to rounding (tests/lbm/test_fast_kernel.cpp).
struct Regularized {
  double tau = 1.0;
  template <class L, class T>
  inline __attribute__((always_inline)) void apply(std::array<T, L::Q>& f, const Moments<T>& m) const {
    constexpr int D = L::D;
    // P = sum c c f: the diagonal from axis_sums (as in moments), the
    // off-diagonal as the sum over c_qa c_qb = +1 less that over -1.
    std::array<T, 6> P{};
    unroll<D>([&](auto a) __attribute__((always_inline)) {
      T plus, minus;
      axis_sums<L, a>(f, plus, minus);
      P[sym_slot(a, a)] = plus + minus;
      unroll<D - a - 1>([&](auto bb) __attribute__((always_inline)) {
        constexpr int b = a + 1 + bb;
        P[sym_slot(a, b)] = tree_sum<terms_with<L>(a, b, 1)>(f) - tree_sum<terms_with<L>(a, b, -1)>(f);
      });
    });
    // A = rho u u + keep Pi + (u F + F u) / 2 with Pi as above, gathered by
    // term: omega rho u u + keep P + (1 - omega / 2)(u F + F u) - keep cs2 rho I.
    const double omega = 1.0 / tau, keep = 1.0 - omega, source = 1.0 - 0.5 * omega;
    const T iso = (keep * L::cs2) * m.rho;
    std::array<T, 6> A{};
    std::array<T, 3> B{};
    unroll<D>([&](auto a) __attribute__((always_inline)) {
      B[a] = m.rho * m.u[a] + 0.5 * m.F[a];
      unroll<D - a>([&](auto bb) __attribute__((always_inline)) {
        constexpr int b = a + bb;
        const T ruu = m.rho * m.u[a] * m.u[b];
        const T uf = m.u[a] * m.F[b] + m.F[a] * m.u[b];
        A[sym_slot(a, b)] = (omega * ruu + keep * P[sym_slot(a, b)]) + source * uf;
        if constexpr (a == b) A[sym_slot(a, b)] -= iso;
      });
    });
    T trace = A[sym_slot(0, 0)];
    unroll<D - 1>([&](auto a) __attribute__((always_inline)) { trace += A[sym_slot(a + 1, a + 1)]; });
    const T t = m.rho - 4.5 * L::cs2 * trace;  // rho + 4.5 Q_0 : A, and the isotropic part of every Q_q : A
    f[0] = L::w[0] * t;
    hermite_pairs<L>(A, B, t, [&](auto q, const T& even, const T& odd) __attribute__((always_inline)) {
      f[q] = even + odd;
      f[L::opp[q]] = even - odd;
    });
  }
};

}  // namespace vpump::lbm::node
