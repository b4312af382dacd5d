// Spreading and interpolation are exact adjoints and spreading conserves force.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>
#include <random>

#include <omp.h>

#include "ib/interaction.hpp"

using namespace vpump;

namespace {
template <int D>
Grid<D> test_grid() {
  Grid<D> g;
  for (int d = 0; d < D; ++d) g.cells[d] = 12 + 4 * d;
  g.h = 0.3;
  return g;
}

template <int D>
void check_adjoint(const std::string& kernel_name) {
  const Grid<D> g = test_grid<D>();
  const DeltaKernel kernel = make_kernel(kernel_name);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  const int n = 50;
  Points<D> X(D, n), F(D, n);
  Eigen::VectorXd dA(n);
  for (int k = 0; k < n; ++k) {
    for (int d = 0; d < D; ++d) {
      X(d, k) = uni(rng) * g.cells[d] * g.h;  // including near the periodic seam
      F(d, k) = uni(rng) - 0.5;
    }
    dA(k) = 0.01 + uni(rng) * 0.02;
  }
  VectorField<D> u(g), f(g);
  for (int d = 0; d < D; ++d)
    for (std::size_t i = 0; i < g.storage_size(); ++i) u.component(d)[i] = uni(rng) - 0.5;
  spread(kernel, X, F, dA, f);
  Points<D> U;
  interpolate(kernel, u, X, U);
  double grid_side = 0.0, marker_side = 0.0;
  const double hd = std::pow(g.h, D);
  for (int d = 0; d < D; ++d) {
    for (std::size_t i = 0; i < g.storage_size(); ++i) grid_side += f.component(d)[i] * u.component(d)[i] * hd;
    double total_grid = 0.0;
    for (std::size_t i = 0; i < g.storage_size(); ++i) total_grid += f.component(d)[i] * hd;
    const double total_markers = (F.row(d).transpose().array() * dA.array()).sum();
    EXPECT_NEAR(total_grid, total_markers, 1e-14) << "force conservation, component " << d;
  }
  for (int k = 0; k < n; ++k)
    for (int d = 0; d < D; ++d) marker_side += F(d, k) * U(d, k) * dA(k);
  EXPECT_NEAR(grid_side, marker_side, 1e-14 * std::max(1.0, std::abs(marker_side))) << kernel_name;
}
}  // namespace

TEST(Interaction, SpreadAndInterpolateAreAdjointIn2D) {
  for (const auto& k : kernel_names()) check_adjoint<2>(k);
}

TEST(Interaction, SpreadAndInterpolateAreAdjointIn3D) {
  for (const auto& k : kernel_names()) check_adjoint<3>(k);
}

TEST(Interaction, InterpolationIsExactForConstantsAndLinearKernelForLinears) {
  const Grid<2> g = test_grid<2>();
  VectorField<2> u(g);
  for (int j = 0; j < g.cells[1]; ++j)
    for (int i = 0; i < g.cells[0]; ++i) {
      u.component(0)[g.index(i, j)] = 2.5;
      u.component(1)[g.index(i, j)] = 1.0 + 0.5 * i * g.h;  // linear in x
    }
  Points<2> X(2, 1), U;
  X << 1.37, 2.01;
  for (const auto& name : kernel_names()) {
    interpolate(make_kernel(name), u, X, U);
    EXPECT_NEAR(U(0, 0), 2.5, 1e-14) << name;
    if (name != "cosine4") EXPECT_NEAR(U(1, 0), 1.0 + 0.5 * 1.37, 1e-13) << name;
  }
}

