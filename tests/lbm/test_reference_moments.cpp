// The fast moments against the plain ones. After fast steps (the fused step
// with the force kept or cleared, the partial step with a `needed` mask
// followed by its completion, and collide_stream() then update_macroscopic()),
// Fluid::density() and velocity() must be the moments that lbm/reference.hpp
// computes, written independently, from the same populations (state()) and
// the same force. The fast sums skip the terms with c_qa = 0 and add in a
// tree order, so they agree to rounding only: a sum of Q terms of size up to
// rho rounds by at most about Q * 1.1e-16 * rho, and the test allows 1e-15 on
// values of order 1 (rho, and u in lattice units, rho ~ 1), far below any
// wrong term (the half force alone is 5e-5 here, a population 1e-2).
// Both lattices, both storage precisions, every collision, both AA parities,
// rows of both kinds (lbm/sweep_rows.hpp, walk_row).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "lbm/fluid.hpp"
#include "lbm/reference.hpp"
#include "nonuniform_start.hpp"

using namespace vpump;
using namespace vpump::lbm;

namespace {

constexpr double kTolerance = 1e-15;


/// Fills the fluid's force (1e-4 in size; zero where `needed` is 0, as the
/// IB's spreading leaves it) and returns a copy: the force the step uses.
template <class L>
VectorField<L::D> set_force(Fluid<L>& fluid, int step, const std::vector<std::uint8_t>* needed) {
  constexpr int D = L::D;
  const Grid<D>& g = fluid.grid();
  const int nz = D == 3 ? g.cells[D - 1] : 1;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < g.cells[1]; ++j)
      for (int i = 0; i < g.cells[0]; ++i) {
        const std::size_t idx = g.index(i, j, k);
        for (int d = 0; d < D; ++d)
          fluid.force().component(d)[idx] =
              needed && !(*needed)[idx] ? 0.0 : 1e-4 * std::sin(0.3 * i + 0.7 * j - 0.6 * k + d + step);
      }
  return fluid.force();
}

/// Nodes where the fluid's moments differ from the plain moments of its
/// populations with `force` by more than kTolerance (`where`: those nodes
/// only, read without completing; nullptr: every node, completed).
template <class L>
std::size_t differing(Fluid<L>& fluid, const VectorField<L::D>& force, const std::vector<std::uint8_t>* where,
                      const std::string& what) {
  constexpr int D = L::D;
  const Grid<D>& g = fluid.grid();
  const std::size_t n = g.storage_size();
  // The moments as the step left them, before state() completes them.
  std::vector<double> rho(fluid.density_where_needed().component(0), fluid.density_where_needed().component(0) + n);
  std::vector<std::vector<double>> u(D);
  for (int d = 0; d < D; ++d)
    u[d].assign(fluid.velocity_where_needed().component(d), fluid.velocity_where_needed().component(d) + n);
  if (!where) {
    rho.assign(fluid.density().component(0), fluid.density().component(0) + n);
    for (int d = 0; d < D; ++d) u[d].assign(fluid.velocity().component(d), fluid.velocity().component(d) + n);
  }
  const StateArrays s = fluid.state();
  ScalarField<D> plain_rho(g);
  VectorField<D> plain_u(g);
  reference::moments<L>(g, force, s[0].data, padded_stride(n), plain_rho, plain_u);
  std::size_t count = 0, nonzero = 0;
  double worst = 0.0;
  auto compare = [&](double a, double b) {
    worst = std::max(worst, std::abs(a - b));
    count += !(std::abs(a - b) <= kTolerance);
  };
  for (std::size_t i = 0; i < n; ++i) {
    if (where && !(*where)[i]) continue;
    compare(rho[i], plain_rho.component(0)[i]);
    for (int d = 0; d < D; ++d) {
      compare(u[d][i], plain_u.component(d)[i]);
      nonzero += plain_u.component(d)[i] != 0.0;
    }
  }
  EXPECT_GT(nonzero, 0u) << what;  // the comparison is not between zeros
  char worst_text[32];
  std::snprintf(worst_text, sizeof worst_text, "%.3g", worst);
  ::testing::Test::RecordProperty("max_difference_" + what, worst_text);
  if (count) ADD_FAILURE() << what << ": max |difference| " << worst << ", allowed " << kTolerance;
  return count;
}

