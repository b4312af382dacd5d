// Lattice-Boltzmann fluid: push collide-stream and the macroscopic sweep.
// Each destination node is written by exactly one source, so the OpenMP
// loops give the same bits whatever the thread count.
#include "lbm/fluid.hpp"

#include <cmath>

#include "core/error.hpp"
#include "lbm/node.hpp"

namespace vpump::lbm {

CollisionKind collision_from_name(const std::string& name, const std::string& key) {
  if (name == "bgk") return CollisionKind::bgk;
  if (name == "trt") return CollisionKind::trt;
  if (name == "regularized") return CollisionKind::regularized;
  throw InputError(key + " = '" + name + "' is unknown; accepted: bgk, trt, regularized");
}

std::string collision_name(CollisionKind kind) {
  switch (kind) {
    case CollisionKind::bgk: return "bgk";
    case CollisionKind::trt: return "trt";
    case CollisionKind::regularized: return "regularized";
  }
  return "?";
}

bool compiled_with_fma() {
#ifdef __FMA__
  return true;
#else
  return false;
#endif
}

template <class L>
Fluid<L>::Fluid(const Grid<D>& grid, CollisionParams collision)
    : grid_(grid),
      collision_(collision),
      stride_(padded_stride(grid.storage_size())),
      f_(Q * stride_, 0.0),
      f_next_(Q * stride_, 0.0),
      force_(grid),
      rho_(grid, 1.0),
      u_(grid) {
  initialize_at_rest();
}

template <class L>
void Fluid<L>::initialize_at_rest() {
  ScalarField<D> rho(grid_, 1.0);
  VectorField<D> u(grid_, 0.0);
  initialize(rho, u);
}

namespace {
template <int D>
struct Extent {
  int nx, ny, nz;
  explicit Extent(const Grid<D>& g) : nx(g.cells[0]), ny(g.cells[1]), nz(D == 3 ? g.cells[D - 1] : 1) {}
};
}  // namespace

template <class L>
void Fluid<L>::initialize(const ScalarField<D>& rho, const VectorField<D>& u) {
  force_.fill(0.0);
  const Extent<D> e(grid_);
  for (int k = 0; k < e.nz; ++k)
    for (int j = 0; j < e.ny; ++j)
      for (int i = 0; i < e.nx; ++i) {
        const std::size_t idx = grid_.index(i, j, k);
        std::array<double, 3> v{};
        for (int d = 0; d < D; ++d) v[d] = u.component(d)[idx];
        std::array<double, Q> feq;
        equilibrium<L>(rho.component(0)[idx], v, feq);
        _Pragma("GCC unroll 19") for (int q = 0; q < Q; ++q) f_[q * stride_ + idx] = feq[q];
      }
  update_macroscopic();
}

template <class L>
void Fluid<L>::population_pointers(std::array<const double*, Q>& src, std::array<double*, Q>& dst) {
  for (int q = 0; q < Q; ++q) {
    src[q] = f_.data() + q * stride_;
    dst[q] = f_next_.data() + q * stride_;
  }
}

template <class L>
auto Fluid<L>::destination_rows(int j, int k) const -> std::array<std::size_t, Q> {
  std::array<std::size_t, Q> dest_row{};
  for (int q = 0; q < Q; ++q) {
    const int jj = grid_.wrap(j + L::c[q][1], 1);
    const int kk = D == 3 ? grid_.wrap(k + L::c[q][2], D - 1) : 0;
    dest_row[q] = grid_.index(0, jj, kk);
  }
  return dest_row;
}

template <class L>
template <class C>
void Fluid<L>::collide_stream_reference_with(const C& collision) {
  const Extent<D> e(grid_);
  const int rows = e.ny * e.nz;
  std::array<const double*, D> force{};
  for (int d = 0; d < D; ++d) force[d] = force_.component(d);
  std::array<const double*, Q> src{};
  std::array<double*, Q> dst{};
  population_pointers(src, dst);
#pragma omp parallel for schedule(static)
  for (int row = 0; row < rows; ++row) {
    const int j = row % e.ny, k = row / e.ny;
    // x is contiguous, so only the first and last node of a row wrap in x.
    const std::array<std::size_t, Q> dest_row = destination_rows(j, k);
    const std::size_t base = grid_.index(0, j, k);
    // One node: gather its populations, collide, push them to the neighbours.
    auto node = [&](int i, bool edge) __attribute__((always_inline)) {
      const std::size_t idx = base + i;
      std::array<double, Q> f;
      NodeMoments m;
      double rho = 0.0;
      std::array<double, 3> mom{};
      _Pragma("GCC unroll 19") for (int q = 0; q < Q; ++q) {
        f[q] = src[q][idx];
        rho += f[q];
        for (int d = 0; d < D; ++d) mom[d] += cr<L>[q][d] * f[q];
      }
      m.rho = rho;
      for (int d = 0; d < D; ++d) {
        m.F[d] = force[d][idx];
        m.u[d] = (mom[d] + 0.5 * m.F[d]) / rho;
      }
      collision.template apply<L>(f, m);
      _Pragma("GCC unroll 19") for (int q = 0; q < Q; ++q) {
        const int ii = edge ? grid_.wrap(i + L::c[q][0], 0) : i + L::c[q][0];
        dst[q][dest_row[q] + ii] = f[q];
      }
    };
    node(0, true);
    // The interior of the row: contiguous loads and stores, vectorised across nodes.
#pragma omp simd
    for (int i = 1; i < e.nx - 1; ++i) node(i, false);
    if (e.nx > 1) node(e.nx - 1, true);
  }
  std::swap(f_, f_next_);
}

template <class L>
void Fluid<L>::collide_stream_reference() {
  switch (collision_.kind) {
    case CollisionKind::bgk: collide_stream_reference_with(BGK{collision_.tau}); break;
    case CollisionKind::trt: collide_stream_reference_with(TRT{collision_.tau, collision_.trt_magic}); break;
    case CollisionKind::regularized: collide_stream_reference_with(Regularized{collision_.tau}); break;
  }
}

// flatten: every lattice sum of lbm/node.hpp is inlined, so the compile-time
// zeros fold away (an out-of-line lambda per sum would keep them as calls).
template <class L>
template <class C>
__attribute__((flatten)) void Fluid<L>::collide_stream_with(const C& collision) {
  using node::Vec;
  constexpr int W = node::kLanes;
  const Extent<D> e(grid_);
  const int rows = e.ny * e.nz;
  std::array<const double*, 3> force{};
  for (int d = 0; d < D; ++d) force[d] = force_.component(d);
  std::array<const double*, Q> src{};
  std::array<double*, Q> dst{};
  population_pointers(src, dst);
#pragma omp parallel for schedule(static)
  for (int row = 0; row < rows; ++row) {
    const int j = row % e.ny, k = row / e.ny;
    const std::array<std::size_t, Q> dest_row = destination_rows(j, k);
    const std::size_t base = grid_.index(0, j, k);
    // One node at a time, with the x wrap: the row's two end nodes and the remainder.
    auto scalar_node = [&](int i) {
      const std::size_t idx = base + i;
      std::array<double, Q> f;
      node::unroll<Q>([&](auto q) { f[q] = src[q][idx]; });
      std::array<double, 3> F{};
      for (int d = 0; d < D; ++d) F[d] = force[d][idx];
      node::Moments<double> m;
      node::moments<L>(f, F, m);
      collision.template apply<L>(f, m);
      node::unroll<Q>([&](auto q) { dst[q][dest_row[q] + grid_.wrap(i + L::c[q][0], 0)] = f[q]; });
    };
    scalar_node(0);
    int i = 1;
    // W interior nodes per pass: contiguous loads and stores, no wrap.
    for (; i + W <= e.nx - 1; i += W) {
      const std::size_t idx = base + i;
      std::array<Vec, Q> f;
      node::unroll<Q>([&](auto q) { __builtin_memcpy(&f[q], src[q] + idx, sizeof(Vec)); });
      std::array<Vec, 3> F{};
      for (int d = 0; d < D; ++d) __builtin_memcpy(&F[d], force[d] + idx, sizeof(Vec));
      node::Moments<Vec> m;
      node::moments<L>(f, F, m);
      collision.template apply<L>(f, m);
      node::unroll<Q>([&](auto q) { __builtin_memcpy(dst[q] + dest_row[q] + i + L::c[q][0], &f[q], sizeof(Vec)); });
    }
    for (; i < e.nx; ++i) scalar_node(i);
  }
  std::swap(f_, f_next_);
}

template <class L>
void Fluid<L>::collide_stream() {
  switch (collision_.kind) {
    case CollisionKind::bgk: collide_stream_with(node::BGK{collision_.tau}); break;
    case CollisionKind::trt: collide_stream_with(node::TRT{collision_.tau, collision_.trt_magic}); break;
    case CollisionKind::regularized: collide_stream_with(node::Regularized{collision_.tau}); break;
  }
}

template <class L>
void Fluid<L>::update_macroscopic() {
  const Extent<D> e(grid_);
  const int rows = e.ny * e.nz;
  double* rho_out = rho_.component(0);
#pragma omp parallel for schedule(static)
  for (int row = 0; row < rows; ++row) {
    const int j = row % e.ny, k = row / e.ny;
    for (int i = 0; i < e.nx; ++i) {
      const std::size_t idx = grid_.index(i, j, k);
      double rho = 0.0;
      std::array<double, 3> mom{};
      _Pragma("GCC unroll 19") for (int q = 0; q < Q; ++q) {
        const double fq = f_[q * stride_ + idx];
        rho += fq;
        for (int d = 0; d < D; ++d) mom[d] += cr<L>[q][d] * fq;
      }
      rho_out[idx] = rho;
      for (int d = 0; d < D; ++d) u_.component(d)[idx] = (mom[d] + 0.5 * force_.component(d)[idx]) / rho;
    }
  }
}

template <class L>
double Fluid<L>::total_mass() const {
  // Row sums in parallel, then a serial sum of the rows: a fixed order.
  const Extent<D> e(grid_);
  const int rows = e.ny * e.nz;
  std::vector<double> row_sum(rows, 0.0);
  const double* rho = rho_.component(0);
#pragma omp parallel for schedule(static)
  for (int row = 0; row < rows; ++row) {
    const int j = row % e.ny, k = row / e.ny;
    double s = 0.0;
    for (int i = 0; i < e.nx; ++i) s += rho[grid_.index(i, j, k)];
    row_sum[row] = s;
  }
  double total = 0.0;
  for (double s : row_sum) total += s;
  return total;
}

template <class L>
double Fluid<L>::max_speed() const {
  const Extent<D> e(grid_);
  const int rows = e.ny * e.nz;
  double vmax = 0.0;
#pragma omp parallel for schedule(static) reduction(max : vmax)
  for (int row = 0; row < rows; ++row) {
    const int j = row % e.ny, k = row / e.ny;
    for (int i = 0; i < e.nx; ++i) {
      const std::size_t idx = grid_.index(i, j, k);
      double s2 = 0.0;
      for (int d = 0; d < D; ++d) s2 += u_.component(d)[idx] * u_.component(d)[idx];
      // NaN compares false; report it as infinite so guards see it.
      vmax = std::isfinite(s2) ? std::max(vmax, s2) : INFINITY;
    }
  }
  return std::sqrt(vmax);
}

template class Fluid<D2Q9>;
template class Fluid<D3Q19>;

}  // namespace vpump::lbm