TEST(Interaction, MacSpreadAndInterpolateAreAdjoint) {
  // The staggered components: each with its own offset stencils.
  const Grid<2> g = test_grid<2>();
  const DeltaKernel kernel = make_kernel("cosine4");
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  const int n = 40;
  Points<2> X(2, n), F(2, n), U;
  Eigen::VectorXd dA(n);
  for (int k = 0; k < n; ++k) {
    X(0, k) = uni(rng) * g.cells[0] * g.h;
    X(1, k) = uni(rng) * g.cells[1] * g.h;
    F(0, k) = uni(rng) - 0.5;
    F(1, k) = uni(rng) - 0.5;
    dA(k) = 0.02;
  }
  VectorField<2> u(g), f(g);
  for (int d = 0; d < 2; ++d)
    for (std::size_t i = 0; i < g.storage_size(); ++i) u.component(d)[i] = uni(rng) - 0.5;
  MacStencils<2> st;
  st.update(kernel, g, X);
  spread(st, F, dA, f);
  interpolate(st, u, U);
  double grid_side = 0.0, marker_side = 0.0;
  for (int d = 0; d < 2; ++d)
    for (std::size_t i = 0; i < g.storage_size(); ++i) grid_side += f.component(d)[i] * u.component(d)[i] * g.h * g.h;
  for (int k = 0; k < n; ++k) marker_side += (F(0, k) * U(0, k) + F(1, k) * U(1, k)) * dA(k);
  EXPECT_NEAR(grid_side, marker_side, 1e-14);
  // A constant field interpolates to itself on the shifted grids too.
  VectorField<2> c(g, 1.5);
  interpolate(st, c, U);
  EXPECT_NEAR(U.minCoeff(), 1.5, 1e-14);
  EXPECT_NEAR(U.maxCoeff(), 1.5, 1e-14);
}

namespace {
/// `markers` markers anywhere in the box, forces in [-1/2, 1/2), measures in [0.01, 0.03).
template <int D>
void random_markers(const Grid<D>& g, int markers, std::mt19937& rng, Points<D>& X, Points<D>& F,
                    Eigen::VectorXd& dA) {
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  X.resize(D, markers);
  F.resize(D, markers);
  dA.resize(markers);
  for (int k = 0; k < markers; ++k) {
    for (int d = 0; d < D; ++d) {
      X(d, k) = uni(rng) * g.cells[d] * g.h;
      F(d, k) = uni(rng) - 0.5;
    }
    dA(k) = 0.01 + uni(rng) * 0.02;
  }
}

/// Coloured parallel spreading against the serial oracle: equal to rounding
/// (the same sums in another order: each node gets at most markers * 16
/// (2D) or 64 (3D) terms of size |F| dA / h^D, so the difference is a few ulps
/// of the largest node value), and bitwise the same on 1, 2 and 3 threads.
template <int D>
void check_coloured_spread(std::array<int, D> cells, int markers) {
  Grid<D> g;
  g.cells = cells;
  g.h = 0.25;
  const DeltaKernel kernel = make_kernel("cosine4");
  std::mt19937 rng(11);
  Points<D> X, F;
  Eigen::VectorXd dA;
  random_markers(g, markers, rng, X, F, dA);  // every slab, the seams included
  const Stencils<D> st(kernel, g, X);
  ASSERT_GE(st.slabs(), 2);
  ASSERT_EQ(st.slabs() % 2, 0);
  VectorField<D> plain(g), one(g), two(g), three(g);
  spread_reference(st, F, dA, plain);
  omp_set_num_threads(1);
  spread(st, F, dA, one);
  omp_set_num_threads(2);
  spread(st, F, dA, two);
  omp_set_num_threads(3);  // more threads than a colour has slab pairs in 3D: some get none
  spread(st, F, dA, three);
  omp_set_num_threads(2);
  double worst = 0.0, largest = 0.0;
  for (int d = 0; d < D; ++d)
    for (std::size_t i = 0; i < g.storage_size(); ++i) {
      worst = std::max(worst, std::abs(one.component(d)[i] - plain.component(d)[i]));
      largest = std::max(largest, std::abs(plain.component(d)[i]));
      ASSERT_EQ(one.component(d)[i], two.component(d)[i]) << "component " << d << " node " << i;
      ASSERT_EQ(one.component(d)[i], three.component(d)[i]) << "component " << d << " node " << i << ", 3 threads";
    }
  EXPECT_GT(largest, 0.0);
  EXPECT_LE(worst, 1e-13 * largest);
}
}  // namespace

TEST(Interaction, ColouredSpreadMatchesTheSerialOneAndIgnoresTheThreadCount2D) {
  check_coloured_spread<2>({42, 22}, 20000);  // slabs along x: 10, the last one 6 wide; above the threshold for threads
}

