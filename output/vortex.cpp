#include "output/vortex.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>

namespace vpump {

template <int D>
VortexFields vortex_fields(const VectorField<D>& u) {
  const Grid<D>& g = u.grid();
  const std::size_t n = g.size();
  VortexFields out;
  out.vorticity.assign(3 * n, 0.0);
  out.vorticity_magnitude.assign(n, 0.0);
  out.q_criterion.assign(n, 0.0);
  if constexpr (D == 3) out.lambda2.assign(n, 0.0);
  const int nz = D == 3 ? g.cells[2] : 1;
  const double inv2h = 0.5 / g.h;
#pragma omp parallel for schedule(static)
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < g.cells[1]; ++j)
      for (int i = 0; i < g.cells[0]; ++i) {
        // G(a, b) = d u_a / d x_b
        Eigen::Matrix3d G = Eigen::Matrix3d::Zero();
        const int p[3] = {i, j, k};
        for (int b = 0; b < D; ++b) {
          int up[3] = {i, j, k}, dn[3] = {i, j, k};
          up[b] = g.wrap(p[b] + 1, b);
          dn[b] = g.wrap(p[b] - 1, b);
          const std::size_t iu = g.index(up[0], up[1], up[2]), id = g.index(dn[0], dn[1], dn[2]);
          for (int a = 0; a < D; ++a) G(a, b) = (u.component(a)[iu] - u.component(a)[id]) * inv2h;
        }
        const Eigen::Matrix3d S = 0.5 * (G + G.transpose()), W = 0.5 * (G - G.transpose());
        const std::size_t o = static_cast<std::size_t>(i) +
                              static_cast<std::size_t>(g.cells[0]) * (j + static_cast<std::size_t>(g.cells[1]) * k);
        const Eigen::Vector3d w(G(2, 1) - G(1, 2), G(0, 2) - G(2, 0), G(1, 0) - G(0, 1));
        for (int a = 0; a < 3; ++a) out.vorticity[3 * o + a] = w[a];
        out.vorticity_magnitude[o] = w.norm();
        out.q_criterion[o] = 0.5 * (W.squaredNorm() - S.squaredNorm());
        if constexpr (D == 3) {
          const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(S * S + W * W, Eigen::EigenvaluesOnly);
          out.lambda2[o] = eig.eigenvalues()[1];  // ascending
        }
      }
  return out;
}

template VortexFields vortex_fields<2>(const VectorField<2>&);
template VortexFields vortex_fields<3>(const VectorField<3>&);

}  // namespace vpump
