#pragma once
// Spreading (docs/model.md, the IB interaction):
//   f(x) += sum_k F_k delta_h(x - X_k) dA_k
// the exact adjoint of interpolation (ib/interpolate.hpp), conserving the
// total force. Deterministic whatever the thread count: the markers go in
// the colouring's order (ib/stencils.hpp), so every node receives its
// contributions in one fixed order. `spread_reference` is the plain serial
// loop over all markers, the test oracle.
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "ib/stencils.hpp"

namespace vpump {

/// Spreads marker k's force density F(:, k) measure(k) / h^D onto the D components f.
template <int D>
inline void spread_marker(const Stencils<D>& stencils, const Points<D>& F, const Eigen::VectorXd& measure,
                          double inv_hd, const std::array<double*, D>& f, std::size_t k) {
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
    });
    return;
  }
  stencils.for_each_node(k, [&](std::size_t idx, double w) {
    for (int d = 0; d < D; ++d) f[d][idx] += w * amount[d];
  });
}

/// Spreads m markers ks[0..m-1] with the same rows (Stencils::same_rows)
/// onto C fields at once: every row is loaded and stored once for all of
/// them, and each marker's term added to it in turn, the same products and
/// sums in the same order as spread_marker on each in turn, bit for bit.
/// amount(k, c) is marker k's force density for field c times its measure
/// over h^D. With `mask`, mask[i] = 1 at every node written (spread_and_mark),
/// in the same row loop. Markers that follow one another along a structure mostly share
/// their stencil's first node (loop3d's at h/2 spacing in runs of 2 on
/// average, tank2d's at h/4 in runs of 4), and one at a time, each marker's
/// loads wait for the stores of the one before.
template <int D, int C, int m, class Amount>
inline void spread_rows(const Stencils<D>& stencils, const std::size_t* ks, const Amount& amount_of,
                        const std::array<double*, C>& f, std::uint8_t* mask) {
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
    if (mask) {
      constexpr std::uint32_t ones = 0x01010101u;  // the row's four nodes
      std::memcpy(mask + base, &ones, sizeof ones);
    }
  });
}

/// spread_rows for a run of m = 1..kMaxRun markers.
template <int D, int C, class Amount>
inline void spread_run(const Stencils<D>& stencils, const std::size_t* ks, int m, const Amount& amount_of,
                       const std::array<double*, C>& f, std::uint8_t* mask = nullptr) {
  static_assert(kMaxRun == 8);
  switch (m) {
    case 1: spread_rows<D, C, 1>(stencils, ks, amount_of, f, mask); break;
    case 2: spread_rows<D, C, 2>(stencils, ks, amount_of, f, mask); break;
    case 3: spread_rows<D, C, 3>(stencils, ks, amount_of, f, mask); break;
    case 4: spread_rows<D, C, 4>(stencils, ks, amount_of, f, mask); break;
    case 5: spread_rows<D, C, 5>(stencils, ks, amount_of, f, mask); break;
    case 6: spread_rows<D, C, 6>(stencils, ks, amount_of, f, mask); break;
    case 7: spread_rows<D, C, 7>(stencils, ks, amount_of, f, mask); break;
    default: spread_rows<D, C, 8>(stencils, ks, amount_of, f, mask); break;
  }
}

template <int D>
std::array<double*, D> components(VectorField<D>& field) {
  std::array<double*, D> f{};
  for (int d = 0; d < D; ++d) f[d] = field.component(d);
  return f;
}

namespace detail {
/// spread() and spread_and_mark(): the coloured runs of markers, each
/// spread, and with `mask` its nodes marked in the same loop over its rows.
template <int D>
void spread_coloured(const Stencils<D>& stencils, const Points<D>& F, const Eigen::VectorXd& measure,
                     VectorField<D>& force, std::uint8_t* mask) {
  const double inv_hd = 1.0 / std::pow(force.grid().h, D);
  const auto f = components(force);
  for_each_run_coloured(stencils, [&](const std::size_t* ks, int m) {
    if (!stencils.contiguous_rows(ks[0])) {  // a run of one
      spread_marker<D>(stencils, F, measure, inv_hd, f, ks[0]);
      if (mask) stencils.for_each_node(ks[0], [&](std::size_t idx, double) { mask[idx] = 1; });
      return;
    }
    const auto amount = [&](std::size_t k, int d) { return F(d, k) * measure(k) * inv_hd; };
    spread_run<D, D>(stencils, ks, m, amount, f, mask);
  });
}
}  // namespace detail

/// Adds the spread force density of F (force per unit measure) to `force`,
/// coloured and parallel.
template <int D>
void spread(const Stencils<D>& stencils, const Points<D>& F, const Eigen::VectorXd& measure, VectorField<D>& force) {
  detail::spread_coloured(stencils, F, measure, force, nullptr);
}

/// spread(), and mask[i] = 1 at every node it writes (mark_stencil_nodes'
/// mask), in the same pass over the stencils: for a fluid that makes its
/// moments only at the nodes the next interpolation reads, which are these.
/// One pass, because a second one over a large structure's stencils costs a
/// good part of the spreading itself.
template <int D>
void spread_and_mark(const Stencils<D>& stencils, const Points<D>& F, const Eigen::VectorXd& measure,
                     VectorField<D>& force, std::uint8_t* mask) {
  detail::spread_coloured(stencils, F, measure, force, mask);
}

/// The plain serial spreading, markers in index order: the oracle of `spread`.
template <int D>
void spread_reference(const Stencils<D>& stencils, const Points<D>& F, const Eigen::VectorXd& measure,
                      VectorField<D>& force) {
  const double inv_hd = 1.0 / std::pow(force.grid().h, D);
  const auto f = components(force);
  for (std::size_t k = 0; k < stencils.size(); ++k) spread_marker<D>(stencils, F, measure, inv_hd, f, k);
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
    spread_run<D, 1>(stencils, ks, m, amount, {field});
  });
}

/// F spread onto the D components of a staggered (MAC) field, each with its own stencils.
template <int D>
void spread(const MacStencils<D>& st, const Points<D>& F, const Eigen::VectorXd& measure, VectorField<D>& force) {
  for (int a = 0; a < D; ++a) spread_component(st.component[a], F, a, measure, force.component(a));
}

/// The position-based form: build the stencils, then spread.
template <int D>
void spread(const DeltaKernel& kernel, const Points<D>& X, const Points<D>& F, const Eigen::VectorXd& measure,
            VectorField<D>& force) {
  spread(Stencils<D>(kernel, force.grid(), X), F, measure, force);
}

}  // namespace vpump
