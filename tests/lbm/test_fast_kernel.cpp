// The fast kernel (lbm/node.hpp) against the plain reference kernel
// (lbm/collision.hpp), for every collision on both lattices. The fast kernel
// does the reference's arithmetic minus the products with zero, in the same
// order. Without fused multiply-adds (a portable build, VPUMP_NATIVE=OFF) the
// two must therefore agree exactly (== treats -0 and +0 as equal). With FMA
// (-march=native on a CPU that has it) the compiler contracts a * b + c
// differently in the scalar and the vector code, and the two agree to
// rounding: each of the ~500 operations per node and step rounds once, at
// most 1.1e-16 relative, so 40 steps bound the drift by about 2e-12 on
// rho ~ 1; the measured drift is far smaller, and the test allows 1e-12.
// The grids' x sizes leave a remainder after the vector blocks, so the
// block, remainder and wrapped end nodes are all used.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "lbm/fluid.hpp"

using namespace vpump;
using namespace vpump::lbm;

namespace {

/// A non-uniform start and a non-uniform force, so every moment is non-zero.
template <class L>
void prepare(Fluid<L>& fluid, const Grid<L::D>& g) {
  constexpr int D = L::D;
  ScalarField<D> rho(g);
  VectorField<D> u(g);
  const int nz = D == 3 ? g.cells[D - 1] : 1;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < g.cells[1]; ++j)
      for (int i = 0; i < g.cells[0]; ++i) {
        const std::size_t idx = g.index(i, j, k);
        rho.component(0)[idx] = 1.0 + 0.01 * std::sin(0.9 * i + 0.4 * j + 0.2 * k);
        for (int d = 0; d < D; ++d) u.component(d)[idx] = 0.03 * std::cos(0.7 * i - 0.3 * (d + 1) * j + 0.5 * k + d);
      }
  fluid.initialize(rho, u);
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < g.cells[1]; ++j)
      for (int i = 0; i < g.cells[0]; ++i)
        for (int d = 0; d < D; ++d)
          fluid.force().component(d)[g.index(i, j, k)] = 1e-4 * std::sin(0.3 * i + 0.7 * j - 0.6 * k + d);
}

template <class L>
void expect_same_as_reference(const Grid<L::D>& g, CollisionKind kind) {
  constexpr int D = L::D;
  const CollisionParams params{kind, 0.53, 3.0 / 16};
  Fluid<L> fast(g, params), plain(g, params);
  prepare(fast, g);
  prepare(plain, g);
  for (int n = 0; n < 40; ++n) {
    fast.collide_stream();
    fast.update_macroscopic();
    plain.collide_stream_reference();
    plain.update_macroscopic();
  }
  const double tolerance = compiled_with_fma() ? 1e-12 : 0.0;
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
  EXPECT_EQ(differ, 0u) << collision_name(kind) << ": max |difference| " << worst << ", allowed " << tolerance;
  ::testing::Test::RecordProperty("max_difference", std::to_string(worst));
  EXPECT_EQ(nonzero, D * g.storage_size());  // the comparison is not between zeros
}

class FastKernel : public ::testing::TestWithParam<CollisionKind> {};

TEST_P(FastKernel, MatchesTheReferenceKernelD2Q9) {
  Grid<2> g;
  g.cells = {19, 13};
  expect_same_as_reference<D2Q9>(g, GetParam());
}

TEST_P(FastKernel, MatchesTheReferenceKernelD3Q19) {
  Grid<3> g;
  g.cells = {11, 7, 6};
  expect_same_as_reference<D3Q19>(g, GetParam());
}

INSTANTIATE_TEST_SUITE_P(AllCollisions, FastKernel,
                         ::testing::Values(CollisionKind::bgk, CollisionKind::trt, CollisionKind::regularized),
                         [](const auto& info) { return collision_name(info.param); });

}  // namespace