template <class L>
void expect_fast_moments_plain(const Grid<L::D>& g, CollisionKind kind, Precision precision) {
  using Flags = std::vector<std::uint8_t>;
  using After = typename Fluid<L>::ForceAfter;
  const CollisionParams params{kind, 0.53, 3.0 / 16, precision};
  const std::string label = collision_name(kind) + "_" + precision_name(precision) + "_nx" + std::to_string(g.cells[0]);
  Fluid<L> fluid(g, params);
  test_support::start_nonuniform(fluid);
  std::mt19937 rng(11);
  std::bernoulli_distribution pick(0.15);
  // Checked after an even sweep (the layout swapped; state() puts it back)
  // and after an odd one, for each of the three kinds of step.
  int checked[3][2] = {};
  for (int n = 0; n < 12; ++n) {
    const int step_kind = n % 3;
    const bool check = n % 4 != 0;
    const std::string at = label + "_step" + std::to_string(n);
    const int parity = fluid.swapped_layout() ? 1 : 0;  // 1: this step is the odd sweep
    checked[step_kind][parity] += check;
    if (step_kind == 0) {  // the fused step, the force cleared in the sweep or kept
      const VectorField<L::D> force = set_force(fluid, n, nullptr);
      fluid.step(n % 2 ? After::keep : After::clear);
      if (check) EXPECT_EQ(differing(fluid, force, nullptr, at + "_full"), 0u);
    } else if (step_kind == 1) {  // the partial step: its own moments at the needed nodes, then completed
      Flags needed(g.storage_size(), 0);
      for (auto& b : needed) b = pick(rng);
      needed[g.index(0, 0)] = needed[g.index(g.cells[0] - 1, 1)] = 1;  // a row's wrapped ends
      const VectorField<L::D> force = set_force(fluid, n, &needed);
      fluid.step(After::clear, needed);
      if (check) {
        EXPECT_EQ(differing(fluid, force, &needed, at + "_needed"), 0u);
        EXPECT_EQ(differing(fluid, force, nullptr, at + "_completed"), 0u);
      }
    } else {  // the two sweeps apart
      const VectorField<L::D> force = set_force(fluid, n, nullptr);
      fluid.collide_stream();
      fluid.update_macroscopic();
      if (check) EXPECT_EQ(differing(fluid, force, nullptr, at + "_separate"), 0u);
    }
  }
  for (int k = 0; k < 3; ++k) EXPECT_TRUE(checked[k][0] > 0 && checked[k][1] > 0) << k;
}

class FastMoments : public ::testing::TestWithParam<CollisionKind> {};

// Rows not a whole number of 8-node vectors (19, 11: node 0 alone, blocks
// of 8 and 4, single nodes) and rows of whole vectors (16, with wrap blocks).
TEST_P(FastMoments, AreThePlainMomentsD2Q9) {
  for (Precision precision : {Precision::double_, Precision::single})
    for (int nx : {19, 16}) {
      Grid<2> g;
      g.cells = {nx, 9};
      expect_fast_moments_plain<D2Q9>(g, GetParam(), precision);
    }
}

TEST_P(FastMoments, AreThePlainMomentsD3Q19) {
  for (Precision precision : {Precision::double_, Precision::single})
    for (int nx : {11, 16}) {
      Grid<3> g;
      g.cells = {nx, 5, 4};
      expect_fast_moments_plain<D3Q19>(g, GetParam(), precision);
    }
}

INSTANTIATE_TEST_SUITE_P(AllCollisions, FastMoments,
                         ::testing::Values(CollisionKind::bgk, CollisionKind::trt, CollisionKind::regularized),
                         [](const auto& info) { return collision_name(info.param); });

}  // namespace
