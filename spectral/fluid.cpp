// Spectral MAC fluid: see fluid.hpp for the discretisation.
#include "spectral/fluid.hpp"

#include <fftw3.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <omp.h>
#include <fmt/format.h>
#include <numbers>
#include <stdexcept>

#include "core/simd.hpp"

namespace vpump::spectral {

namespace {
using cplx = std::complex<double>;

/// FFTW's threads set up, once per process, before the first plan (FFTW's
/// manual asks for fftw_init_threads before any other FFTW call).
bool fftw_threads_ready() {
  static const bool ready = fftw_init_threads() != 0;
  return ready;
}

/// Node indices and periodic neighbours on a halo-free grid, x fastest.
template <int D>
struct PeriodicIndex {
  std::array<int, 3> n{1, 1, 1};
  explicit PeriodicIndex(const Grid<D>& g) {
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

// advection_reference's arithmetic, term by term and in the same order, with
// the neighbours found per row instead of per access: the row bases of the
// shifted rows once per row, the x wrap only at a row's two end nodes, and
// the interior of a row a unit-stride loop the compiler vectorises.

/// A row shifted by (sx, sy, sz): its base index and the x shift.
struct RowShift {
  std::size_t row;
  int sx;
  [[nodiscard]] std::ptrdiff_t offset() const { return static_cast<std::ptrdiff_t>(row) + sx; }
};

template <int D>
RowShift row_shift(const PeriodicIndex<D>& nodes, int j, int k, const std::array<int, 3>& s) {
  return {nodes.index(0, PeriodicIndex<D>::wrap(j + s[1], nodes.n[1]), PeriodicIndex<D>::wrap(k + s[2], nodes.n[2])),
          s[0]};
}

inline std::array<int, 3> unit(int d, int sign) {
  std::array<int, 3> e{0, 0, 0};
  e[d] = sign;
  return e;
}

/// Node i + sx of the row, wrapped in x.
inline std::size_t at(const RowShift& s, int i, int nx) {
  return s.row + static_cast<std::size_t>(PeriodicIndex<3>::wrap(i + s.sx, nx));
}

/// Rows whose length is a whole number of these blocks (both models' grids)
/// go block by block, the neighbours across the periodic x edge rotated in
/// (simd::periodic_block); other rows node 0 and nx - 1 alone, the interior a
/// loop the compiler vectorises. The same arithmetic per node either way.
constexpr int kBlock = 8;
using Block = simd::VecW<kBlock>;
using simd::periodic_block;

/// Rows [r0, r1) of u_b (src) averaged to the a-faces: the mean of the four u_b around a face.
template <int D>
void average_rows(const PeriodicIndex<D>& nodes, const double* src, int a, int b, double* avg, int r0, int r1) {
  const int nx = nodes.n[0];
  std::array<int, 3> both = unit(a, -1);
  both[b] += 1;
  for (int row = r0; row < r1; ++row) {
    const int j = row % nodes.n[1], k = row / nodes.n[1];
    const RowShift s0 = row_shift(nodes, j, k, {0, 0, 0}), s1 = row_shift(nodes, j, k, unit(a, -1)),
                   s2 = row_shift(nodes, j, k, unit(b, +1)), s3 = row_shift(nodes, j, k, both);
    double* out_row = avg + s0.row;
    if (nx % kBlock == 0) {  // whole blocks, the row's ends rotated in (core/simd.hpp)
      for (int i = 0; i < nx; i += kBlock) {
        const Block v = 0.25 * (periodic_block<Block>(src + s0.row, i, s0.sx, nx) +
                                periodic_block<Block>(src + s1.row, i, s1.sx, nx) +
                                periodic_block<Block>(src + s2.row, i, s2.sx, nx) +
                                periodic_block<Block>(src + s3.row, i, s3.sx, nx));
        simd::store(out_row + i, v);
      }
      continue;
    }
    auto edge = [&](int i) {
      out_row[i] = 0.25 * (src[at(s0, i, nx)] + src[at(s1, i, nx)] + src[at(s2, i, nx)] + src[at(s3, i, nx)]);
    };
    edge(0);
    // Offsets, not pointers: src + row - 1 may lie before the array.
    const std::ptrdiff_t o0 = s0.offset(), o1 = s1.offset(), o2 = s2.offset(), o3 = s3.offset();
#pragma omp simd
    for (int i = 1; i < nx - 1; ++i) out_row[i] = 0.25 * (src[o0 + i] + src[o1 + i] + src[o2 + i] + src[o3 + i]);
    if (nx > 1) edge(nx - 1);
  }
}

/// advect_rows' output: N_a itself, at node i or at the block of nodes from i.
struct StoreAdvection {
  double* na;
  void operator()(std::size_t i, const Block& n) const { simd::store(na + i, n); }
  void operator()(std::size_t i, double n) const { na[i] = n; }
};

/// advect_rows' output folded into a stage's right-hand side,
/// r = u + dt (f / rho - N_a), so that N_a never goes through memory. The
/// barrier keeps the compiler from contracting N_a's last product into the
/// subtraction: the same bits as N_a stored and the right-hand side made in a
/// second pass, as the steps did before (docs/performance.md).
struct StoreRightHandSide {
  const double* u;
  const double* f;
  double rho, dt;
  double* r;
  void operator()(std::size_t i, const Block& n) const {
    const Block fixed = __builtin_assoc_barrier(n);
    simd::store(r + i, simd::load<Block>(u + i) + dt * (simd::load<Block>(f + i) / rho - fixed));
  }
  void operator()(std::size_t i, double n) const { r[i] = u[i] + dt * (f[i] / rho - __builtin_assoc_barrier(n)); }
};

/// Rows [r0, r1) of N_a = 1/2 sum_b [ ub (d_b u_a) + d_b (ub u_a) ], ub[b] the
/// averaged u_b (ub[a] = u_a), d_b the central difference (inv2h = 1 / 2h),
/// handed to out(node, value).
template <int D, class Out>
void advect_rows(const PeriodicIndex<D>& nodes, double inv2h, const double* ua, const std::array<const double*, D>& ub,
                 const Out& out, int r0, int r1) {
  const int nx = nodes.n[0];
  for (int row = r0; row < r1; ++row) {
    const int j = row % nodes.n[1], k = row / nodes.n[1];
    const RowShift c0 = row_shift(nodes, j, k, {0, 0, 0});
    std::array<RowShift, D> sp, sm;
    for (int b = 0; b < D; ++b) {
      sp[b] = row_shift(nodes, j, k, unit(b, +1));
      sm[b] = row_shift(nodes, j, k, unit(b, -1));
    }
    if (nx % kBlock == 0) {  // whole blocks, as in average_rows
      for (int i = 0; i < nx; i += kBlock) {
        Block sum{};
        for (int b = 0; b < D; ++b) {
          const Block ub_c = simd::load<Block>(ub[b] + c0.row + i);
          const Block ua_p = periodic_block<Block>(ua + sp[b].row, i, sp[b].sx, nx);
          const Block ua_m = periodic_block<Block>(ua + sm[b].row, i, sm[b].sx, nx);
          const Block ub_p = periodic_block<Block>(ub[b] + sp[b].row, i, sp[b].sx, nx);
          const Block ub_m = periodic_block<Block>(ub[b] + sm[b].row, i, sm[b].sx, nx);
          sum += ub_c * (ua_p - ua_m) + (ub_p * ua_p - ub_m * ua_m);
        }
        out(c0.row + i, 0.5 * inv2h * sum);
      }
      continue;
    }
    auto edge = [&](int i) {
      const std::size_t c = c0.row + i;
      double sum = 0.0;
      for (int b = 0; b < D; ++b) {
        const std::size_t pp = at(sp[b], i, nx), pm = at(sm[b], i, nx);
        sum += ub[b][c] * (ua[pp] - ua[pm]) + (ub[b][pp] * ua[pp] - ub[b][pm] * ua[pm]);
      }
      out(c, 0.5 * inv2h * sum);
    };
    edge(0);
    std::array<std::ptrdiff_t, D> op, om;
    for (int b = 0; b < D; ++b) {
      op[b] = sp[b].offset();
      om[b] = sm[b].offset();
    }
    const std::ptrdiff_t c_row = static_cast<std::ptrdiff_t>(c0.row);
#pragma omp simd
    for (int i = 1; i < nx - 1; ++i) {
      double sum = 0.0;
      for (int b = 0; b < D; ++b) {
        const std::ptrdiff_t c = c_row + i, pp = op[b] + i, pm = om[b] + i;
        sum += ub[b][c] * (ua[pp] - ua[pm]) + (ub[b][pp] * ua[pp] - ub[b][pm] * ua[pm]);
      }
      out(static_cast<std::size_t>(c_row + i), 0.5 * inv2h * sum);
    }
    if (nx > 1) edge(nx - 1);
  }
}

/// The spectra of one stage's solve, as interleaved (re, im) doubles.
template <int D>
struct ModeArrays {
  std::array<int, 3> n{1, 1, 1};    // modes per direction: n_x/2 + 1, n_y, n_z (x fastest)
  const double* lap = nullptr;      // Laplacian symbol per mode
  const double* inv_lap = nullptr;  // its inverse (0 for the mean mode)
  std::array<const double*, D> grad{};  // forward-difference symbols, per direction by wavenumber
  std::array<double*, D> rhs{};         // in: the right-hand side; out (Crank-Nicolson): the solution
  std::array<const double*, D> u_hat{}; // u^n (read by Crank-Nicolson only)
  std::array<double*, D> scaled{};      // out: the solution / grid size, c2r's input
  double* phi = nullptr;                // out (Crank-Nicolson): the pressure potential
};

/// Per mode: v = rhs [+ alpha lam u^n]; phi = (D v) / lam, D the forward
/// difference (symbol grad); v -= G phi, G the backward difference (symbol
/// -conj(grad)); the solution v / (1 - alpha lam). Written in real arithmetic, one mode per
/// SIMD lane (std::complex's products do not vectorise across modes).
template <int D, bool CrankNicolson>
void solve_modes(const ModeArrays<D>& a, double alpha, double norm) {
  // By rows of modes along x: the y and z symbols are the row's constants.
  const int nx = a.n[0], rows = a.n[1] * a.n[2];
#pragma omp parallel for schedule(static)
  for (int row = 0; row < rows; ++row) {
    const int k[3] = {0, row % a.n[1], row / a.n[1]};
    double row_gr[D], row_gi[D];
    for (int d = 1; d < D; ++d) {
      row_gr[d] = a.grad[d][2 * k[d]];
      row_gi[d] = a.grad[d][2 * k[d] + 1];
    }
    const std::size_t m0 = static_cast<std::size_t>(row) * static_cast<std::size_t>(nx);
#pragma omp simd
    for (int kx = 0; kx < nx; ++kx) {
      const std::size_t m = m0 + static_cast<std::size_t>(kx);
      const std::size_t re = 2 * m, im = re + 1;
      double gr[D], gi[D];
      gr[0] = a.grad[0][2 * kx];
      gi[0] = a.grad[0][2 * kx + 1];
      for (int d = 1; d < D; ++d) {
        gr[d] = row_gr[d];
        gi[d] = row_gi[d];
      }
      const double lam = a.lap[m];
      const double inv_denom = 1.0 / (1.0 - alpha * lam);
      double vr[D], vi[D];
      double div_r = 0.0, div_i = 0.0;
      for (int d = 0; d < D; ++d) {
        vr[d] = a.rhs[d][re];
        vi[d] = a.rhs[d][im];
        if constexpr (CrankNicolson) {
          vr[d] += alpha * lam * a.u_hat[d][re];
          vi[d] += alpha * lam * a.u_hat[d][im];
        }
        div_r += gr[d] * vr[d] - gi[d] * vi[d];  // forward difference: faces -> centre
        div_i += gr[d] * vi[d] + gi[d] * vr[d];
      }
      const double phi_r = div_r * a.inv_lap[m], phi_i = div_i * a.inv_lap[m];
      for (int d = 0; d < D; ++d) {  // minus the backward difference: conj(G)
        const double sr = (vr[d] + (gr[d] * phi_r + gi[d] * phi_i)) * inv_denom;
        const double si = (vi[d] + (gr[d] * phi_i - gi[d] * phi_r)) * inv_denom;
        if constexpr (CrankNicolson) {
          a.rhs[d][re] = sr;
          a.rhs[d][im] = si;
        }
        a.scaled[d][re] = sr * norm;
        a.scaled[d][im] = si * norm;
      }
      if constexpr (CrankNicolson) {
        a.phi[re] = phi_r;
        a.phi[im] = phi_i;
      }
    }
  }
}
}  // namespace

template <int D>
struct Fluid<D>::Plans {
  fftw_plan forward = nullptr;
  fftw_plan inverse = nullptr;
  // The same transforms on FFTW's own threads, for thread counts that do not
  // divide D (see threaded_plans): made when first wanted, used only where
  // they give the serial plans' bits.
  fftw_plan forward_threaded = nullptr;
  fftw_plan inverse_threaded = nullptr;
  int threads = 0;       // what the threaded plans were made for (0: none yet)
  bool usable = false;   // whether they give the serial plans' bits
  void drop_threaded() {
    if (forward_threaded) fftw_destroy_plan(forward_threaded);
    if (inverse_threaded) fftw_destroy_plan(inverse_threaded);
    forward_threaded = inverse_threaded = nullptr;
  }
  ~Plans() {
    if (forward) fftw_destroy_plan(forward);
    if (inverse) fftw_destroy_plan(inverse);
    drop_threaded();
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
  }
  phi_hat_.assign(modes_, 0.0);
  lap_.resize(modes_);
  inv_lap_.resize(modes_);