TEST(Interaction, ColouredSpreadMatchesTheSerialOneAndIgnoresTheThreadCount3D) {
  check_coloured_spread<3>({12, 10, 17}, 20000);  // slabs along z: 4, the last one 5 wide
}

// Stencils are made in blocks of markers, the cosine kernel's by one vector
// loop per block (Cosine4::block_weights); they must be exactly the
// per-marker weights of DeltaKernel::weights, and within 1e-15 of phi (for
// the cosine kernel, libm's cosine), for markers anywhere, in blocks that
// are full and a last one that is not; for every kernel.
TEST(Interaction, BlockedStencilsEqualThePerMarkerWeights) {
  Grid<3> g;
  g.cells = {16, 12, 10};
  g.h = 0.3;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-2.0, 6.0);
  Points<3> X(3, 64 * 3 + 17);
  for (Eigen::Index k = 0; k < X.cols(); ++k)
    for (int d = 0; d < 3; ++d) X(d, k) = u(rng);
  for (const auto& name : kernel_names()) {
    const DeltaKernel kernel = make_kernel(name);
    const std::array<double, 3> offset{0.5, 0.0, 0.25};
    const Stencils<3> st(kernel, g, X, offset);
    double worst = 0.0;
    for (Eigen::Index k = 0; k < X.cols(); ++k)
      for (int d = 0; d < 3; ++d) {
        const double s = X(d, k) / g.h - offset[d];
        int first = 0;
        double w[max_kernel_support];
        kernel.weights(s, first, w);
        for (int a = 0; a < kernel.support; ++a) {
          EXPECT_EQ(st[k].node[d][a], g.wrap(first + a, d)) << name;
          EXPECT_EQ(st[k].w[d][a], w[a]) << name << " marker " << k << " direction " << d;
          worst = std::max(worst, std::abs(w[a] - kernel.phi(s - (first + a))));
        }
      }
    EXPECT_LT(worst, 1e-15) << name;
  }
}

namespace {
/// The MAC component loops (rows of four, interpolation in groups of four
/// markers) against for_each_node's per-node loops: the same products and
/// sums in the same order, so the same bits. Markers over the whole box, so
/// that some stencils wrap in x (the per-node path) and groups mix both.
template <int D>
void check_mac_row_paths(std::array<int, D> cells, int markers) {
  Grid<D> g;
  g.cells = cells;
  g.h = 0.25;
  const DeltaKernel kernel = make_kernel("cosine4");
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  Points<D> X, F, U;
  Eigen::VectorXd dA;
  random_markers(g, markers, rng, X, F, dA);
  VectorField<D> u(g), f(g), f_ref(g);
  for (int d = 0; d < D; ++d)
    for (std::size_t i = 0; i < g.storage_size(); ++i) u.component(d)[i] = uni(rng) - 0.5;
  MacStencils<D> st;
  st.update(kernel, g, X);
  spread(st, F, dA, f);
  interpolate(st, u, U);
  int wrapped = 0;
  const double inv_hd = 1.0 / std::pow(g.h, D);
  for (int a = 0; a < D; ++a) {
    const Stencils<D>& s = st.component[a];
    double* field = f_ref.component(a);
    for (int k = 0; k < markers; ++k) wrapped += !s.contiguous_rows(k);
    for_each_marker_coloured(s, [&](std::size_t k) {
      const double amount = F(a, k) * dA(k) * inv_hd;
      s.for_each_node(k, [&](std::size_t idx, double w) { field[idx] += w * amount; });
    });
  }
  for (int a = 0; a < D; ++a) {
    double largest = 0.0;
    for (std::size_t i = 0; i < g.storage_size(); ++i) {
      ASSERT_EQ(f.component(a)[i], f_ref.component(a)[i]) << "component " << a << " node " << i;
      largest = std::max(largest, std::abs(f_ref.component(a)[i]));
    }
    EXPECT_GT(largest, 0.0);
  }
  for (int a = 0; a < D; ++a) {
    const Stencils<D>& s = st.component[a];
    for (int k = 0; k < markers; ++k) {
      double sum = 0.0;
      s.for_each_node(k, [&](std::size_t idx, double w) { sum += w * u.component(a)[idx]; });
      ASSERT_EQ(U(a, k), sum) << "component " << a << " marker " << k;
    }
  }
  EXPECT_GT(wrapped, 0);                 // the per-node path ran
  EXPECT_LT(wrapped, D * markers / 2);   // and mostly the rows
}
}  // namespace

