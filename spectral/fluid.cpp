// Spectral MAC fluid: see fluid.hpp for the discretisation.
#include "spectral/fluid.hpp"

#include <fftw3.h>

#include <cmath>
#include <fmt/format.h>
#include <numbers>
#include <stdexcept>

namespace vpump::spectral {

namespace {
using cplx = std::complex<double>;

/// Node loops and periodic neighbours on a halo-free grid, x fastest.
template <int D>
struct Lattice {
  std::array<int, 3> n{1, 1, 1};
  explicit Lattice(const Grid<D>& g) {
    for (int d = 0; d < D; ++d) n[d] = g.cells[d];
  }
  [[nodiscard]] std::size_t index(int i, int j, int k) const {
    return static_cast<std::size_t>(i) + static_cast<std::size_t>(n[0]) * (j + static_cast<std::size_t>(n[1]) * k);
  }
  [[nodiscard]] static int wrap(int i, int len) { return i < 0 ? i + len : (i >= len ? i - len : i); }
  /// Index of (i, j, k) shifted by s along direction d.
  [[nodiscard]] std::size_t shifted(std::array<int, 3> p, int d, int s) const {
    p[d] = wrap(p[d] + s, n[d]);
    return index(p[0], p[1], p[2]);
  }
  [[nodiscard]] std::size_t shifted2(std::array<int, 3> p, int d, int s, int e, int t) const {
    p[d] = wrap(p[d] + s, n[d]);
    p[e] = wrap(p[e] + t, n[e]);
    return index(p[0], p[1], p[2]);
  }
};
}  // namespace

template <int D>
struct Fluid<D>::Plans {
  fftw_plan forward = nullptr;
  fftw_plan inverse = nullptr;
  ~Plans() {
    if (forward) fftw_destroy_plan(forward);
    if (inverse) fftw_destroy_plan(inverse);
  }
};

template <int D>
Fluid<D>::Fluid(const Grid<D>& grid, double rho, double nu, double dt)
    : grid_(grid), rho_(rho), nu_(nu), dt_(dt), plans_(std::make_unique<Plans>()) {
  if (grid.halo != 0) throw std::logic_error("spectral::Fluid: the grid must have no halo");
  for (int d = 0; d < D; ++d)
    if (grid.cells[d] < 2 || grid.cells[d] % 2 != 0)
      throw std::invalid_argument(fmt::format("spectral fluid: cell counts must be even (direction {} has {})", d,
                                              grid.cells[d]));
  u_ = VectorField<D>(grid);
  u_half_ = VectorField<D>(grid);
  u_next_ = VectorField<D>(grid);
  rhs_ = VectorField<D>(grid);
  adv_ = VectorField<D>(grid);
  pressure_ = ScalarField<D>(grid);

  // FFTW's dimensions are slowest-first; x is our fastest index.
  std::array<int, D> dims{};
  for (int d = 0; d < D; ++d) dims[d] = grid.cells[D - 1 - d];
  const int nxh = grid.cells[0] / 2 + 1;
  modes_ = static_cast<std::size_t>(nxh);
  for (int d = 1; d < D; ++d) modes_ *= static_cast<std::size_t>(grid.cells[d]);
  for (int d = 0; d < D; ++d) {
    u_hat_[d].assign(modes_, 0.0);
    work_hat_[d].assign(modes_, 0.0);
    rhat_[d].assign(modes_, 0.0);
    shift_[d].resize(modes_);
  }
  phi_hat_.assign(modes_, 0.0);
  lap_.resize(modes_);

  // Plans are made once, with FFTW_ESTIMATE so that every run makes the same
  // plan (bitwise-reproducible results), and FFTW_UNALIGNED so that any field's
  // components can be transformed with the new-array interface.
  std::vector<double> real(grid.storage_size());
  std::vector<cplx> spec(modes_);
  const unsigned flags = FFTW_ESTIMATE | FFTW_UNALIGNED;
  plans_->forward = fftw_plan_dft_r2c(D, dims.data(), real.data(), reinterpret_cast<fftw_complex*>(spec.data()), flags);
  plans_->inverse = fftw_plan_dft_c2r(D, dims.data(), reinterpret_cast<fftw_complex*>(spec.data()), real.data(), flags);
  if (!plans_->forward || !plans_->inverse) throw std::runtime_error("FFTW could not plan the transforms");

  for (std::size_t m = 0; m < modes_; ++m) {
    std::array<int, D> k{};
    std::size_t rest = m;
    k[0] = static_cast<int>(rest % nxh);
    rest /= nxh;
    for (int d = 1; d < D; ++d) {
      k[d] = static_cast<int>(rest % grid.cells[d]);
      rest /= grid.cells[d];
    }
    for (int d = 0; d < D; ++d) shift_[d][m] = std::polar(1.0, 2.0 * std::numbers::pi * k[d] / grid.cells[d]);
    lap_[m] = laplacian_symbol(k);
  }
}

template <int D>
Fluid<D>::~Fluid() = default;

template <int D>
double Fluid<D>::laplacian_symbol(const std::array<int, D>& k) const {
  double s = 0.0;
  for (int d = 0; d < D; ++d) {
    const double half = std::sin(std::numbers::pi * k[d] / grid_.cells[d]);
    s += half * half;
  }
  return -4.0 * s / (grid_.h * grid_.h);
}

template <int D>
void Fluid<D>::forward(const VectorField<D>& in, std::vector<cplx>* out) {
  // One component per thread: for small grids this beats FFTW's own threads.
#pragma omp parallel for schedule(static)
  for (int d = 0; d < D; ++d)
    fftw_execute_dft_r2c(plans_->forward, const_cast<double*>(in.component(d)),
                         reinterpret_cast<fftw_complex*>(out[d].data()));
}

template <int D>
void Fluid<D>::inverse(std::vector<cplx>* in, VectorField<D>& out, bool keep_input) {
  // c2r overwrites its input, so unless the caller gives it up it works on the scratch spectra.
  const double norm = 1.0 / static_cast<double>(grid_.size());
#pragma omp parallel for schedule(static)
  for (int d = 0; d < D; ++d) {
    std::vector<cplx>* spectrum = &in[d];
    if (keep_input) {
      work_hat_[d] = in[d];
      spectrum = &work_hat_[d];
    }
    fftw_execute_dft_c2r(plans_->inverse, reinterpret_cast<fftw_complex*>(spectrum->data()), out.component(d));
    double* o = out.component(d);
    for (std::size_t i = 0; i < grid_.size(); ++i) o[i] *= norm;
  }
}

template <int D>
void Fluid<D>::advection_reference(const VectorField<D>& u, VectorField<D>& out) const {
  // N_a = 1/2 sum_b [ ub (d_b u_a) + d_b (ub u_a) ], with ub = u_b averaged to
  // the a-faces (the mean of the four u_b around a face) and d_b the central
  // difference over 2h.
  const Lattice<D> L(grid_);
  const double inv2h = 0.5 / grid_.h;
  const std::size_t n = grid_.size();
  for (int a = 0; a < D; ++a) {
    const double* ua = u.component(a);
    std::array<const double*, D> ub{};
    for (int b = 0; b < D; ++b) {
      if (b == a) {
        ub[b] = ua;
        continue;
      }
      std::vector<double>& avg = averaged_[b];
      avg.resize(n);
      const double* src = u.component(b);
#pragma omp parallel for schedule(static) collapse(2)
      for (int k = 0; k < L.n[2]; ++k)
        for (int j = 0; j < L.n[1]; ++j)
          for (int i = 0; i < L.n[0]; ++i) {
            const std::array<int, 3> p{i, j, k};
            avg[L.index(i, j, k)] = 0.25 * (src[L.index(i, j, k)] + src[L.shifted(p, a, -1)] + src[L.shifted(p, b, +1)] +
                                            src[L.shifted2(p, a, -1, b, +1)]);
          }
      ub[b] = avg.data();
    }
    double* na = out.component(a);
#pragma omp parallel for schedule(static) collapse(2)
    for (int k = 0; k < L.n[2]; ++k)
      for (int j = 0; j < L.n[1]; ++j)
        for (int i = 0; i < L.n[0]; ++i) {
          const std::array<int, 3> p{i, j, k};
          const std::size_t c = L.index(i, j, k);
          double sum = 0.0;
          for (int b = 0; b < D; ++b) {
            const std::size_t pp = L.shifted(p, b, +1), pm = L.shifted(p, b, -1);
            sum += ub[b][c] * (ua[pp] - ua[pm]) + (ub[b][pp] * ua[pp] - ub[b][pm] * ua[pm]);
          }
          na[c] = 0.5 * inv2h * sum;
        }
  }
}

template <int D>
void Fluid<D>::advection(const VectorField<D>& u, VectorField<D>& out) const {
  // advection_reference's arithmetic, term by term and in the same order, with
  // the neighbours found per row instead of per access: the row bases of the
  // shifted rows once per row, the x wrap only at a row's two end nodes, and
  // the interior of a row a unit-stride loop the compiler vectorises.
  const Lattice<D> L(grid_);
  const double inv2h = 0.5 / grid_.h;
  const std::size_t n = grid_.size();
  const int nx = L.n[0], rows = L.n[1] * L.n[2];
  // Index of the node i + sx of the row (j + sy, k + sz), wrapped.
  struct Shift {
    std::size_t row;
    int sx;
  };
  auto shift = [&](int j, int k, const std::array<int, 3>& s) {
    return Shift{L.index(0, Lattice<D>::wrap(j + s[1], L.n[1]), Lattice<D>::wrap(k + s[2], L.n[2])), s[0]};
  };
  auto unit = [](int d, int sign) {
    std::array<int, 3> e{0, 0, 0};
    e[d] = sign;
    return e;
  };
  auto at = [nx](const Shift& s, int i) { return s.row + static_cast<std::size_t>(Lattice<D>::wrap(i + s.sx, nx)); };
  for (int a = 0; a < D; ++a) {
    const double* ua = u.component(a);
    std::array<const double*, D> ub{};
    for (int b = 0; b < D; ++b) {
      if (b == a) {
        ub[b] = ua;
        continue;
      }
      std::vector<double>& avg = averaged_[b];
      avg.resize(n);
      const double* src = u.component(b);
      std::array<int, 3> both = unit(a, -1);
      both[b] += 1;
#pragma omp parallel for schedule(static)
      for (int row = 0; row < rows; ++row) {
        const int j = row % L.n[1], k = row / L.n[1];
        const Shift s0 = shift(j, k, {0, 0, 0}), s1 = shift(j, k, unit(a, -1)), s2 = shift(j, k, unit(b, +1)),
                    s3 = shift(j, k, both);
        double* out_row = avg.data() + s0.row;
        auto edge = [&](int i) {
          out_row[i] = 0.25 * (src[at(s0, i)] + src[at(s1, i)] + src[at(s2, i)] + src[at(s3, i)]);
        };
        edge(0);
        // Offsets, not pointers: src + row - 1 may lie before the array.
        auto offset = [](const Shift& sh) { return static_cast<std::ptrdiff_t>(sh.row) + sh.sx; };
        const std::ptrdiff_t o0 = offset(s0), o1 = offset(s1), o2 = offset(s2), o3 = offset(s3);
#pragma omp simd
        for (int i = 1; i < nx - 1; ++i) out_row[i] = 0.25 * (src[o0 + i] + src[o1 + i] + src[o2 + i] + src[o3 + i]);
        if (nx > 1) edge(nx - 1);
      }
      ub[b] = avg.data();
    }
    double* na = out.component(a);
#pragma omp parallel for schedule(static)
    for (int row = 0; row < rows; ++row) {
      const int j = row % L.n[1], k = row / L.n[1];
      const Shift c0 = shift(j, k, {0, 0, 0});
      std::array<Shift, D> sp, sm;
      for (int b = 0; b < D; ++b) {
        sp[b] = shift(j, k, unit(b, +1));
        sm[b] = shift(j, k, unit(b, -1));
      }
      auto edge = [&](int i) {
        const std::size_t c = c0.row + i;
        double sum = 0.0;
        for (int b = 0; b < D; ++b) {
          const std::size_t pp = at(sp[b], i), pm = at(sm[b], i);
          sum += ub[b][c] * (ua[pp] - ua[pm]) + (ub[b][pp] * ua[pp] - ub[b][pm] * ua[pm]);
        }
        na[c] = 0.5 * inv2h * sum;
      };
      edge(0);
      std::array<std::ptrdiff_t, D> op, om;
      for (int b = 0; b < D; ++b) {
        op[b] = static_cast<std::ptrdiff_t>(sp[b].row) + sp[b].sx;
        om[b] = static_cast<std::ptrdiff_t>(sm[b].row) + sm[b].sx;
      }
      const std::ptrdiff_t c_row = static_cast<std::ptrdiff_t>(c0.row);
#pragma omp simd
      for (int i = 1; i < nx - 1; ++i) {
        double sum = 0.0;
        for (int b = 0; b < D; ++b) {
          const std::ptrdiff_t c = c_row + i, pp = op[b] + i, pm = om[b] + i;
          sum += ub[b][c] * (ua[pp] - ua[pm]) + (ub[b][pp] * ua[pp] - ub[b][pm] * ua[pm]);
        }
        na[c_row + i] = 0.5 * inv2h * sum;
      }
      if (nx > 1) edge(nx - 1);
    }
  }
}

template <int D>
void Fluid<D>::advance(const VectorField<D>& advecting, const VectorField<D>& force, double dt_stage,
                       bool crank_nicolson, VectorField<D>& out) {
  // rhs = u^n + dt_stage (f/rho - N(advecting)), in physical space.
  advection(advecting, adv_);
  const std::size_t n = grid_.size();
  for (int a = 0; a < D; ++a) {
    const double* u = u_.component(a);
    const double* f = force.component(a);
    const double* N = adv_.component(a);
    double* r = rhs_.component(a);
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < n; ++i) r[i] = u[i] + dt_stage * (f[i] / rho_ - N[i]);
  }
  // rhat_ is scratch made once (the constructor): a step allocates nothing.
  std::array<std::vector<cplx>, D>& rhat = rhat_;
  forward(rhs_, rhat.data());
  // Solve (I - alpha nu L) u + G phi = rhs with D u = 0. D commutes with L, so
  // phi = (D rhs) / (D G), and u = (rhs - G phi) / (1 - alpha nu lam): the exact
  // projection, with the pressure p = rho phi / dt_stage taken before the viscous solve.
  const double alpha = (crank_nicolson ? 0.5 : 1.0) * dt_stage * nu_;
  const double inv_h = 1.0 / grid_.h;
#pragma omp parallel for schedule(static)
  for (std::size_t m = 0; m < modes_; ++m) {
    const double lam = lap_[m];
    const double denom = 1.0 - alpha * lam;
    std::array<cplx, D> v;
    cplx div = 0.0;
    for (int a = 0; a < D; ++a) {
      v[a] = rhat[a][m];
      if (crank_nicolson) v[a] += alpha * lam * u_hat_[a][m];
      div += (shift_[a][m] - 1.0) * inv_h * v[a];  // forward difference: faces -> centre
    }
    const cplx phi = lam != 0.0 ? div / lam : cplx(0.0);
    for (int a = 0; a < D; ++a) {
      v[a] -= (1.0 - std::conj(shift_[a][m])) * inv_h * phi;  // backward difference: centre -> face
      rhat[a][m] = v[a] / denom;
    }
    if (crank_nicolson) phi_hat_[m] = phi;
  }
  if (crank_nicolson) {
    // u^{n+1} = u** - (dt/rho) G p^{n+1/2}, so p = rho phi / dt.
    pressure_valid_ = false;
    phi_scale_ = rho_ / dt_stage;
  }
  if (crank_nicolson) {
    // The spectra become u_hat_ (a swap, not a serial copy); c2r then works on
    // the per-thread copies that inverse() makes in its parallel loop.
    for (int a = 0; a < D; ++a) std::swap(u_hat_[a], rhat[a]);
    inverse(u_hat_.data(), out, /*keep_input=*/true);
  } else {
    // rhat is not needed after this, so c2r may overwrite it (no scratch copy).
    inverse(rhat.data(), out, /*keep_input=*/false);
  }
}

