#pragma once
// Vortex diagnostics of a node velocity field on the periodic grid, by second-
// order central differences: the vorticity, the Q-criterion
// Q = (|Omega|^2 - |S|^2) / 2 and lambda_2, the middle eigenvalue of
// S^2 + Omega^2 (Jeong & Hussain 1995), with S and Omega the symmetric and
// antisymmetric parts of grad u. Q > 0 and lambda_2 < 0 mark vortex cores.
// Arrays are laid out x-fastest over the interior nodes (no halo).
#include <vector>

#include "core/grid.hpp"

namespace vpump {

struct VortexFields {
  std::vector<double> vorticity;            // 3 per node (2D: only z is nonzero)
  std::vector<double> vorticity_magnitude;  // 1 per node
  std::vector<double> q_criterion;          // 1 per node
  std::vector<double> lambda2;              // 1 per node (3D only; empty in 2D)
};

template <int D>
VortexFields vortex_fields(const VectorField<D>& u);

extern template VortexFields vortex_fields<2>(const VectorField<2>&);
extern template VortexFields vortex_fields<3>(const VectorField<3>&);

}  // namespace vpump
