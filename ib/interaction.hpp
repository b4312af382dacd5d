#pragma once
// Spreading and interpolation (spec/model.md §1):
//   spread:      f(x) += sum_k F_k delta_h(x - X_k) dA_k
//   interpolate: U_k   = sum_x u(x) delta_h(x - X_k) h^D
// They are exact adjoints, <S F, u> h^D = <F, J u>_dA, and spreading conserves
// the total force. Both are deterministic whatever the thread count.
// Interpolation writes one marker per iteration. Spreading is coloured: the
// markers are binned into an even number of slabs along the grid's longest
// axis (the models' structures spread along it, so the slabs share the work),
// each at least a kernel support wide, so the stencils of two slabs of the same parity
// never share a node. The even slabs are spread in parallel, then the odd ones,
// each slab's markers in index order; every node therefore receives its
// contributions in one fixed order, whatever the number of threads.
// `spread_reference` is the plain serial loop over all markers, the test oracle.
//
// The separable weights of every marker are computed once per position
// (Stencils) and shared by the spreading of one step and the interpolation of
// the next, which see the same marker positions.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <utility>
#include <vector>

#include <omp.h>

#include "core/balance.hpp"
#include "core/grid.hpp"
#include "geometry/structure.hpp"
#include "ib/kernels.hpp"

namespace vpump {

/// Four doubles as one vector (GCC's vector extension): a stencil's x row.
using Row4 = double __attribute__((vector_size(4 * sizeof(double))));
inline Row4 load_row(const double* p) {
  Row4 v;
  __builtin_memcpy(&v, p, sizeof v);
  return v;
}
inline void store_row(double* p, const Row4& v) { __builtin_memcpy(p, &v, sizeof v); }

/// The tensor-product stencil of one marker: wrapped node indices and weights per direction.
template <int D>
struct MarkerStencil {
  std::array<std::array<int, max_kernel_support>, D> node{};
  std::array<std::array<double, max_kernel_support>, D> w{};
};

template <int D>
class Stencils {
 public:
  Stencils() = default;
  /// `offset` places the field's node 0 at offset * h (a MAC component sits half a cell off).
  Stencils(const DeltaKernel& kernel, const Grid<D>& grid, const Points<D>& X, std::array<double, D> offset = {}) {
    update(kernel, grid, X, offset);
  }

  void update(const DeltaKernel& kernel, const Grid<D>& grid, const Points<D>& X, std::array<double, D> offset = {}) {
    support_ = kernel.support;
    grid_ = grid;
    stencils_.resize(X.cols());
    const int n = static_cast<int>(X.cols());
    bool moved = prepare_slabs();
    if (kernel.kind == KernelKind::cosine4) {
      update_cosine4(grid, X, offset, moved);
    } else {
#pragma omp parallel for schedule(static) reduction(|| : moved) if (static_cast<std::size_t>(n) >= kParallelMarkers)
      for (int k = 0; k < n; ++k) {
        MarkerStencil<D>& st = stencils_[k];
        for (int d = 0; d < D; ++d) {
          int first = 0;
          kernel.weights(X(d, k) / grid.h - offset[d], first, st.w[d].data());
          for (int a = 0; a < support_; ++a) st.node[d][a] = grid.wrap(first + a, d);
        }
        moved = assign_slab(k) || moved;
      }
    }
    if (moved) sort_slabs();
  }
  [[nodiscard]] int support() const { return support_; }
  /// Number of colouring slabs along the longest axis (even), or 0 if the grid is too thin to colour.
  [[nodiscard]] int slabs() const { return slabs_; }
  /// The markers of slab s, in index order: a pointer to the first and the count.
  [[nodiscard]] std::pair<const int*, int> slab_markers(int s) const {
    return {slab_marker_.data() + slab_start_[s], slab_start_[s + 1] - slab_start_[s]};
  }
  [[nodiscard]] std::size_t size() const { return stencils_.size(); }
  [[nodiscard]] const MarkerStencil<D>& operator[](std::size_t k) const { return stencils_[k]; }
  [[nodiscard]] const Grid<D>& grid() const { return grid_; }
  /// The threads' shares of the loops over these markers whose results do not
  /// depend on them (interpolation), by each thread's speed (core/balance.hpp).
  LoadBalance& balance() const { return balance_; }