TEST(Interaction, MacRowLoopsMatchThePerNodeLoops2D) { check_mac_row_paths<2>({24, 14}, 203); }

TEST(Interaction, MacRowLoopsMatchThePerNodeLoops3D) { check_mac_row_paths<3>({16, 10, 12}, 150); }

namespace {
/// Stencils::update keeps its slab lists while no marker changes slab and
/// re-sorts them when one does: either way the spreading equals that of
/// stencils built afresh for the same positions, bit for bit. `axis` is the
/// grid's longest, along which the slabs lie and the markers move.
template <int D>
void check_stencils_updated_in_place(std::array<int, D> cells, int axis, int markers, const char* kernel_name) {
  Grid<D> g;
  g.cells = cells;
  g.h = 0.5;
  const DeltaKernel kernel = make_kernel(kernel_name);
  std::mt19937 rng(23);
  Points<D> X, F;
  Eigen::VectorXd dA;
  random_markers(g, markers, rng, X, F, dA);
  Stencils<D> reused(kernel, g, X);
  ASSERT_GE(reused.slabs(), 2);
  // Small moves (no slab change for most steps), then a large one (many change).
  for (const double move : {1e-3, 1e-3, 0.3 * g.h, 1e-3, 4.0 * g.h}) {
    X.row(axis).array() += move;
    reused.update(kernel, g, X);
    const Stencils<D> fresh(kernel, g, X);
    VectorField<D> a(g), b(g);
    spread(reused, F, dA, a);
    spread(fresh, F, dA, b);
    for (int d = 0; d < D; ++d)
      for (std::size_t i = 0; i < g.storage_size(); ++i)
        ASSERT_EQ(a.component(d)[i], b.component(d)[i]) << "move " << move << " component " << d << " node " << i;
  }
}
}  // namespace

TEST(Interaction, StencilsUpdatedInPlaceEqualFreshOnesAsMarkersMove) {
  check_stencils_updated_in_place<2>({40, 12}, 0, 300, "cosine4");
  check_stencils_updated_in_place<2>({40, 12}, 0, 300, "peskin4");  // the generic kernel loop
}

TEST(Interaction, StencilsUpdatedInPlaceEqualFreshOnesAtAnyThreadCount) {
  // Above kParallelMarkers: the slabs are found in the parallel stencil loops.
  for (int threads : {1, 2, 3}) {
    omp_set_num_threads(threads);
    check_stencils_updated_in_place<3>({10, 12, 24}, 2, 20000, "cosine4");
    check_stencils_updated_in_place<3>({10, 12, 24}, 2, 20000, "peskin4");
  }
  omp_set_num_threads(2);
}