template <int D>
void Fluid<D>::set_velocity(const VectorField<D>& u) {
  // Project u: the full-step solve with no force, no advection and dt -> 0.
  std::array<std::vector<cplx>, D> uh;
  for (int a = 0; a < D; ++a) uh[a].resize(modes_);
  forward(u, uh.data());
  const double inv_h = 1.0 / grid_.h;
  for (std::size_t m = 0; m < modes_; ++m) {
    cplx div = 0.0;
    for (int a = 0; a < D; ++a) div += (shift_[a][m] - 1.0) * inv_h * uh[a][m];
    const cplx phi = lap_[m] != 0.0 ? div / lap_[m] : cplx(0.0);
    for (int a = 0; a < D; ++a) uh[a][m] -= (1.0 - std::conj(shift_[a][m])) * inv_h * phi;
  }
  for (int a = 0; a < D; ++a) u_hat_[a] = uh[a];
  inverse(uh.data(), u_);
}

template <int D>
const VectorField<D>& Fluid<D>::half_step(const VectorField<D>& force) {
  advance(u_, force, 0.5 * dt_, false, u_half_);
  return u_half_;
}

template <int D>
void Fluid<D>::full_step(const VectorField<D>& force) {
  advance(u_half_, force, dt_, true, u_next_);
  std::swap(u_, u_next_);
}