  /// Whether marker k's stencil is four nodes in a row along x without a
  /// wrap, so each of its x rows is contiguous in memory (for_each_row).
  [[nodiscard]] bool contiguous_rows(std::size_t k) const {
    const MarkerStencil<D>& st = stencils_[k];
    return support_ == 4 && st.node[0][3] == st.node[0][0] + 3;
  }
  /// For a contiguous_rows(k) stencil: calls visit(base, wy, wz) for every x
  /// row, in for_each_node's order. The row's nodes are base + a and their
  /// weights (w[0][a] * wy) * wz, a = 0..3 (wz = 1 in 2D: the same products).
  template <class Visit>
  void for_each_row(std::size_t k, Visit&& visit) const {
    const MarkerStencil<D>& st = stencils_[k];
    for_each_row_index(k, [&](std::size_t base, int b, int c) { visit(base, st.w[1][b], D == 2 ? 1.0 : st.w[2][c]); });
  }
  /// The same rows as for_each_row, as visit(base, b, c): the row's y and z
  /// weight indices (c = 0 in 2D), for loops over several markers' weights.
  template <class Visit>
  void for_each_row_index(std::size_t k, Visit&& visit) const {
    // The row bases as index(x0, 0, 0) plus y and z offsets, made once per
    // marker: the same indices as grid_.index(x0, y, z) for every row, not
    // one product chain per row.
    const MarkerStencil<D>& st = stencils_[k];
    const std::size_t x0 = grid_.index(st.node[0][0], 0, 0);
    const auto p = grid_.padded();
    const auto sy = static_cast<std::size_t>(p[0]);
    std::array<std::size_t, 4> oy;
    for (int b = 0; b < 4; ++b) oy[b] = x0 + sy * static_cast<std::size_t>(st.node[1][b]);
    if constexpr (D == 2) {
      for (int b = 0; b < 4; ++b) visit(oy[b], b, 0);
    } else {
      const std::size_t sz = sy * static_cast<std::size_t>(p[1]);
      for (int c = 0; c < 4; ++c) {
        const std::size_t oz = sz * static_cast<std::size_t>(st.node[2][c]);
        for (int b = 0; b < 4; ++b) visit(oy[b] + oz, b, c);
      }
    }
  }
  /// Whether markers j and k have contiguous_rows stencils on the same nodes
  /// (the same first node in every direction): their rows are the same rows.
  [[nodiscard]] bool same_rows(std::size_t j, std::size_t k) const {
    if (!contiguous_rows(j)) return false;
    for (int d = 0; d < D; ++d)
      if (stencils_[j].node[d][0] != stencils_[k].node[d][0]) return false;
    return true;
  }
  /// Calls visit(storage index, weight) for every node of marker k, in a fixed order.
  template <class Visit>
  void for_each_node(std::size_t k, Visit&& visit) const {
    const MarkerStencil<D>& st = stencils_[k];
    const int n = support_;
    if constexpr (D == 2) {
      for (int b = 0; b < n; ++b)
        for (int a = 0; a < n; ++a) visit(grid_.index(st.node[0][a], st.node[1][b]), st.w[0][a] * st.w[1][b]);
    } else {
      for (int c = 0; c < n; ++c)
        for (int b = 0; b < n; ++b)
          for (int a = 0; a < n; ++a)
            visit(grid_.index(st.node[0][a], st.node[1][b], st.node[2][c]), st.w[0][a] * st.w[1][b] * st.w[2][c]);
    }
  }

