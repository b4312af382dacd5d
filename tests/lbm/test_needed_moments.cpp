// The step that makes rho and u only where needed (Fluid::step(after,
// needed), what the IB coupling uses between the steps whose fields are
// read) against the full step: at the needed nodes its moments must be the
// full step's to the bit, and after complete_macroscopic() (or any read of
// the whole fields) at every node, the populations too. The masks are random
// (single nodes, and so partial vector blocks, and the rows' wrapped ends),
// change from step to step as the IB's stencils do, and the force is nonzero
// at needed nodes only, as spreading leaves it. Both lattices, double and
// single storage, both AA parities, 1 and 2 threads.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <random>
#include <vector>

#include <omp.h>

#include "lbm/fluid.hpp"

using namespace vpump;
using namespace vpump::lbm;

namespace {

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

/// Nodes where a and b differ in their last step's moments, over `where`
/// (nullptr: every node), read without completing from a.
template <class L>
std::size_t differing(const Fluid<L>& a, const Fluid<L>& b, const std::vector<std::uint8_t>* where) {
  const std::size_t n = a.grid().storage_size();
  std::size_t count = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (where && !(*where)[i]) continue;
    bool same = same_bits(a.density_where_needed().component(0)[i], b.density().component(0)[i]);
    for (int d = 0; d < L::D; ++d)
      same = same && same_bits(a.velocity_where_needed().component(d)[i], b.velocity().component(d)[i]);
    count += !same;
  }
  return count;
}

template <class L>
void expect_needed_moments_exact(const Grid<L::D>& g, Precision precision) {
  constexpr int D = L::D;
  using Flags = std::vector<std::uint8_t>;
  const CollisionParams params{CollisionKind::regularized, 0.53, 3.0 / 16, precision};
  const std::size_t n = g.storage_size();
  for (int threads : {1, 2}) {
    omp_set_num_threads(threads);
    std::mt19937 rng(7 + threads);
    std::bernoulli_distribution pick(0.15);
    std::uniform_real_distribution<double> force(-1e-3, 1e-3);
    Fluid<L> masked(g, params), full(g, params);
    for (int step = 0; step < 6; ++step) {
      Flags needed(n, 0);
      for (auto& b : needed) b = pick(rng);
      needed[g.index(0, 0)] = needed[g.index(g.cells[0] - 1, 1)] = 1;  // a row's wrapped ends
      for (std::size_t i = 0; i < n; ++i)
        for (int d = 0; d < D; ++d) {
          const double f = needed[i] ? force(rng) : 0.0;
          masked.force().component(d)[i] = full.force().component(d)[i] = f;
        }
      masked.step(Fluid<L>::ForceAfter::clear, needed);
      full.step(Fluid<L>::ForceAfter::clear);
      EXPECT_EQ(differing(masked, full, &needed), 0u) << threads << " threads, step " << step;
      // The force is cleared wherever it was set.
      std::size_t force_left = 0;
      for (int d = 0; d < D; ++d)
        for (std::size_t i = 0; i < n; ++i) force_left += masked.force().component(d)[i] != 0.0;
      EXPECT_EQ(force_left, 0u);
      // Completed now and then, and left partial in between (the next step
      // reads the populations only).
      if (step % 2 == 1) {
        masked.complete_macroscopic();
        EXPECT_EQ(differing(masked, full, nullptr), 0u) << threads << " threads, step " << step;
      }
    }
    // The populations were never touched by the choice; a read of the whole
    // fields (state()) completes them.
    const StateArrays sm = masked.state(), sf = full.state();
    ASSERT_EQ(sm.size(), sf.size());
    for (std::size_t a = 0; a < sm.size(); ++a)
      EXPECT_EQ(std::memcmp(sm[a].data, sf[a].data, sm[a].size * sizeof(double)), 0) << sm[a].name;
  }
}

}  // namespace

// Rows of both kinds (lbm/sweep_rows.hpp, walk_row): node 0, blocks of 8 and of
// 4, single nodes (33, 11); whole blocks of 8 with wrap blocks at both ends
// (32, 16).
TEST(NeededMoments, AreTheFullStepsBitsAtAnyThreadCountD2Q9) {
  for (int nx : {33, 32}) {
    Grid<2> g;
    g.cells = {nx, 9};
    expect_needed_moments_exact<D2Q9>(g, Precision::double_);
    expect_needed_moments_exact<D2Q9>(g, Precision::single);
  }
}

TEST(NeededMoments, AreTheFullStepsBitsAtAnyThreadCountD3Q19) {
  for (int nx : {11, 16}) {
    Grid<3> g;
    g.cells = {nx, 7, 6};
    expect_needed_moments_exact<D3Q19>(g, Precision::double_);
    expect_needed_moments_exact<D3Q19>(g, Precision::single);
  }
}

// A full step after partial ones, and total_mass / max_speed, which read
// every node, see the completed fields.
TEST(NeededMoments, WholeFieldReadsComplete) {
  Grid<2> g;
  g.cells = {21, 9};
  const CollisionParams params{CollisionKind::regularized, 0.6, 3.0 / 16};
  Fluid<D2Q9> masked(g, params), full(g, params);
  std::vector<std::uint8_t> needed(g.storage_size(), 0);
  for (int i = 3; i < 8; ++i) needed[g.index(i, 4)] = 1;
  for (int i = 3; i < 8; ++i) {
    masked.force().component(0)[g.index(i, 4)] = full.force().component(0)[g.index(i, 4)] = 1e-3 * i;
  }
  masked.step(Fluid<D2Q9>::ForceAfter::clear, needed);
  full.step(Fluid<D2Q9>::ForceAfter::clear);
  EXPECT_EQ(masked.max_speed(), full.max_speed());
  EXPECT_EQ(masked.total_mass(), full.total_mass());
  masked.step(Fluid<D2Q9>::ForceAfter::clear);
  full.step(Fluid<D2Q9>::ForceAfter::clear);
  EXPECT_EQ(differing(masked, full, nullptr), 0u);
  EXPECT_THROW(masked.step(Fluid<D2Q9>::ForceAfter::clear, std::vector<std::uint8_t>(5, 1)), std::invalid_argument);
}