  // Plans are made once, with FFTW_ESTIMATE so that every run makes the same
  // plan (bitwise-reproducible results), and used with the new-array
  // interface on the fields' components and the spectra. FFTW's SIMD codelets
  // need every array it is given to share the planning arrays' alignment
  // (fftw_alignment_of): all of ours are 16-byte aligned (operator new's
  // alignment, and each component sits a multiple of 16 bytes into its field,
  // the cell counts being even), which is checked here. (FFTW_UNALIGNED
  // would rule the SIMD codelets out, at about twice the transforms' time.)
  std::vector<double> real(grid.storage_size());
  std::vector<cplx> spec(modes_);
  const int alignment = fftw_alignment_of(real.data());
  auto check = [&](const double* p, const char* what) {
    if (fftw_alignment_of(const_cast<double*>(p)) != alignment)
      throw std::logic_error(fmt::format("spectral::Fluid: {} is not aligned as FFTW's plans need", what));
  };
  check(reinterpret_cast<const double*>(spec.data()), "the planning spectrum");
  for (int d = 0; d < D; ++d) {
    for (const VectorField<D>* f : {&u_, &u_half_, &u_next_, &rhs_}) check(f->component(d), "a velocity component");
    for (const std::vector<cplx>* v : {&u_hat_[d], &work_hat_[d], &rhat_[d]})
      check(reinterpret_cast<const double*>(v->data()), "a spectrum");
  }
  check(pressure_.component(0), "the pressure");
  check(reinterpret_cast<const double*>(phi_hat_.data()), "the pressure spectrum");
  const unsigned flags = FFTW_ESTIMATE;
  fftw_threads_ready();
  plans_->forward = fftw_plan_dft_r2c(D, dims.data(), real.data(), reinterpret_cast<fftw_complex*>(spec.data()), flags);
  plans_->inverse = fftw_plan_dft_c2r(D, dims.data(), reinterpret_cast<fftw_complex*>(spec.data()), real.data(), flags);
  if (!plans_->forward || !plans_->inverse) throw std::runtime_error("FFTW could not plan the transforms");