 private:
  /// The cosine kernel's stencils, the same arithmetic as DeltaKernel::weights,
  /// in blocks of markers: the weights of a block are one vectorised loop.
  void update_cosine4(const Grid<D>& grid, const Points<D>& X, const std::array<double, D>& offset, bool& moved) {
    constexpr int block = 64;
    const int n = static_cast<int>(X.cols());
    const int blocks = (n + block - 1) / block;
    bool any = false;
#pragma omp parallel for schedule(static) reduction(|| : any) if (static_cast<std::size_t>(n) >= kParallelMarkers)
    for (int b = 0; b < blocks; ++b) {
      const int k0 = b * block, m = std::min(block, n - k0);
      alignas(64) double r[block * D];
      alignas(64) double w[4][block * D];
      alignas(64) int first[block * D];
      // X is column-major, so the block's coordinates are contiguous: entry
      // i is coordinate i % D of marker k0 + i / D.
      const double* x = X.data() + static_cast<std::ptrdiff_t>(k0) * D;
      const double h = grid.h;
      const int count = m * D;
      alignas(64) double offsets[block * D];  // offset[i % D], spelled out for the vector loop
      for (int i = 0; i < count; ++i) offsets[i] = offset[i % D];
#pragma omp simd
      for (int i = 0; i < count; ++i) {
        const double s = x[i] / h - offsets[i];
        // floor(s - 2) + 1, the floor by truncation and a correction below
        // zero: GCC does not vectorise std::floor under -ftrapping-math.
        const double v = s - 2.0;
        const int t = static_cast<int>(v);
        first[i] = t - (static_cast<double>(t) > v) + 1;
        r[i] = s - first[i];
      }
      for (int j = 0; j < m; ++j)
        for (int d = 0; d < D; ++d) {
          MarkerStencil<D>& st = stencils_[k0 + j];
          const int f = first[j * D + d], len = grid.cells[d];
          if (f >= 0 && f + 3 < len) {
            for (int a = 0; a < 4; ++a) st.node[d][a] = f + a;  // no wrap: the common case
          } else {
            for (int a = 0; a < 4; ++a) st.node[d][a] = grid.wrap(f + a, d);
          }
        }
#pragma omp simd
      for (int i = 0; i < count; ++i) {
        double c = 0.0, sn = 0.0;
        cosine4_cos_sin(r[i], c, sn);
        w[0][i] = 0.25 * (1.0 + c);
        w[1][i] = 0.25 * (1.0 + sn);
        w[2][i] = 0.25 * (1.0 - c);
        w[3][i] = 0.25 * (1.0 - sn);
      }
      for (int j = 0; j < m; ++j) {
        for (int d = 0; d < D; ++d)
          for (int a = 0; a < 4; ++a) stencils_[k0 + j].w[d][a] = w[a][j * D + d];
        any = assign_slab(k0 + j) || any;
      }
    }
    moved = moved || any;
  }

  // The colouring's slabs, kept up to date in three parts: prepare_slabs
  // before the stencils are made, assign_slab for each marker as its stencil
  // is made (in the same parallel loop: no serial pass over the markers), and
  // sort_slabs after, only when a marker changed slab.

  /// Sets the slabs for the grid; returns whether the lists must be sorted
  /// anew whatever the markers do (first call, another grid or marker count).
  bool prepare_slabs() {
    // Slabs of width n / slabs (the last one takes the remainder), at least
    // one support wide. A stencil starting in slab s covers part of s and s + 1
    // only, so an even slab count keeps same-parity slabs apart across the wrap.
    int axis = 0;
    for (int d = 1; d < D; ++d)
      if (grid_.cells[d] > grid_.cells[axis]) axis = d;
    const int n = grid_.cells[axis];
    // At most 32 slabs: enough to balance a few threads, few enough that a
    // small structure (tank2d's 6070 markers) is not swamped by task overhead.
    slabs_ = std::min(n / std::max(support_, 1), 32);
    if (slabs_ % 2) --slabs_;
    if (slabs_ < 2) {
      slabs_ = 0;
      slab_width_ = 0;
      return false;
    }
    const int width = n / slabs_;
    const int markers = static_cast<int>(stencils_.size());
    // The buffers are members: this runs at every marker move, so it allocates
    // only once. Markers move a small fraction of a cell per step, so mostly
    // no marker changes slab, and then the sorted lists stand as they are.
    const bool moved = width != slab_width_ || axis != slab_axis_ || static_cast<int>(slab_of_.size()) != markers ||
                       static_cast<int>(slab_start_.size()) != slabs_ + 1 ||
                       static_cast<int>(slab_of_node_.size()) != n;
    if (moved) {
      slab_of_node_.resize(n);  // the slab of each node along the axis: no division per marker
      for (int i = 0; i < n; ++i) slab_of_node_[i] = std::min(i / width, slabs_ - 1);
      slab_of_.assign(markers, -1);
    }
    slab_width_ = width;
    slab_axis_ = axis;
    return moved;
  }
  /// Marker k's slab from its new stencil; returns whether it changed.
  bool assign_slab(int k) {
    if (slabs_ == 0) return false;
    const int s = slab_of_node_[stencils_[k].node[slab_axis_][0]];
    const bool changed = s != slab_of_[k];
    slab_of_[k] = s;
    return changed;
  }
  /// The markers of each slab in index order (a stable counting sort).
  void sort_slabs() {
    if (slabs_ == 0) return;
    const int markers = static_cast<int>(stencils_.size());
    slab_start_.assign(slabs_ + 1, 0);
    slab_marker_.resize(markers);
    for (int k = 0; k < markers; ++k) ++slab_start_[slab_of_[k] + 1];
    for (int s = 0; s < slabs_; ++s) slab_start_[s + 1] += slab_start_[s];
    fill_.assign(slab_start_.begin(), slab_start_.end() - 1);
    for (int k = 0; k < markers; ++k) slab_marker_[fill_[slab_of_[k]]++] = k;  // stable: index order per slab
  }

