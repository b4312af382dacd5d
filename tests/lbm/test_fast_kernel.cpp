// The fast kernel (lbm/aa_sweep.hpp, lbm/node.hpp) against the plain reference
// kernel (lbm/reference.hpp, lbm/collision.hpp), for every collision on both
// lattices, with the moments of the plain kernel's populations made by the
// plain code too. The fast collisions are equivalent rewritings with about a
// third of the flops (the Hermite form, pair by pair of opposite velocities;
// node.hpp), so they agree to rounding: each step rounds each value a few
// dozen times at 1.1e-16 relative, so 40 steps bound the drift near 1e-13 on
// rho ~ 1; the test allows 1e-12.
// The grids' x sizes leave a remainder after the vector blocks, so the
// block, remainder and wrapped end nodes are all used. The fast kernel is the
// in-place AA pattern, whose layout alternates between steps: the comparison
// is made after an even and after an odd number of steps, on the populations
// too (state() puts them back in the natural layout).
#include <cstdint>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <omp.h>

#include "lbm/fluid.hpp"
#include "lbm/reference.hpp"
#include "nonuniform_start.hpp"

using namespace vpump;
using namespace vpump::lbm;

namespace {

/// A non-uniform start and a non-uniform force, so every moment is non-zero.
template <class L>
void prepare(Fluid<L>& fluid, const Grid<L::D>& g) {
  constexpr int D = L::D;
  test_support::start_nonuniform(fluid);
  const int nz = D == 3 ? g.cells[D - 1] : 1;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < g.cells[1]; ++j)
      for (int i = 0; i < g.cells[0]; ++i)
        for (int d = 0; d < D; ++d)
          fluid.force().component(d)[g.index(i, j, k)] = 1e-4 * std::sin(0.3 * i + 0.7 * j - 0.6 * k + d);
}

template <class L>
void expect_same_as_reference(const Grid<L::D>& g, CollisionKind kind, int steps,
                              Precision precision = Precision::double_) {
  constexpr int D = L::D;
  const CollisionParams params{kind, 0.53, 3.0 / 16, precision};
  Fluid<L> fast(g, params), plain(g, params);
  prepare(fast, g);
  prepare(plain, g);
  for (int n = 0; n < steps; ++n) {
    fast.collide_stream();
    fast.update_macroscopic();
    plain.collide_stream_reference();
    plain.update_macroscopic();
  }
  // Single storage: the plain kernel runs on the widened populations and its
  // result is rounded to storage as the fast kernel's is; the rewriting's
  // 1e-16 differences can flip the rounding of a stored deviation (about
  // 1e-10 of rho).
  const bool single = precision == Precision::single;
  const double tolerance = single ? 1e-8 : 1e-12;
  (void)kind;
  std::size_t differ = 0, nonzero = 0;
  double worst = 0.0;
  auto compare = [&](double a, double b) {
    worst = std::max(worst, std::abs(a - b));
    differ += !(std::abs(a - b) <= tolerance);
  };
  for (std::size_t idx = 0; idx < g.storage_size(); ++idx) {
    compare(fast.density().component(0)[idx], plain.density().component(0)[idx]);
    for (int d = 0; d < D; ++d) {
      compare(fast.velocity().component(d)[idx], plain.velocity().component(d)[idx]);
      nonzero += plain.velocity().component(d)[idx] != 0.0;
    }
  }
  EXPECT_EQ(fast.swapped_layout(), steps % 2 == 1);
  const StateArrays a = fast.state(), b = plain.state();
  EXPECT_FALSE(fast.swapped_layout());
  ASSERT_EQ(a[0].size, b[0].size);
  for (std::size_t n = 0; n < a[0].size; ++n) compare(a[0].data[n], b[0].data[n]);
  // The fast moments against the plain ones (lbm/reference.hpp) of the plain
  // kernel's populations: the whole oracle plain, written apart from the fast code.
  ScalarField<D> plain_rho(g);
  VectorField<D> plain_u(g);
  reference::moments<L>(g, plain.force(), b[0].data, padded_stride(g.storage_size()), plain_rho, plain_u);
  std::size_t moments_differ = 0;
  double moments_worst = 0.0;
  auto compare_moment = [&](double a, double b) {
    moments_worst = std::max(moments_worst, std::abs(a - b));
    moments_differ += !(std::abs(a - b) <= tolerance);
  };
  for (std::size_t idx = 0; idx < g.storage_size(); ++idx) {
    compare_moment(fast.density().component(0)[idx], plain_rho.component(0)[idx]);
    for (int d = 0; d < D; ++d) compare_moment(fast.velocity().component(d)[idx], plain_u.component(d)[idx]);
  }
  EXPECT_EQ(moments_differ, 0u) << collision_name(kind) << ", " << precision_name(precision) << ", " << steps
                                << " steps, plain moments: max |difference| " << moments_worst << ", allowed "
                                << tolerance;
  EXPECT_EQ(differ, 0u) << collision_name(kind) << ", " << precision_name(precision) << ", " << steps
                        << " steps: max |difference| " << worst << ", allowed " << tolerance;
  char worst_text[32];
  std::snprintf(worst_text, sizeof worst_text, "%.3g", worst);
  ::testing::Test::RecordProperty("max_difference", worst_text);
  EXPECT_EQ(nonzero, D * g.storage_size());  // the comparison is not between zeros
}