  const double inv_h = 1.0 / grid.h;
  for (int d = 0; d < D; ++d) {
    grad_[d].resize(d == 0 ? static_cast<std::size_t>(nxh) : static_cast<std::size_t>(grid.cells[d]));
    for (std::size_t k = 0; k < grad_[d].size(); ++k)
      grad_[d][k] = (std::polar(1.0, 2.0 * std::numbers::pi * static_cast<int>(k) / grid.cells[d]) - 1.0) * inv_h;
  }
  for (std::size_t m = 0; m < modes_; ++m) {
    std::array<int, D> k{};
    std::size_t rest = m;
    k[0] = static_cast<int>(rest % nxh);
    rest /= nxh;
    for (int d = 1; d < D; ++d) {
      k[d] = static_cast<int>(rest % grid.cells[d]);
      rest /= grid.cells[d];
    }
    lap_[m] = laplacian_symbol(k);
    inv_lap_[m] = lap_[m] != 0.0 ? 1.0 / lap_[m] : 0.0;
  }
}

template <int D>
Fluid<D>::~Fluid() = default;

template <int D>
std::complex<double> Fluid<D>::grad_at(int a, std::size_t m) const {
  const auto nxh = static_cast<std::size_t>(grid_.cells[0] / 2 + 1);
  std::size_t k = m % nxh, rest = m / nxh;
  for (int d = 1; d <= a; ++d) {
    k = rest % static_cast<std::size_t>(grid_.cells[d]);
    rest /= static_cast<std::size_t>(grid_.cells[d]);
  }
  return grad_[a][k];
}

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
bool Fluid<D>::threaded_plans() {
  // One component per thread when the thread count divides D: a 2D grid's
  // transforms are too small for FFTW's own threads to pay. When it does not
  // (loop3d's three components on 2 threads), one thread would idle in the
  // last round; there each transform goes on FFTW's threads instead
  // (docs/performance.md has both timings).
  const int threads = omp_get_max_threads();
  if (D % threads == 0) return false;
  Plans& p = *plans_;
  if (p.threads == threads) return p.usable;
  p.drop_threaded();
  p.threads = threads;
  p.usable = false;
  if (!fftw_threads_ready()) return false;
  std::array<int, D> dims{};
  for (int d = 0; d < D; ++d) dims[d] = grid_.cells[D - 1 - d];
  std::vector<double> real(grid_.storage_size()), back(grid_.storage_size()), back_threaded(grid_.storage_size());
  std::vector<cplx> spec(modes_), spec_threaded(modes_), spec_copy(modes_);
  fftw_plan_with_nthreads(threads);
  p.forward_threaded = fftw_plan_dft_r2c(D, dims.data(), real.data(), reinterpret_cast<fftw_complex*>(spec.data()),
                                         FFTW_ESTIMATE);
  p.inverse_threaded = fftw_plan_dft_c2r(D, dims.data(), reinterpret_cast<fftw_complex*>(spec.data()), real.data(),
                                         FFTW_ESTIMATE);
  fftw_plan_with_nthreads(1);
  if (!p.forward_threaded || !p.inverse_threaded) {
    p.drop_threaded();
    return false;
  }
  // Kept only if they give the serial plans' bits, forward and back, on a
  // field with every mode excited (a different algorithm would round
  // differently somewhere), so the results never depend on the thread count.
  std::uint64_t state = 0x9e3779b97f4a7c15ULL;
  for (double& v : real) {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    v = static_cast<double>(state >> 11) * 0x1.0p-53 - 0.5;
  }
  auto as_fftw = [](std::vector<cplx>& v) { return reinterpret_cast<fftw_complex*>(v.data()); };
  fftw_execute_dft_r2c(plans_->forward, real.data(), as_fftw(spec));  // out of place: r2c keeps its input
  fftw_execute_dft_r2c(p.forward_threaded, real.data(), as_fftw(spec_threaded));
  bool same = std::memcmp(spec.data(), spec_threaded.data(), modes_ * sizeof(cplx)) == 0;
  spec_copy = spec;  // c2r overwrites its input
  fftw_execute_dft_c2r(plans_->inverse, as_fftw(spec_copy), back.data());
  spec_copy = spec;
  fftw_execute_dft_c2r(p.inverse_threaded, as_fftw(spec_copy), back_threaded.data());
  same = same && std::memcmp(back.data(), back_threaded.data(), back.size() * sizeof(double)) == 0;
  if (!same) p.drop_threaded();
  p.usable = same;
  return same;
}

template <int D>
void Fluid<D>::forward(const VectorField<D>& in, std::vector<cplx>* out) {
  if (threaded_plans()) {
    for (int d = 0; d < D; ++d)
      fftw_execute_dft_r2c(plans_->forward_threaded, const_cast<double*>(in.component(d)),
                           reinterpret_cast<fftw_complex*>(out[d].data()));
    return;
  }
  // One component per thread: for small grids this beats FFTW's own threads.
#pragma omp parallel for schedule(static)
  for (int d = 0; d < D; ++d)
    fftw_execute_dft_r2c(plans_->forward, const_cast<double*>(in.component(d)),
                         reinterpret_cast<fftw_complex*>(out[d].data()));
}

template <int D>
void Fluid<D>::inverse_scaled(std::vector<cplx>* in, VectorField<D>& out) {
  if (threaded_plans()) {
    for (int d = 0; d < D; ++d)
      fftw_execute_dft_c2r(plans_->inverse_threaded, reinterpret_cast<fftw_complex*>(in[d].data()), out.component(d));
    return;
  }
#pragma omp parallel for schedule(static)
  for (int d = 0; d < D; ++d)
    fftw_execute_dft_c2r(plans_->inverse, reinterpret_cast<fftw_complex*>(in[d].data()), out.component(d));
}

template <int D>
void Fluid<D>::shift_half_cell(const VectorField<D>& in, VectorField<D>& out, bool to_faces) {
  const int nxh = grid_.cells[0] / 2 + 1;
  if (shift_hat_.empty()) {
    shift_hat_.assign(modes_, 0.0);
    for (int d = 0; d < D; ++d) {
      const int n = grid_.cells[d];
      half_shift_[d].resize(d == 0 ? static_cast<std::size_t>(nxh) : static_cast<std::size_t>(n));
      for (std::size_t k = 0; k < half_shift_[d].size(); ++k) {
        const int signed_k = static_cast<int>(k) <= n / 2 ? static_cast<int>(k) : static_cast<int>(k) - n;
        half_shift_[d][k] = 2 * signed_k == n ? 0.0 : std::polar(1.0, std::numbers::pi * signed_k / n);
      }
    }
  }
  const double norm = 1.0 / static_cast<double>(grid_.size());
  auto* const spec = reinterpret_cast<fftw_complex*>(shift_hat_.data());
  // Modes by rows along x, as solve_modes: m = k_x + (n_x/2 + 1) (k_y + n_y k_z).
  const int ny = grid_.cells[1], rows = static_cast<int>(modes_) / nxh;
  for (int a = 0; a < D; ++a) {
    fftw_execute_dft_r2c(plans_->forward, const_cast<double*>(in.component(a)), spec);
    std::size_t m = 0;
    for (int row = 0; row < rows; ++row)
      for (int kx = 0; kx < nxh; ++kx, ++m) {
        const int k[3] = {kx, row % ny, row / ny};
        cplx factor = norm;
        for (int d = 0; d < D; ++d)
          if (d != a) factor *= to_faces ? half_shift_[d][k[d]] : std::conj(half_shift_[d][k[d]]);
        shift_hat_[m] *= factor;
      }
    fftw_execute_dft_c2r(plans_->inverse, spec, out.component(a));
  }
}

template <int D>
void Fluid<D>::transforms_of_a_step() {
  // rhs_, rhat_, work_hat_ and u_next_ are scratch between steps (after a
  // full step rhat_ holds the old modes and u_next_ the old velocity).
  for (int stage = 0; stage < 2; ++stage) {
    forward(rhs_, rhat_.data());
    inverse_scaled(work_hat_.data(), u_next_);
  }
}

template <int D>
void Fluid<D>::advection_reference(const VectorField<D>& u, VectorField<D>& out) const {
  // N_a = 1/2 sum_b [ ub (d_b u_a) + d_b (ub u_a) ], with ub = u_b averaged to
  // the a-faces (the mean of the four u_b around a face) and d_b the central
  // difference over 2h.
  const PeriodicIndex<D> nodes(grid_);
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
      auto& avg = averaged_[b];
      avg.resize(n);
      const double* src = u.component(b);
#pragma omp parallel for schedule(static) collapse(2)
      for (int k = 0; k < nodes.n[2]; ++k)
        for (int j = 0; j < nodes.n[1]; ++j)
          for (int i = 0; i < nodes.n[0]; ++i) {
            const std::array<int, 3> p{i, j, k};
            avg[nodes.index(i, j, k)] = 0.25 * (src[nodes.index(i, j, k)] + src[nodes.shifted(p, a, -1)] + src[nodes.shifted(p, b, +1)] +
                                            src[nodes.shifted2(p, a, -1, b, +1)]);
          }
      ub[b] = avg.data();
    }
    double* na = out.component(a);
#pragma omp parallel for schedule(static) collapse(2)
    for (int k = 0; k < nodes.n[2]; ++k)
      for (int j = 0; j < nodes.n[1]; ++j)
        for (int i = 0; i < nodes.n[0]; ++i) {
          const std::array<int, 3> p{i, j, k};
          const std::size_t c = nodes.index(i, j, k);
          double sum = 0.0;
          for (int b = 0; b < D; ++b) {
            const std::size_t pp = nodes.shifted(p, b, +1), pm = nodes.shifted(p, b, -1);
            sum += ub[b][c] * (ua[pp] - ua[pm]) + (ub[b][pp] * ua[pp] - ub[b][pm] * ua[pm]);
          }
          na[c] = 0.5 * inv2h * sum;
        }
  }
}

template <int D>
template <class OutFor>
void Fluid<D>::advect_into(const VectorField<D>& u, const OutFor& out_for) const {
  // Component by component, each pass parallel over rows (a pass needs the
  // previous one's neighbouring rows complete).
  const PeriodicIndex<D> nodes(grid_);
  const int rows = nodes.n[1] * nodes.n[2];
  for (int a = 0; a < D; ++a) {
    const std::array<const double*, D> ub = averaged_for(u, a);
    for (int b = 0; b < D; ++b) {
      if (b == a) continue;
      double* avg = averaged_[a * D + b].data();
#pragma omp parallel for schedule(static)
      for (int row = 0; row < rows; ++row) average_rows(nodes, u.component(b), a, b, avg, row, row + 1);
    }
    const auto out = out_for(a);
#pragma omp parallel for schedule(static)
    for (int row = 0; row < rows; ++row) advect_rows<D>(nodes, 0.5 / grid_.h, u.component(a), ub, out, row, row + 1);
  }
}

template <int D>
void Fluid<D>::advection(const VectorField<D>& u, VectorField<D>& out) const {
  advect_into(u, [&](int a) { return StoreAdvection{out.component(a)}; });
}

template <int D>
std::array<const double*, D> Fluid<D>::averaged_for(const VectorField<D>& u, int a) const {
  std::array<const double*, D> ub{};
  for (int b = 0; b < D; ++b) {
    if (b == a) {
      ub[b] = u.component(a);
      continue;
    }
    averaged_[a * D + b].resize(grid_.size());
    ub[b] = averaged_[a * D + b].data();
  }
  return ub;
}

template <int D>
void Fluid<D>::advance(const VectorField<D>& advecting, const VectorField<D>& force, double dt_stage,
                       bool crank_nicolson, VectorField<D>& out) {
  // rhat = the spectra of rhs = u^n + dt_stage (f/rho - N(advecting)), the
  // advection folded into the right-hand side as it is made (N never stored).
  // rhat_ is scratch made once (the constructor): a step allocates nothing.
  std::array<std::vector<cplx>, D>& rhat = rhat_;
  const auto rhs_of = [&](int a) {
    return StoreRightHandSide{u_.component(a), force.component(a), rho_, dt_stage, rhs_.component(a)};
  };
  if (D % omp_get_max_threads() == 0) {
    // As many threads as components, or a divisor of it (one thread too):
    // each thread takes whole components, from the advection to the forward
    // FFT, with no barrier in between and its component's arrays in its own
    // cache. The arithmetic is the same as the other branch's, node by node.
    const PeriodicIndex<D> nodes(grid_);
    const int rows = nodes.n[1] * nodes.n[2];
#pragma omp parallel for schedule(static)
    for (int a = 0; a < D; ++a) {
      const std::array<const double*, D> ub = averaged_for(advecting, a);
      for (int b = 0; b < D; ++b)
        if (b != a) average_rows(nodes, advecting.component(b), a, b, averaged_[a * D + b].data(), 0, rows);
      advect_rows<D>(nodes, 0.5 / grid_.h, advecting.component(a), ub, rhs_of(a), 0, rows);
      fftw_execute_dft_r2c(plans_->forward, rhs_.component(a), reinterpret_cast<fftw_complex*>(rhat[a].data()));
    }
  } else {
    // A thread count that does not divide D: every pass parallel over rows,
    // and each transform on FFTW's threads where they give the same bits
    // (threaded_plans), else one component per thread.
    advect_into(advecting, rhs_of);
    forward(rhs_, rhat.data());
  }
  // Solve (I - alpha nu L) u + G phi = rhs with D u = 0. D commutes with L, so
  // phi = (D rhs) / (D G), and u = (rhs - G phi) / (1 - alpha nu lam): the exact
  // projection, with the pressure p = rho phi / dt_stage taken before the viscous solve.
  // One pass over the modes also does what c2r's input needs: the solution
  // divided by the grid size goes to work_hat_ (which c2r may overwrite), and
  // a Crank-Nicolson stage keeps the solution itself as u_hat_ for the next step.
  const double alpha = (crank_nicolson ? 0.5 : 1.0) * dt_stage * nu_;
  const double norm = 1.0 / static_cast<double>(grid_.size());
  ModeArrays<D> arrays;
  arrays.n[0] = grid_.cells[0] / 2 + 1;
  for (int d = 1; d < D; ++d) arrays.n[d] = grid_.cells[d];
  arrays.lap = lap_.data();
  arrays.inv_lap = inv_lap_.data();
  arrays.phi = reinterpret_cast<double*>(phi_hat_.data());
  for (int d = 0; d < D; ++d) {
    arrays.grad[d] = reinterpret_cast<const double*>(grad_[d].data());
    arrays.rhs[d] = reinterpret_cast<double*>(rhat[d].data());
    arrays.u_hat[d] = reinterpret_cast<const double*>(u_hat_[d].data());
    arrays.scaled[d] = reinterpret_cast<double*>(work_hat_[d].data());
  }
  if (crank_nicolson) solve_modes<D, true>(arrays, alpha, norm);
  else solve_modes<D, false>(arrays, alpha, norm);
  if (crank_nicolson) {
    // u^{n+1} = u** - (dt/rho) G p^{n+1/2}, so p = rho phi / dt.
    pressure_valid_ = false;
    phi_scale_ = rho_ / dt_stage;
    for (int a = 0; a < D; ++a) std::swap(u_hat_[a], rhat[a]);  // a swap, not a copy
  }
  inverse_scaled(work_hat_.data(), out);
}

template <int D>
void Fluid<D>::set_velocity(const VectorField<D>& u) {
  // Project u: the full-step solve with no force, no advection and dt -> 0.
  // The caller's field goes through rhs_, whose alignment the plans were checked for.
  std::array<std::vector<cplx>, D> uh;
  for (int a = 0; a < D; ++a) {
    uh[a].resize(modes_);
    std::copy(u.component(a), u.component(a) + grid_.storage_size(), rhs_.component(a));
  }
  forward(rhs_, uh.data());
  const double norm = 1.0 / static_cast<double>(grid_.size());
  for (std::size_t m = 0; m < modes_; ++m) {
    cplx div = 0.0;
    for (int a = 0; a < D; ++a) div += grad_at(a, m) * uh[a][m];
    const cplx phi = div * inv_lap_[m];
    for (int a = 0; a < D; ++a) {
      uh[a][m] += std::conj(grad_at(a, m)) * phi;
      work_hat_[a][m] = uh[a][m] * norm;
    }
  }
  for (int a = 0; a < D; ++a) u_hat_[a] = uh[a];
  inverse_scaled(work_hat_.data(), u_);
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
    // c2r's normalisation folded into the scale (one pass over the modes, none over the cells).
    const double scale = phi_scale_ / static_cast<double>(grid_.size());
    std::vector<cplx>& p = work_hat_[0];
    for (std::size_t m = 0; m < modes_; ++m) p[m] = phi_hat_[m] * scale;
    fftw_execute_dft_c2r(threaded_plans() ? plans_->inverse_threaded : plans_->inverse,
                         reinterpret_cast<fftw_complex*>(p.data()), pressure_.component(0));
    pressure_valid_ = true;
  }
  return pressure_;
}