namespace {
/// Markers along circles at h/8 spacing (so that runs of markers with the
/// same rows reach kMaxRun and stop at it): concentric ones in x-y (in 3D at
/// several heights, wavy in z), enough for the threaded loops; one around
/// the periodic seam x = 0 (stencils that wrap: runs of one); and a few
/// random markers.
template <int D>
void curve_markers(const Grid<D>& g, std::mt19937& rng, Points<D>& X, Points<D>& F, Eigen::VectorXd& dA) {
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  const double lx = g.cells[0] * g.h, ly = g.cells[1] * g.h, lz = D == 3 ? g.cells[D - 1] * g.h : 0.0;
  std::vector<std::array<double, D>> p;
  auto circle = [&](double cx, double r, double z) {
    const int n = static_cast<int>(2.0 * std::numbers::pi * r / (g.h / 8.0));
    for (int i = 0; i < n; ++i) {
      const double t = 2.0 * std::numbers::pi * i / n;
      std::array<double, D> x{};
      x[0] = std::fmod(cx + r * std::cos(t) + lx, lx);
      x[1] = 0.5 * ly + r * std::sin(t);
      if constexpr (D == 3) x[2] = z + 0.1 * r * std::sin(2.0 * t);
      p.push_back(x);
    }
  };
  const double rmax = 0.45 * std::min(lx, ly);
  for (int level = 0; level < (D == 3 ? 4 : 1); ++level)
    for (double r = 0.2 * rmax; r < rmax; r += 0.5 * g.h) circle(0.5 * lx, r, (level + 0.5) * lz / 4.0);
  circle(0.0, 0.5 * rmax, 0.5 * lz);
  for (int i = 0; i < 50; ++i) {
    std::array<double, D> x{};
    for (int d = 0; d < D; ++d) x[d] = uni(rng) * g.cells[d] * g.h;
    p.push_back(x);
  }
  const int markers = static_cast<int>(p.size());
  X.resize(D, markers);
  F.resize(D, markers);
  dA.resize(markers);
  for (int k = 0; k < markers; ++k) {
    for (int d = 0; d < D; ++d) {
      X(d, k) = p[k][d];
      F(d, k) = uni(rng) - 0.5;
    }
    dA(k) = 0.01 + uni(rng) * 0.02;
  }
}

/// The spreading in runs of markers with the same rows (spread_run) against
/// the same markers one at a time in the same coloured order
/// (for_each_marker_coloured with spread_marker, and for_each_node for a MAC
/// component): the same terms in the same order at every node, so the same
/// bits; and mark_stencil_nodes marks every stencil's nodes; on 1 and 2 threads.
template <int D>
void check_spread_runs(std::array<int, D> cells) {
  Grid<D> g;
  g.cells = cells;
  g.h = 0.25;
  const DeltaKernel kernel = make_kernel("cosine4");
  std::mt19937 rng(23);
  Points<D> X, F;
  Eigen::VectorXd dA;
  curve_markers(g, rng, X, F, dA);
  ASSERT_GE(static_cast<std::size_t>(X.cols()), kParallelMarkers);  // the threaded loops run
  const Stencils<D> st(kernel, g, X);
  ASSERT_GE(st.slabs(), 2);
  // The runs: full ones, shorter ones and single markers (the seam's);
  // counted on one thread (the walk is parallel on more).
  omp_set_num_threads(1);
  int full = 0, partial = 0, single = 0, covered = 0;
  for_each_run_coloured(st, [&](const std::size_t* ks, int m) {
    for (int j = 1; j < m; ++j) ASSERT_TRUE(st.same_rows(ks[0], ks[j]));
    full += m == kMaxRun;
    partial += m > 1 && m < kMaxRun;
    single += m == 1;
    covered += m;
  });
  EXPECT_EQ(covered, X.cols());
  EXPECT_GT(full, 0);
  EXPECT_GT(partial, 0);
  EXPECT_GT(single, 0);

  const double inv_hd = 1.0 / std::pow(g.h, D);
  VectorField<D> ref(g);
  std::vector<std::uint8_t> ref_mark(g.storage_size(), 0);
  const auto fr = components(ref);
  for_each_marker_coloured(st, [&](std::size_t k) { spread_marker<D>(st, F, dA, inv_hd, fr, k); });
  for (std::size_t k = 0; k < st.size(); ++k) st.for_each_node(k, [&](std::size_t idx, double) { ref_mark[idx] = 1; });
  MacStencils<D> mac;
  mac.update(kernel, g, X);
  VectorField<D> mac_ref(g);
  for (int a = 0; a < D; ++a)
    for_each_marker_coloured(mac.component[a], [&](std::size_t k) {
      const double amount = F(a, k) * dA(k) * inv_hd;
      mac.component[a].for_each_node(k, [&](std::size_t idx, double w) { mac_ref.component(a)[idx] += w * amount; });
    });
  for (int threads : {1, 2}) {
    omp_set_num_threads(threads);
    VectorField<D> f(g), mac_f(g);
    std::vector<std::uint8_t> mark(g.storage_size(), 0);
    mark_stencil_nodes(st, mark.data());
    spread(st, F, dA, f);
    spread(mac, F, dA, mac_f);
    ASSERT_EQ(mark, ref_mark) << threads << " threads";
    double largest = 0.0;
    for (int d = 0; d < D; ++d)
      for (std::size_t i = 0; i < g.storage_size(); ++i) {
        ASSERT_EQ(f.component(d)[i], ref.component(d)[i]) << "component " << d << " node " << i << ", " << threads;
        ASSERT_EQ(mac_f.component(d)[i], mac_ref.component(d)[i]) << "MAC component " << d << " node " << i;
        largest = std::max(largest, std::abs(ref.component(d)[i]));
      }
    EXPECT_GT(largest, 0.0);
  }
  omp_set_num_threads(2);
}
}  // namespace