class FastKernel : public ::testing::TestWithParam<CollisionKind> {};

// Two kinds of rows (lbm/sweep_rows.hpp, walk_row): a length that is not a whole
// number of the sweep's 8-node vectors (node 0 alone, blocks of 8 and 4,
// single nodes: 19, 11, 12) and whole vectors, with wrap blocks at both ends
// (24 = 3 x 8; 16 = 2 x 8, wrap blocks only; 8, one block that is the row's
// first and last: the odd sweep makes these three kinds of block apart).
TEST_P(FastKernel, MatchesTheReferenceKernelD2Q9) {
  for (int nx : {19, 24, 16, 8}) {
    Grid<2> g;
    g.cells = {nx, 13};
    expect_same_as_reference<D2Q9>(g, GetParam(), 40);
    expect_same_as_reference<D2Q9>(g, GetParam(), 41);
  }
}

TEST_P(FastKernel, MatchesTheReferenceKernelD3Q19) {
  for (int nx : {11, 12, 24, 16, 8}) {
    Grid<3> g;
    g.cells = {nx, 7, 6};
    expect_same_as_reference<D3Q19>(g, GetParam(), 40);
    expect_same_as_reference<D3Q19>(g, GetParam(), 41);
  }
}

TEST_P(FastKernel, MatchesTheReferenceKernelInSinglePrecision) {
  for (int nx : {19, 16}) {
    Grid<2> g2;
    g2.cells = {nx, 13};
    expect_same_as_reference<D2Q9>(g2, GetParam(), 40, Precision::single);
    expect_same_as_reference<D2Q9>(g2, GetParam(), 41, Precision::single);
  }
  for (int nx : {11, 16}) {
    Grid<3> g3;
    g3.cells = {nx, 7, 6};
    expect_same_as_reference<D3Q19>(g3, GetParam(), 41, Precision::single);
  }
}

// The layout change alone. Two steps in a row (even, then odd: the odd step
// gathers from the swapped layout) must equal an even step, an explicit
// normalize_layout() and another even step: the same populations enter the
// same node code, and the layout change does no arithmetic, so the two agree
// exactly. (With FMA contraction they did not: the compiler fused the odd and
// the even sweep's node code differently, 33 of 4180 values differed by up to
// 5.6e-17, and a run's bits depended on its checkpoints.)
void normalizing_is_exact_and_invisible(int nx) {
  Grid<3> g;
  g.cells = {nx, 5, 4};
  const CollisionParams params{CollisionKind::regularized, 0.6, 3.0 / 16};
  Fluid<D3Q19> a(g, params), b(g, params);
  prepare(a, g);
  prepare(b, g);
  a.step();
  ASSERT_TRUE(a.swapped_layout());
  a.step();
  ASSERT_FALSE(a.swapped_layout());
  b.step();
  const std::vector<double> rho_swapped(b.density().component(0), b.density().component(0) + g.storage_size());
  b.normalize_layout();
  ASSERT_FALSE(b.swapped_layout());
  b.update_macroscopic();  // the same moments, read from the other layout: exact
  EXPECT_TRUE(std::equal(rho_swapped.begin(), rho_swapped.end(), b.density().component(0)));
  b.step();
  ASSERT_TRUE(b.swapped_layout());
  const double tolerance = 0.0;
  auto same = [&](const double* x, const double* y, std::size_t n) {
    std::size_t differ = 0;
    for (std::size_t i = 0; i < n; ++i) differ += !(std::abs(x[i] - y[i]) <= tolerance);
    return differ;
  };
  for (int d = 0; d < 3; ++d)
    EXPECT_EQ(same(a.velocity().component(d), b.velocity().component(d), g.storage_size()), 0u);
  const StateArrays sa = a.state(), sb = b.state();
  EXPECT_FALSE(b.swapped_layout());
  EXPECT_EQ(same(sa[0].data, sb[0].data, sa[0].size), 0u);
}