template <int D>
const ScalarField<D>& Fluid<D>::pressure() {
  if (!pressure_valid_) {
    std::vector<cplx> p(modes_);
    for (std::size_t m = 0; m < modes_; ++m) p[m] = phi_hat_[m] * phi_scale_;
    fftw_execute_dft_c2r(plans_->inverse, reinterpret_cast<fftw_complex*>(p.data()), pressure_.component(0));
    const double norm = 1.0 / static_cast<double>(grid_.size());
    double* out = pressure_.component(0);
    for (std::size_t i = 0; i < grid_.size(); ++i) out[i] *= norm;
    pressure_valid_ = true;
  }
  return pressure_;
}

template <int D>
double Fluid<D>::max_divergence() const {
  const Lattice<D> L(grid_);
  double worst = 0.0;
  for (int k = 0; k < L.n[2]; ++k)
    for (int j = 0; j < L.n[1]; ++j)
      for (int i = 0; i < L.n[0]; ++i) {
        const std::array<int, 3> p{i, j, k};
        double div = 0.0;
        for (int a = 0; a < D; ++a)
          div += (u_.component(a)[L.shifted(p, a, +1)] - u_.component(a)[L.index(i, j, k)]) / grid_.h;
        worst = std::max(worst, std::abs(div));
      }
  return worst;
}