  int support_ = 4;
  Grid<D> grid_{};
  std::vector<MarkerStencil<D>> stencils_;
  int slabs_ = 0;
  int slab_width_ = 0, slab_axis_ = 0;  // what the slab lists were sorted for (width 0: none yet)
  std::vector<int> slab_start_, slab_marker_, slab_of_, slab_of_node_, fill_;
  mutable LoadBalance balance_;
};

/// The coloured order (see the top of this file): visit(marker_at, count)
/// for each slab, the even ones in parallel and then the odd ones, where
/// marker_at(i), i < count, is the slab's i-th marker in index order; for a
/// grid too thin to colour, once for all markers in index order.
template <int D, class VisitSlab>
void for_each_slab_coloured(const Stencils<D>& stencils, VisitSlab&& visit) {
  const int slabs = stencils.slabs();
  if (slabs == 0) {
    visit([](int i) { return static_cast<std::size_t>(i); }, static_cast<int>(stencils.size()));
    return;
  }
  // Threads only pay off for large structures: two parallel regions per
  // spread cost more than spreading a few thousand markers (tank2d's 6070,
  // a test membrane). The order is the coloured one either way, so the bits
  // do not depend on the switch.
  const bool parallel = stencils.size() >= kParallelMarkers;
  for (int colour = 0; colour < 2; ++colour) {
#pragma omp parallel for schedule(dynamic, 1) if (parallel)
    for (int pair = 0; pair < slabs / 2; ++pair) {
      const auto [first, count] = stencils.slab_markers(2 * pair + colour);
      visit([first](int i) { return static_cast<std::size_t>(first[i]); }, count);
    }
  }
}

/// Runs spread_one(k) over all markers in the coloured order.
template <int D, class SpreadOne>
void for_each_marker_coloured(const Stencils<D>& stencils, SpreadOne&& spread_one) {
  for_each_slab_coloured(stencils, [&](auto&& marker_at, int count) {
    for (int i = 0; i < count; ++i) spread_one(marker_at(i));
  });
}

/// Spreads marker k's force density F(:, k) measure(k) / h^D onto the D
/// components f; with `mark`, also sets mark[i] = 1 at every node i written.
template <int D>
inline void spread_marker(const Stencils<D>& stencils, const Points<D>& F, const Eigen::VectorXd& measure,
                          double inv_hd, const std::array<double*, D>& f, std::size_t k, std::uint8_t* mark) {
  std::array<double, D> amount{};
  for (int d = 0; d < D; ++d) amount[d] = F(d, k) * measure(k) * inv_hd;
  if (stencils.contiguous_rows(k)) {
    // The same products and sums as below, four contiguous nodes at a time.
    // The component pointers as locals: store_row's memcpy may alias any
    // object, so the caller's array would be read again after every store.
    const std::array<double*, D> fl = f;
    const Row4 wx = load_row(stencils[k].w[0].data());
    stencils.for_each_row(k, [&](std::size_t base, double wy, double wz) {
      const Row4 w = D == 2 ? wx * wy : (wx * wy) * wz;
      for (int d = 0; d < D; ++d) store_row(fl[d] + base, load_row(fl[d] + base) + w * amount[d]);
      if (mark) {
        constexpr std::uint32_t ones = 0x01010101u;
        std::memcpy(mark + base, &ones, sizeof ones);
      }
    });
    return;
  }
  stencils.for_each_node(k, [&](std::size_t idx, double w) {
    for (int d = 0; d < D; ++d) f[d][idx] += w * amount[d];
    if (mark) mark[idx] = 1;
  });
}

/// The longest run of markers spread together (spread_run).
inline constexpr int kMaxRun = 8;

/// Runs spread_run(ks, m) over all markers in the coloured order, the order of
/// for_each_marker_coloured, in runs: m consecutive markers ks[0..m-1] of that
/// order with the same rows (Stencils::same_rows), at most kMaxRun; a marker
/// without contiguous rows is a run of one.
template <int D, class SpreadRun>
void for_each_run_coloured(const Stencils<D>& stencils, SpreadRun&& spread_run) {
  for_each_slab_coloured(stencils, [&](auto&& marker_at, int count) {
    std::array<std::size_t, kMaxRun> ks;
    int m = 0;
    for (int i = 0; i < count; ++i) {
      const std::size_t k = marker_at(i);
      if (m > 0 && (m == kMaxRun || !stencils.same_rows(ks[0], k))) {
        spread_run(ks.data(), m);
        m = 0;
      }
      ks[m++] = k;
    }
    if (m > 0) spread_run(ks.data(), m);
  });
}

/// Spreads m markers ks[0..m-1] with the same rows (Stencils::same_rows)
/// onto C fields at once: every row is loaded and stored once for all of
/// them, and each marker's term added to it in turn, the same products and
/// sums in the same order as spread_marker on each in turn, bit for bit.
/// amount(k, c) is marker k's force density for field c times its measure
/// over h^D. Markers that follow one another along a structure mostly share
/// their stencil's first node (loop3d's at h/2 spacing in runs of 2 on
/// average, tank2d's at h/4 in runs of 4), and one at a time, each marker's
/// loads wait for the stores of the one before.
template <int D, int C, int m, class Amount>
inline void spread_rows(const Stencils<D>& stencils, const std::size_t* ks, const Amount& amount_of,
                        const std::array<double*, C>& f, std::uint8_t* mark) {
  // Locals, the pointers and the amounts: store_row's memcpy may alias any
  // object whose address is known outside, so such arrays would be read
  // again after every store (as slow as no runs at all).
  const std::array<double*, C> fl = f;
  std::array<std::array<double, C>, m> amount;
  std::array<Row4, m> wx;
  std::array<const MarkerStencil<D>*, m> st;
  for (int j = 0; j < m; ++j) {
    for (int d = 0; d < C; ++d) amount[j][d] = amount_of(ks[j], d);
    st[j] = &stencils[ks[j]];
    wx[j] = load_row(st[j]->w[0].data());
  }
  stencils.for_each_row_index(ks[0], [&](std::size_t base, int b, int c) {
    std::array<Row4, m> w;
    for (int j = 0; j < m; ++j) w[j] = D == 2 ? wx[j] * st[j]->w[1][b] : (wx[j] * st[j]->w[1][b]) * st[j]->w[2][c];
    for (int d = 0; d < C; ++d) {
      Row4 row = load_row(fl[d] + base);
      for (int j = 0; j < m; ++j) row = row + w[j] * amount[j][d];
      store_row(fl[d] + base, row);
    }
    if (mark) {
      constexpr std::uint32_t ones = 0x01010101u;
      std::memcpy(mark + base, &ones, sizeof ones);
    }
  });
}

/// spread_rows for a run of m = 1..kMaxRun markers.
template <int D, int C, class Amount>
inline void spread_run(const Stencils<D>& stencils, const std::size_t* ks, int m, const Amount& amount_of,
                       const std::array<double*, C>& f, std::uint8_t* mark) {
  static_assert(kMaxRun == 8);
  switch (m) {
    case 1: spread_rows<D, C, 1>(stencils, ks, amount_of, f, mark); break;
    case 2: spread_rows<D, C, 2>(stencils, ks, amount_of, f, mark); break;
    case 3: spread_rows<D, C, 3>(stencils, ks, amount_of, f, mark); break;
    case 4: spread_rows<D, C, 4>(stencils, ks, amount_of, f, mark); break;
    case 5: spread_rows<D, C, 5>(stencils, ks, amount_of, f, mark); break;
    case 6: spread_rows<D, C, 6>(stencils, ks, amount_of, f, mark); break;
    case 7: spread_rows<D, C, 7>(stencils, ks, amount_of, f, mark); break;
    default: spread_rows<D, C, 8>(stencils, ks, amount_of, f, mark); break;
  }
}

template <int D>
std::array<double*, D> components(VectorField<D>& field) {
  std::array<double*, D> f{};
  for (int d = 0; d < D; ++d) f[d] = field.component(d);
  return f;
}

/// Adds the spread force density of F (force per unit measure) to `force`,
/// coloured and parallel. With `mark` (one byte per storage node), sets
/// mark[i] = 1 at every node of every stencil: where the spreading writes and
/// the interpolation with the same stencils reads (race-free: the colouring).
template <int D>
void spread(const Stencils<D>& stencils, const Points<D>& F, const Eigen::VectorXd& measure, VectorField<D>& force,
            std::uint8_t* mark = nullptr) {
  const double inv_hd = 1.0 / std::pow(force.grid().h, D);
  const auto f = components(force);
  for_each_run_coloured(stencils, [&](const std::size_t* ks, int m) {
    if (!stencils.contiguous_rows(ks[0])) {  // a run of one
      spread_marker<D>(stencils, F, measure, inv_hd, f, ks[0], mark);
      return;
    }
    const auto amount = [&](std::size_t k, int d) { return F(d, k) * measure(k) * inv_hd; };
    spread_run<D, D>(stencils, ks, m, amount, f, mark);
  });
}

/// The plain serial spreading, markers in index order: the oracle of `spread`.
template <int D>
void spread_reference(const Stencils<D>& stencils, const Points<D>& F, const Eigen::VectorXd& measure,
                      VectorField<D>& force) {
  const double inv_hd = 1.0 / std::pow(force.grid().h, D);
  const auto f = components(force);
  for (std::size_t k = 0; k < stencils.size(); ++k) spread_marker<D>(stencils, F, measure, inv_hd, f, k, nullptr);
}

/// U_k = sum_x u(x) delta_h(x - X_k) h^D for every marker.
template <int D>
void interpolate(const Stencils<D>& stencils, const VectorField<D>& velocity, Points<D>& U) {
  U.resize(D, static_cast<Eigen::Index>(stencils.size()));
  std::array<const double*, D> u{};
  for (int d = 0; d < D; ++d) u[d] = velocity.component(d);
  const long markers = static_cast<long>(stencils.size());
  auto one = [&](long k) __attribute__((always_inline)) {
    std::array<double, D> sum{};
    if (stencils.contiguous_rows(k)) {
      // Four partial sums per component, one per x offset, added at the end:
      // four short dependency chains instead of one long one.
      const Row4 wx = load_row(stencils[k].w[0].data());
      std::array<Row4, D> part{};
      stencils.for_each_row(k, [&](std::size_t base, double wy, double wz) {
        const Row4 w = D == 2 ? wx * wy : (wx * wy) * wz;
        for (int d = 0; d < D; ++d) part[d] += w * load_row(u[d] + base);
      });
      for (int d = 0; d < D; ++d) sum[d] = (part[d][0] + part[d][1]) + (part[d][2] + part[d][3]);
    } else {
      stencils.for_each_node(k, [&](std::size_t idx, double w) {
        for (int d = 0; d < D; ++d) sum[d] += w * u[d][idx];
      });
    }
    for (int d = 0; d < D; ++d) U(d, k) = sum[d];
  };
  if (stencils.size() < kParallelMarkers) {
    for (long k = 0; k < markers; ++k) one(k);
    return;
  }
  // Contiguous runs of markers, sized by the threads' speeds: each marker's
  // sums are the same whichever thread makes them.
  LoadBalance& balance = stencils.balance();
  balance.prepare(omp_get_max_threads());
#pragma omp parallel
  {
    const int threads = omp_get_num_threads(), t = omp_get_thread_num();
    const auto start = LoadBalance::Clock::now();
    const auto [first, last] = balance.range(t, threads, markers);
    for (long k = first; k < last; ++k) one(k);
    balance.record(t, threads, last - first, LoadBalance::seconds_since(start));
  }
  balance.update();
}

/// Component a of F spread onto one scalar grid (a MAC component) with its own stencils.
template <int D>
void spread_component(const Stencils<D>& stencils, const Points<D>& F, int a, const Eigen::VectorXd& measure,
                      double* field) {
  const double inv_hd = 1.0 / std::pow(stencils.grid().h, D);
  for_each_run_coloured(stencils, [&](const std::size_t* ks, int m) {
    if (!stencils.contiguous_rows(ks[0])) {  // a run of one
      const double amount = F(a, ks[0]) * measure(ks[0]) * inv_hd;
      stencils.for_each_node(ks[0], [&](std::size_t idx, double w) { field[idx] += w * amount; });
      return;
    }
    // The same products and sums as for_each_node's, four contiguous nodes at a time.
    const auto amount = [&](std::size_t k, int) { return F(a, k) * measure(k) * inv_hd; };
    spread_run<D, 1>(stencils, ks, m, amount, {field}, nullptr);
  });
}

/// U(a, k) = sum_x u(x) delta_h(x - X_k) h^D on one scalar grid.
template <int D>
void interpolate_component(const Stencils<D>& stencils, const double* field, int a, Points<D>& U) {
  // Each marker's sum runs in for_each_node's order, one long chain of
  // dependent additions; so markers go in groups of four whose chains are
  // interleaved, row by row (the same sums, four at a time in flight).
  constexpr int group = 4;
  const int markers = static_cast<int>(stencils.size());
  const int groups = (markers + group - 1) / group;
#pragma omp parallel for schedule(static) if (stencils.size() >= kParallelMarkers)
  for (int g = 0; g < groups; ++g) {
    const int k0 = g * group;
    bool rows = k0 + group <= markers;
    for (int j = 0; rows && j < group; ++j) rows = stencils.contiguous_rows(k0 + j);
    if (rows) {
      std::array<double, group> sum{};
      std::array<Row4, group> wx;
      for (int j = 0; j < group; ++j) wx[j] = load_row(stencils[k0 + j].w[0].data());
      for (int c = 0; c < (D == 3 ? 4 : 1); ++c)
        for (int b = 0; b < 4; ++b)
          for (int j = 0; j < group; ++j) {
            const MarkerStencil<D>& st = stencils[k0 + j];
            std::size_t base;
            Row4 w;
            if constexpr (D == 2) {
              base = stencils.grid().index(st.node[0][0], st.node[1][b]);
              w = wx[j] * st.w[1][b];
            } else {
              base = stencils.grid().index(st.node[0][0], st.node[1][b], st.node[2][c]);
              w = (wx[j] * st.w[1][b]) * st.w[2][c];
            }
            for (int i = 0; i < 4; ++i) sum[j] += w[i] * field[base + i];
          }
      for (int j = 0; j < group; ++j) U(a, k0 + j) = sum[j];
      continue;
    }
    for (int k = k0; k < std::min(k0 + group, markers); ++k) {
      double sum = 0.0;
      stencils.for_each_node(k, [&](std::size_t idx, double w) { sum += w * field[idx]; });
      U(a, k) = sum;
    }
  }
}

/// Stencils of the D components of a staggered (MAC) field: component a sits at
/// x_a = i h and x_c = (i + 1/2) h for c != a.
template <int D>
struct MacStencils {
  std::array<Stencils<D>, D> component;
  void update(const DeltaKernel& kernel, const Grid<D>& grid, const Points<D>& X) {
    for (int a = 0; a < D; ++a) {
      std::array<double, D> offset{};
      for (int c = 0; c < D; ++c) offset[c] = c == a ? 0.0 : 0.5;
      component[a].update(kernel, grid, X, offset);
    }
  }
};

template <int D>
void spread(const MacStencils<D>& st, const Points<D>& F, const Eigen::VectorXd& measure, VectorField<D>& force) {
  for (int a = 0; a < D; ++a) spread_component(st.component[a], F, a, measure, force.component(a));
}

template <int D>
void interpolate(const MacStencils<D>& st, const VectorField<D>& velocity, Points<D>& U) {
  U.resize(D, static_cast<Eigen::Index>(st.component[0].size()));
  for (int a = 0; a < D; ++a) interpolate_component(st.component[a], velocity.component(a), a, U);
}

/// Position-based forms: build the stencils, then spread or interpolate.
template <int D>
void spread(const DeltaKernel& kernel, const Points<D>& X, const Points<D>& F, const Eigen::VectorXd& measure,
            VectorField<D>& force) {
  spread(Stencils<D>(kernel, force.grid(), X), F, measure, force);
}

template <int D>
void interpolate(const DeltaKernel& kernel, const VectorField<D>& velocity, const Points<D>& X, Points<D>& U) {
  interpolate(Stencils<D>(kernel, velocity.grid(), X), velocity, U);
}

}  // namespace vpump
