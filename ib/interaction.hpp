#pragma once
// Spreading and interpolation (spec/model.md §1):
//   spread:      f(x) += sum_k F_k delta_h(x - X_k) dA_k
//   interpolate: U_k   = sum_x u(x) delta_h(x - X_k) h^D
// They are exact adjoints, <S F, u> h^D = <F, J u>_dA, and spreading conserves
// the total force. Both are deterministic whatever the thread count: spreading
// runs markers in a fixed order, interpolation writes one marker per iteration.
#include <array>

#include "core/grid.hpp"
#include "geometry/structure.hpp"
#include "ib/kernels.hpp"

namespace vpump {

/// The tensor-product stencil of one marker: first node and weights per direction.
template <int D>
struct MarkerStencil {
  std::array<int, D> first{};
  std::array<std::array<double, max_kernel_support>, D> w{};

  MarkerStencil(const DeltaKernel& kernel, const Grid<D>& grid, const auto& x) {
    for (int d = 0; d < D; ++d) kernel.weights(x[d] / grid.h, first[d], w[d].data());
  }
};

/// Adds the spread force density of F (force per unit measure) to `force`.
template <int D>
void spread(const DeltaKernel& kernel, const Points<D>& X, const Points<D>& F, const Eigen::VectorXd& measure,
            VectorField<D>& force) {
  const Grid<D>& g = force.grid();
  const int n = kernel.support;
  const double inv_hd = 1.0 / std::pow(g.h, D);
  std::array<double*, D> f{};
  for (int d = 0; d < D; ++d) f[d] = force.component(d);
  for (int k = 0; k < X.cols(); ++k) {
    const MarkerStencil<D> st(kernel, g, X.col(k));
    std::array<double, D> amount{};
    for (int d = 0; d < D; ++d) amount[d] = F(d, k) * measure(k) * inv_hd;
    if constexpr (D == 2) {
      for (int b = 0; b < n; ++b) {
        const int j = g.wrap(st.first[1] + b, 1);
        for (int a = 0; a < n; ++a) {
          const std::size_t idx = g.index(g.wrap(st.first[0] + a, 0), j);
          const double w = st.w[0][a] * st.w[1][b];
          for (int d = 0; d < D; ++d) f[d][idx] += w * amount[d];
        }
      }
    } else {
      for (int c = 0; c < n; ++c) {
        const int kk = g.wrap(st.first[2] + c, 2);
        for (int b = 0; b < n; ++b) {
          const int j = g.wrap(st.first[1] + b, 1);
          for (int a = 0; a < n; ++a) {
            const std::size_t idx = g.index(g.wrap(st.first[0] + a, 0), j, kk);
            const double w = st.w[0][a] * st.w[1][b] * st.w[2][c];
            for (int d = 0; d < D; ++d) f[d][idx] += w * amount[d];
          }
        }
      }
    }
  }
}

/// U_k = sum_x u(x) delta_h(x - X_k) h^D for every marker.
template <int D>
void interpolate(const DeltaKernel& kernel, const VectorField<D>& velocity, const Points<D>& X, Points<D>& U) {
  const Grid<D>& g = velocity.grid();
  const int n = kernel.support;
  U.resize(D, X.cols());
  std::array<const double*, D> u{};
  for (int d = 0; d < D; ++d) u[d] = velocity.component(d);
  const int markers = static_cast<int>(X.cols());
#pragma omp parallel for schedule(static)
  for (int k = 0; k < markers; ++k) {
    const MarkerStencil<D> st(kernel, g, X.col(k));
    std::array<double, D> sum{};
    if constexpr (D == 2) {
      for (int b = 0; b < n; ++b) {
        const int j = g.wrap(st.first[1] + b, 1);
        for (int a = 0; a < n; ++a) {
          const std::size_t idx = g.index(g.wrap(st.first[0] + a, 0), j);
          const double w = st.w[0][a] * st.w[1][b];
          for (int d = 0; d < D; ++d) sum[d] += w * u[d][idx];
        }
      }
    } else {
      for (int c = 0; c < n; ++c) {
        const int kk = g.wrap(st.first[2] + c, 2);
        for (int b = 0; b < n; ++b) {
          const int j = g.wrap(st.first[1] + b, 1);
          for (int a = 0; a < n; ++a) {
            const std::size_t idx = g.index(g.wrap(st.first[0] + a, 0), j, kk);
            const double w = st.w[0][a] * st.w[1][b] * st.w[2][c];
            for (int d = 0; d < D; ++d) sum[d] += w * u[d][idx];
          }
        }
      }
    }
    for (int d = 0; d < D; ++d) U(d, k) = sum[d];
  }
}

}  // namespace vpump