template <int D>
double Fluid<D>::max_divergence() const {
  const PeriodicIndex<D> nodes(grid_);
  double worst = 0.0;
  for (int k = 0; k < nodes.n[2]; ++k)
    for (int j = 0; j < nodes.n[1]; ++j)
      for (int i = 0; i < nodes.n[0]; ++i) {
        const std::array<int, 3> p{i, j, k};
        double div = 0.0;
        for (int a = 0; a < D; ++a)
          div += (u_.component(a)[nodes.shifted(p, a, +1)] - u_.component(a)[nodes.index(i, j, k)]) / grid_.h;
        worst = std::max(worst, std::abs(div));
      }
  return worst;
}

template <int D>
void Fluid<D>::velocity_at_nodes(VectorField<D>& out) const {
  // u_a at node p: the mean of the 2^(D-1) faces around it (shifted by -1/2 in each c != a).
  const PeriodicIndex<D> nodes(grid_);
  for (int a = 0; a < D; ++a) {
    const double* u = u_.component(a);
    double* o = out.component(a);
    for (int k = 0; k < nodes.n[2]; ++k)
      for (int j = 0; j < nodes.n[1]; ++j)
        for (int i = 0; i < nodes.n[0]; ++i) {
          const std::array<int, 3> p{i, j, k};
          double sum = 0.0;
          int count = 0;
          for (int corner = 0; corner < (1 << D); ++corner) {
            if (corner & (1 << a)) continue;
            std::array<int, 3> q = p;
            for (int c = 0; c < D; ++c)
              if (corner & (1 << c)) q[c] = PeriodicIndex<D>::wrap(q[c] - 1, nodes.n[c]);
            sum += u[nodes.index(q[0], q[1], q[2])];
            ++count;
          }
          o[nodes.index(i, j, k)] = sum / count;
        }
  }
}

template <int D>
void Fluid<D>::pressure_at_nodes(ScalarField<D>& out) {
  const double* p = pressure().component(0);
  const PeriodicIndex<D> nodes(grid_);
  double* o = out.component(0);
  for (int k = 0; k < nodes.n[2]; ++k)
    for (int j = 0; j < nodes.n[1]; ++j)
      for (int i = 0; i < nodes.n[0]; ++i) {
        double sum = 0.0;
        for (int corner = 0; corner < (1 << D); ++corner) {
          std::array<int, 3> q{i, j, k};
          for (int c = 0; c < D; ++c)
            if (corner & (1 << c)) q[c] = PeriodicIndex<D>::wrap(q[c] - 1, nodes.n[c]);
          sum += p[nodes.index(q[0], q[1], q[2])];
        }
        o[nodes.index(i, j, k)] = sum / (1 << D);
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