template <int D>
void Fluid<D>::velocity_at_nodes(VectorField<D>& out) const {
  // u_a at node p: the mean of the 2^(D-1) faces around it (shifted by -1/2 in each c != a).
  const Lattice<D> L(grid_);
  for (int a = 0; a < D; ++a) {
    const double* u = u_.component(a);
    double* o = out.component(a);
    for (int k = 0; k < L.n[2]; ++k)
      for (int j = 0; j < L.n[1]; ++j)
        for (int i = 0; i < L.n[0]; ++i) {
          const std::array<int, 3> p{i, j, k};
          double sum = 0.0;
          int count = 0;
          for (int corner = 0; corner < (1 << D); ++corner) {
            if (corner & (1 << a)) continue;
            std::array<int, 3> q = p;
            for (int c = 0; c < D; ++c)
              if (corner & (1 << c)) q[c] = Lattice<D>::wrap(q[c] - 1, L.n[c]);
            sum += u[L.index(q[0], q[1], q[2])];
            ++count;
          }
          o[L.index(i, j, k)] = sum / count;
        }
  }
}

template <int D>
void Fluid<D>::pressure_at_nodes(ScalarField<D>& out) {
  const double* p = pressure().component(0);
  const Lattice<D> L(grid_);
  double* o = out.component(0);
  for (int k = 0; k < L.n[2]; ++k)
    for (int j = 0; j < L.n[1]; ++j)
      for (int i = 0; i < L.n[0]; ++i) {
        double sum = 0.0;
        for (int corner = 0; corner < (1 << D); ++corner) {
          std::array<int, 3> q{i, j, k};
          for (int c = 0; c < D; ++c)
            if (corner & (1 << c)) q[c] = Lattice<D>::wrap(q[c] - 1, L.n[c]);
          sum += p[L.index(q[0], q[1], q[2])];
        }
        o[L.index(i, j, k)] = sum / (1 << D);
      }
}

template <int D>
double Fluid<D>::max_speed() const {
  double vmax = 0.0;
  for (std::size_t i = 0; i < grid_.size(); ++i) {
    double s = 0.0;
    for (int a = 0; a < D; ++a) s += u_.component(a)[i] * u_.component(a)[i];
    vmax = std::isfinite(s) ? std::max(vmax, s) : INFINITY;
  }
  return std::sqrt(vmax);
}

template class Fluid<2>;
template class Fluid<3>;

}  // namespace vpump::spectral