TEST(Interaction, SpreadInRunsEqualsOneMarkerAtATimeAtAnyThreadCount2D) { check_spread_runs<2>({64, 48}); }

TEST(Interaction, SpreadInRunsEqualsOneMarkerAtATimeAtAnyThreadCount3D) { check_spread_runs<3>({32, 40, 16}); }

namespace {
/// mark_stencil_nodes and spread_and_mark mark exactly the nodes of the
/// stencils (for_each_node's, whatever their weight), on 1 and 2 threads,
/// adding to what the mask held, and spread_and_mark spreads as spread does;
/// the spreading writes no node outside them, and the interpolation reads
/// none (a NaN there would reach U).
template <int D>
void check_marked_nodes(std::array<int, D> cells, const char* kernel_name) {
  Grid<D> g;
  g.cells = cells;
  g.h = 0.25;
  std::mt19937 rng(31);
  Points<D> X, F;
  Eigen::VectorXd dA;
  curve_markers(g, rng, X, F, dA);  // runs of the same rows, and stencils that wrap
  const Stencils<D> st(make_kernel(kernel_name), g, X);
  std::vector<std::uint8_t> nodes(g.storage_size(), 0);
  for (std::size_t k = 0; k < st.size(); ++k) st.for_each_node(k, [&](std::size_t idx, double) { nodes[idx] = 1; });
  std::size_t free = 0;  // a node off the stencils, marked before
  while (nodes[free]) ++free;
  std::vector<std::uint8_t> expected = nodes;
  expected[free] = 1;
  for (int threads : {1, 2}) {
    omp_set_num_threads(threads);
    std::vector<std::uint8_t> mask(g.storage_size(), 0);
    mask[free] = 1;
    mark_stencil_nodes(st, mask.data());
    ASSERT_EQ(mask, expected) << kernel_name << ", " << threads << " threads";
    // spread_and_mark: the same mask, and the same force as spread, bit for bit.
    std::vector<std::uint8_t> spread_mask(g.storage_size(), 0);
    spread_mask[free] = 1;
    VectorField<D> alone(g), marking(g);
    spread(st, F, dA, alone);
    spread_and_mark(st, F, dA, marking, spread_mask.data());
    ASSERT_EQ(spread_mask, expected) << kernel_name << ", " << threads << " threads: spread_and_mark's mask";
    for (int d = 0; d < D; ++d)
      ASSERT_EQ(0, std::memcmp(alone.component(d), marking.component(d), g.storage_size() * sizeof(double)))
          << kernel_name << ": spread_and_mark's force differs from spread's";
  }
  omp_set_num_threads(2);
  VectorField<D> f(g), u(g);
  spread(st, F, dA, f);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::size_t inside = 0;
  for (int d = 0; d < D; ++d)
    for (std::size_t i = 0; i < g.storage_size(); ++i) {
      if (!nodes[i]) ASSERT_EQ(f.component(d)[i], 0.0) << kernel_name << ": spread wrote node " << i << " unmarked";
      u.component(d)[i] = nodes[i] ? 1.0 : nan;
      inside += nodes[i];
    }
  EXPECT_GT(inside, 0u);
  EXPECT_LT(inside, D * g.storage_size());
  Points<D> U;
  interpolate(st, u, U);
  for (Eigen::Index k = 0; k < U.cols(); ++k)
    for (int d = 0; d < D; ++d) ASSERT_NEAR(U(d, k), 1.0, 1e-14) << kernel_name << ": interpolation read an unmarked node";
}
}  // namespace

TEST(Interaction, MarkedNodesAreTheStencilsNodes2D) {
  for (const auto& name : kernel_names()) check_marked_nodes<2>({64, 48}, name.c_str());
}

TEST(Interaction, MarkedNodesAreTheStencilsNodes3D) {
  for (const auto& name : kernel_names()) check_marked_nodes<3>({32, 40, 16}, name.c_str());
}
