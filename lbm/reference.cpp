// The plain step of lbm/reference.hpp. Compiled, as the fast kernels are,
// without contraction of a * b + c into fused multiply-adds
// (lbm/CMakeLists.txt): each value is the one its expression spells.
#include "lbm/reference.hpp"

namespace vpump::lbm::reference {

namespace {
/// rho = sum_q f_q and the Guo velocity u = (sum_q f_q c_q + F/2) / rho of
/// one node with force density F.
template <class L>
inline NodeMoments node_moments(const std::array<double, L::Q>& f, const std::array<double, 3>& F) {
  NodeMoments m;
  double rho = 0.0;
  std::array<double, 3> mom{};
  for (int q = 0; q < L::Q; ++q) {
    rho += f[q];
    for (int d = 0; d < L::D; ++d) mom[d] += cr<L>[q][d] * f[q];
  }
  m.rho = rho;
  for (int d = 0; d < L::D; ++d) {
    m.F[d] = F[d];
    m.u[d] = (mom[d] + 0.5 * F[d]) / rho;
  }
  return m;
}

}  // namespace

template <class L, class C>
void collide_stream(const Grid<L::D>& grid, const C& collision, const VectorField<L::D>& force, const double* f,
                    double* f_next, std::size_t stride) {
  constexpr int D = L::D, Q = L::Q;
  const int nx = grid.cells[0], ny = grid.cells[1], nz = D == 3 ? grid.cells[D - 1] : 1;
#pragma omp parallel for schedule(static)
  for (int row = 0; row < ny * nz; ++row) {
    const int j = row % ny, k = row / ny;
    // Storage index of x = 0 in the row each population streams to.
    std::array<std::size_t, Q> to_row{};
    for (int q = 0; q < Q; ++q)
      to_row[q] = grid.index(0, grid.wrap(j + L::c[q][1], 1), D == 3 ? grid.wrap(k + L::c[q][2], D - 1) : 0);
    // One node: gather its populations, collide, push each to x + c_q.
    auto node = [&](int i, bool wraps_in_x) __attribute__((always_inline)) {
      const std::size_t idx = grid.index(i, j, k);
      std::array<double, Q> fx;
      _Pragma("GCC unroll 19") for (int q = 0; q < Q; ++q) fx[q] = f[q * stride + idx];
      std::array<double, 3> F{};
      for (int d = 0; d < D; ++d) F[d] = force.component(d)[idx];
      collision.template apply<L>(fx, node_moments<L>(fx, F));
      _Pragma("GCC unroll 19") for (int q = 0; q < Q; ++q) {
        const int x = wraps_in_x ? grid.wrap(i + L::c[q][0], 0) : i + L::c[q][0];
        f_next[q * stride + to_row[q] + x] = fx[q];
      }
    };
    // Only a row's first and last node reach across the periodic edge in x;
    // the interior's loads and stores are contiguous, vectorised across nodes.
    node(0, true);
#pragma omp simd
    for (int i = 1; i < nx - 1; ++i) node(i, false);
    if (nx > 1) node(nx - 1, true);
  }
}

template <class L>
void moments(const Grid<L::D>& grid, const VectorField<L::D>& force, const double* f, std::size_t stride,
             ScalarField<L::D>& rho, VectorField<L::D>& u) {
  constexpr int D = L::D, Q = L::Q;
  const int nx = grid.cells[0], ny = grid.cells[1], nz = D == 3 ? grid.cells[D - 1] : 1;
#pragma omp parallel for schedule(static)
  for (int row = 0; row < ny * nz; ++row) {
    const int j = row % ny, k = row / ny;
    for (int i = 0; i < nx; ++i) {
      const std::size_t idx = grid.index(i, j, k);
      std::array<double, Q> fx;
      for (int q = 0; q < Q; ++q) fx[q] = f[q * stride + idx];
      std::array<double, 3> F{};
      for (int d = 0; d < D; ++d) F[d] = force.component(d)[idx];
      const NodeMoments m = node_moments<L>(fx, F);
      rho.component(0)[idx] = m.rho;
      for (int d = 0; d < D; ++d) u.component(d)[idx] = m.u[d];
    }
  }
}

#define VPUMP_REFERENCE_FOR(L)                                                                                     \
  template void collide_stream<L, BGK>(const Grid<L::D>&, const BGK&, const VectorField<L::D>&, const double*,     \
                                       double*, std::size_t);                                                      \
  template void collide_stream<L, TRT>(const Grid<L::D>&, const TRT&, const VectorField<L::D>&, const double*,     \
                                       double*, std::size_t);                                                      \
  template void collide_stream<L, Regularized>(const Grid<L::D>&, const Regularized&, const VectorField<L::D>&,    \
                                               const double*, double*, std::size_t);                               \
  template void moments<L>(const Grid<L::D>&, const VectorField<L::D>&, const double*, std::size_t,                \
                           ScalarField<L::D>&, VectorField<L::D>&);
VPUMP_REFERENCE_FOR(D2Q9)
VPUMP_REFERENCE_FOR(D3Q19)
#undef VPUMP_REFERENCE_FOR

}  // namespace vpump::lbm::reference