TEST(FastKernel, NormalizingTheLayoutIsExactAndInvisible) {
  for (int nx : {9, 16}) {  // rows with single nodes; whole 8-node vectors with wrap blocks
    normalizing_is_exact_and_invisible(nx);
  }
}

// Every field component and population array starts on a 64-byte line
// (core/grid.hpp), also for storage sizes that are not whole lines (19 x 13),
// so the sweeps' vector blocks of whole-vector rows are aligned.
TEST(FastKernel, FieldsAndPopulationsStartOnACacheLine) {
  auto on_line = [](const void* p) { return reinterpret_cast<std::uintptr_t>(p) % kFieldAlignment == 0; };
  Grid<2> g;
  g.cells = {19, 13};
  const VectorField<2> v(g);
  EXPECT_TRUE(on_line(v.component(0)) && on_line(v.component(1)));
  Fluid<D2Q9> fluid(g, CollisionParams{});
  fluid.initialize_at_rest();
  const StateArrays s = fluid.state();
  const std::size_t stride = padded_stride(g.storage_size());
  EXPECT_EQ(stride % (kFieldAlignment / sizeof(double)), 0u);
  for (int q = 0; q < D2Q9::Q; ++q) EXPECT_TRUE(on_line(s[0].data + q * stride)) << q;
  EXPECT_TRUE(on_line(fluid.force().component(1)));
}

// The force field cleared in the macroscopic sweep (what the IB coupling asks
// for) gives the step of a separate clear, and leaves every node zero.
TEST(FastKernel, ClearingTheForceInTheSweepIsASeparateClear) {
  Grid<2> g;
  g.cells = {21, 9};
  const CollisionParams params{CollisionKind::regularized, 0.55, 3.0 / 16};
  Fluid<D2Q9> a(g, params), b(g, params);
  prepare(a, g);
  prepare(b, g);
  for (int n = 0; n < 3; ++n) {
    a.step(Fluid<D2Q9>::ForceAfter::clear);
    b.step();
    b.force().fill(0.0);
    for (std::size_t idx = 0; idx < g.storage_size(); ++idx)
      for (int d = 0; d < 2; ++d) a.force().component(d)[idx] = b.force().component(d)[idx] = 1e-5 * (n + 1) * (d + 1);
  }
  a.step(Fluid<D2Q9>::ForceAfter::clear);
  b.step();
  for (int d = 0; d < 2; ++d) {
    EXPECT_TRUE(std::equal(a.velocity().component(d), a.velocity().component(d) + g.storage_size(),
                           b.velocity().component(d)));
    EXPECT_TRUE(std::all_of(a.force().component(d), a.force().component(d) + g.storage_size(),
                            [](double x) { return x == 0.0; }));
  }
}

// The fused step (sweep and moments in one pass, the moments lagging a unit
// behind) against the two sweeps one after the other, on 1 and 2 threads,
// after even and odd step counts, with slabs of 1, 2 and more units per
// thread (the first and last unit of a slab wait for the barrier); with
// double and with single-precision populations.
template <class L>
void expect_fused_equals_separate(const Grid<L::D>& g, Precision precision) {
  constexpr int D = L::D;
  const CollisionParams params{CollisionKind::regularized, 0.53, 3.0 / 16, precision};
  for (int threads : {1, 2}) {
    omp_set_num_threads(threads);
    Fluid<L> fused(g, params), separate(g, params);
    prepare(fused, g);
    prepare(separate, g);
    for (int n = 0; n < 5; ++n) {
      fused.step();
      separate.collide_stream();
      separate.update_macroscopic();
      EXPECT_TRUE(std::equal(fused.density().component(0), fused.density().component(0) + g.storage_size(),
                             separate.density().component(0)))
          << threads << " threads, step " << n;
      for (int d = 0; d < D; ++d)
        EXPECT_TRUE(std::equal(fused.velocity().component(d), fused.velocity().component(d) + g.storage_size(),
                               separate.velocity().component(d)))
            << threads << " threads, step " << n;
    }
  }
  omp_set_num_threads(2);
}

TEST(FastKernel, FusedStepEqualsTheTwoSweepsAtAnyThreadCount) {
  for (Precision precision : {Precision::double_, Precision::single}) {
    for (int ny : {2, 3, 4, 9}) {
      Grid<2> g;
      g.cells = {13, ny};
      expect_fused_equals_separate<D2Q9>(g, precision);
    }
    for (int nz : {2, 3, 5}) {
      Grid<3> g;
      g.cells = {7, 4, nz};
      expect_fused_equals_separate<D3Q19>(g, precision);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(AllCollisions, FastKernel,
                         ::testing::Values(CollisionKind::bgk, CollisionKind::trt, CollisionKind::regularized),
                         [](const auto& info) { return collision_name(info.param); });

}  // namespace
