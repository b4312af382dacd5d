#pragma once
// What the fast sweeps (lbm/aa_sweep.hpp, lbm/moments_sweep.hpp) share: the
// storage conversion of a population, and how they walk a row of x in vector
// blocks. The arrays they work on are the fluid's (lbm/storage.hpp).
//
// Specialised for the machine: a row is taken in blocks of several nodes,
// one vector operation per value (lbm/node.hpp), and rows of whole 8-node
// blocks start on a 64-byte line (core/grid.hpp), so each block is one line
// per array; their loads shifted one node along x are two aligned loads
// rotated into one (load_rotated) instead of one load across two lines.
// Every node gets the same arithmetic whichever block holds it (the lanes are
// independent and the kernels are compiled without contraction).
#include <array>
#include <cstddef>
#include <type_traits>

#include "core/grid.hpp"
#include "lbm/node.hpp"

namespace vpump::lbm::fast {

template <int D>
struct Extent {
  int nx, ny, nz;
  explicit Extent(const Grid<D>& g) : nx(g.cells[0]), ny(g.cells[1]), nz(D == 3 ? g.cells[D - 1] : 1) {}
};

/// Storage index of x = 0 in the row each population q streams to from the
/// row (j, k): the row (j + c_qy, k + c_qz), periodic.
template <class L>
std::array<std::size_t, L::Q> destination_rows(const Grid<L::D>& grid, int j, int k) {
  std::array<std::size_t, L::Q> dest_row{};
  for (int q = 0; q < L::Q; ++q) {
    const int jj = grid.wrap(j + L::c[q][1], 1);
    const int kk = L::D == 3 ? grid.wrap(k + L::c[q][2], L::D - 1) : 0;
    dest_row[q] = grid.index(0, jj, kk);
  }
  return dest_row;
}

/// Population q of a block (T = double or a vector) stored as S at p: f_q
/// itself (double storage), or f_q - w_q rounded to float (single storage,
/// widened back exactly: g + w_q in double has room for every bit of both).
template <class L, int q, class T, class S>
inline __attribute__((always_inline)) T load_population(const S* p) {
  T v = node::load_as<T>(p);
  if constexpr (std::is_same_v<S, float>) v += L::w[q];
  return v;
}
template <class L, int q, class T, class S>
inline __attribute__((always_inline)) void store_population(S* p, const T& v) {
  if constexpr (std::is_same_v<S, float>) node::store_as(p, T(v - L::w[q]));
  else node::store_as(p, v);
}

/// Whether walk_row takes a row of nx nodes in whole Wide-node blocks only
/// (the rows whose shifted populations load_rotated and aligned_odd_row read).
template <int Wide>
constexpr bool whole_block_row(int nx) {
  return nx % Wide == 0 && nx >= 2 * Wide;
}

/// Walks a row of nx nodes as the fast sweeps do, calling
/// body.operator()<T>(i) for the block of nodes that starts at i, with T =
/// double or a vector of doubles. Rows of whole Wide-node vectors (the
/// models' and the benchmarks' grids) go in Wide-node blocks only; they start
/// on a 64-byte line (core/grid.hpp), so every block is one line per array.
/// Their first and last blocks reach across the periodic edge where the
/// sweep reads or writes x +- 1: such callers read them with load_rotated
/// (the odd sweep's rows of whole blocks go through aligned_odd_row). Other
/// rows: node 0 alone (its neighbours wrap in x), blocks of Wide and then of
/// 4 interior nodes as vectors, the rest alone. Every node gets the same
/// arithmetic whichever block holds it.
template <int Wide, class Body>
inline __attribute__((always_inline)) void walk_row(int nx, Body&& body) {
  using Vec = node::VecW<Wide>;
  if (whole_block_row<Wide>(nx)) {
    for (int i = 0; i < nx; i += Wide) body.template operator()<Vec>(i);
    return;
  }
  body.template operator()<double>(0);
  int i = 1;
  if constexpr (Wide > 4)
    for (; i + Wide <= nx - 1; i += Wide) body.template operator()<Vec>(i);
  for (; i + 4 <= nx - 1; i += 4) body.template operator()<node::VecW<4>>(i);
  for (; i < nx; ++i) body.template operator()<double>(i);
}

/// x index of the block at i shifted by dx: wrapped for one node (the row's
/// ends), plain for a vector block (interior; see load_rotated).
template <class T, int D>
inline __attribute__((always_inline)) int x_at(const Grid<D>& grid, int i, int dx) {
  if constexpr (std::is_same_v<T, double>) return grid.wrap(i + dx, 0);
  else return i + dx;
}

/// Population q of the vector block at i of a row of whole blocks, read dx
/// nodes along x in `row` (its x = 0): a shifted load as two aligned loads
/// rotated into one (core/simd.hpp), instead of one load across two lines.
/// before, after: the blocks next to i (across the periodic edge at the
/// row's ends).
template <class L, int q, class T, class S>
inline __attribute__((always_inline)) T load_rotated_from(const S* row, int i, int dx, int before, int after) {
  if (dx < 0) return node::rotate_in_last(load_population<L, q, T>(row + i), load_population<L, q, T>(row + before));
  if (dx > 0) return node::rotate_in_first(load_population<L, q, T>(row + i), load_population<L, q, T>(row + after));
  return load_population<L, q, T>(row + i);
}

/// The same for a block anywhere in the row.
template <class L, int q, class T, class S>
inline __attribute__((always_inline)) T load_rotated(const Grid<L::D>& grid, const S* row, int i, int dx) {
  constexpr int W = node::kLanes<T>;
  const int nx = grid.cells[0];
  return load_rotated_from<L, q, T>(row, i, dx, i == 0 ? nx - W : i - W, i == nx - W ? 0 : i + W);
}

}  // namespace vpump::lbm::fast
