#pragma once
// A non-uniform start for the LBM kernel tests, so that every moment and every
// population differs from the rest state.
#include <cmath>
#include <cstddef>

#include "lbm/fluid.hpp"

namespace vpump::lbm::test_support {

/// Initialises `fluid` at equilibrium with a smooth, non-uniform density and velocity.
template <class L>
void start_nonuniform(Fluid<L>& fluid) {
  constexpr int D = L::D;
  const Grid<D>& g = fluid.grid();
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
}

}  // namespace vpump::lbm::test_support
