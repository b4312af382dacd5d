#pragma once
// The spectral reference fluid (docs/model.md §6): incompressible Navier-Stokes
// on a periodic staggered (MAC) grid, with every linear operator diagonalised by
// the FFT.
//
// Why MAC and not collocated: collocated central differences decouple odd and
// even grid points, so the exact projection leaves a grid-scale checkerboard
// free. It grows where the tube walls nearly touch (docs/model.md §6).
// On the MAC grid the divergence D and gradient G are one-sided, and D G is the
// compact 5-point (7-point in 3D) Laplacian. That Laplacian has no null space
// but the constants, so there is no free checkerboard.
//
// Placement: component a of the velocity lives at x_a = i_a h and
// x_c = (i_c + 1/2) h for c != a. The pressure lives at the cell centres
// (i + 1/2) h.
//
// The time step is Peskin's (2002, §8) formally second-order midpoint scheme.
// The fluid does its half of it:
//   half_step(f): (u* - u^n)/(dt/2) + N(u^n)     = -grad p/rho + nu L u*            + f/rho
//   full_step(f): (u^{n+1} - u^n)/dt + N(u^{n+1/2}) = -grad p/rho + nu L (u^n + u^{n+1})/2 + f/rho
// with div u = 0 enforced by the exact discrete projection. N is the
// skew-symmetric advection 1/2 [(u.grad) u + div(u u)], with central differences
// and MAC averaging. The pressure comes from the projection's potential.
#include <array>
#include <complex>
#include <memory>
#include <string>
#include <vector>

#include "core/grid.hpp"
#include "core/state.hpp"

namespace vpump::spectral {

template <int D>
class Fluid {
 public:
  /// rho (g/cm^D), nu (cm^2/s), dt (s). The grid must have no halo.
  Fluid(const Grid<D>& grid, double rho, double nu, double dt);
  ~Fluid();
  Fluid(const Fluid&) = delete;
  Fluid& operator=(const Fluid&) = delete;

  /// MAC velocity components (component a at its face positions), cm/s.
  VectorField<D>& velocity() { return u_; }
  [[nodiscard]] const VectorField<D>& velocity() const { return u_; }
  /// Sets u and projects it onto the discretely divergence-free fields.
  void set_velocity(const VectorField<D>& u);

  /// The half step: u^{n+1/2} from u^n and the force density f^{n+1/2} (MAC
  /// components, dyn/cm^D). Returns it without changing u^n.
  const VectorField<D>& half_step(const VectorField<D>& force);
  /// The full step: u^{n+1}, using the u^{n+1/2} of the last half_step.
  void full_step(const VectorField<D>& force);

  /// The pressure of the last projection, at cell centres, dyn/cm^D.
  [[nodiscard]] const ScalarField<D>& pressure();
  /// max over cells of |D u| (discrete divergence at the cell centres), 1/s.
  [[nodiscard]] double max_divergence() const;
  /// Velocity averaged to the nodes x = i h (for diagnostics and pictures), cm/s.
  void velocity_at_nodes(VectorField<D>& out) const;
  /// Pressure averaged to the nodes, dyn/cm^D.
  void pressure_at_nodes(ScalarField<D>& out);
  /// out = in moved by half a cell, by trigonometric interpolation: `to_faces`
  /// takes a node field (every component at x = i h) to the MAC positions
  /// (component a at x_a = i h, x_c = (i + 1/2) h), else back. The modes at the
  /// Nyquist wavenumber of a shifted direction become zero (their half-cell
  /// shift is not a real field). For the collocated coupling (apps/coupling.hpp).
  void shift_half_cell(const VectorField<D>& in, VectorField<D>& out, bool to_faces);
  /// The 5-point (7-point) Laplacian symbol of mode k, 1/cm^2.
  [[nodiscard]] double laplacian_symbol(const std::array<int, D>& k) const;
  [[nodiscard]] double max_speed() const;
  [[nodiscard]] const Grid<D>& grid() const { return grid_; }
  [[nodiscard]] double dt() const { return dt_; }
  /// What the next step reads: u^n, its transform (the Crank-Nicolson stage
  /// uses the exact modes of the last solve, not a new FFT of u^n, which
  /// differs by rounding), and the potential of the last projection with its
  /// scale (the pressure at the sections comes from them). Call
  /// state_restored() after writing into these arrays.
  StateArrays state() {
    StateArrays s{{"velocity", u_.component(0), u_.size_in_doubles()}};
    for (int a = 0; a < D; ++a)
      s.push_back({"velocity_modes_" + std::to_string(a), reinterpret_cast<double*>(u_hat_[a].data()), 2 * u_hat_[a].size()});
    s.push_back({"potential", reinterpret_cast<double*>(phi_hat_.data()), 2 * phi_hat_.size()});
    s.push_back({"potential_scale", &phi_scale_, 1});
    return s;
  }
  void state_restored() { pressure_valid_ = false; }

  /// out = the skew-symmetric advection term N(u). The fast version (used by
  /// the steps) finds the neighbours per row; the reference finds them per
  /// access and stays as its test oracle. Same terms in the same order.
  void advection(const VectorField<D>& u, VectorField<D>& out) const;
  void advection_reference(const VectorField<D>& u, VectorField<D>& out) const;
  /// The 4 D transforms a step makes (2 stages, D forward and D inverse),
  /// made as a step makes them, on the fluid's scratch arrays only: what
  /// vpump_bench times the step against. The state is left as it was.
  void transforms_of_a_step();
  /// Whether the transforms go on FFTW's threads at the current thread count
  /// (it does not divide D, and such plans give the serial plans' bits);
  /// makes the plans when first asked at a count. Call outside parallel regions.
  bool threaded_plans();

 private:
  struct Plans;
  /// out = the projected solution of (I - alpha nu L) out = u^n + dt_stage (f/rho - N(advecting)) [+ alpha nu L u^n],
  /// alpha = dt_stage (backward Euler) or dt_stage/2 (Crank-Nicolson).
  void advance(const VectorField<D>& advecting, const VectorField<D>& force, double dt_stage, bool crank_nicolson,
               VectorField<D>& out);
  /// The advection of u, component a handed to out_for(a), advect_rows' output (fluid.cpp).
  template <class OutFor>
  void advect_into(const VectorField<D>& u, const OutFor& out_for) const;
  void forward(const VectorField<D>& in, std::vector<std::complex<double>>* out);
  /// out = the inverse transform of `in`, which holds the spectra already
  /// divided by the grid size (c2r's normalisation, folded into the caller's
  /// pass over the modes) and which c2r overwrites.
  void inverse_scaled(std::vector<std::complex<double>>* in, VectorField<D>& out);

  Grid<D> grid_;
  double rho_, nu_, dt_;
  std::size_t modes_ = 0;  // r2c modes per field
  VectorField<D> u_, u_half_, u_next_, rhs_;
  ScalarField<D> pressure_;
  bool pressure_valid_ = false;
  double phi_scale_ = 0.0;
  std::array<std::vector<std::complex<double>>, D> u_hat_, work_hat_, rhat_;
  std::vector<std::complex<double>> phi_hat_;
  // shift_half_cell's: per direction, e^{i pi k / n_d} by wavenumber index (0
  // at the Nyquist wavenumber), and its scratch spectrum; made when first used.
  std::array<std::vector<std::complex<double>>, D> half_shift_;
  std::vector<std::complex<double>> shift_hat_;
  // Per direction a, per wavenumber k_a (0 .. n_x/2 in x, 0 .. n_a - 1 else):
  // the forward difference's symbol (e^{i theta_a k_a} - 1) / h, the same for
  // every mode with that k_a (a table per direction, not per mode: the solve
  // reads D spectra fewer); the backward difference's is minus its conjugate.
  std::array<std::vector<std::complex<double>>, D> grad_;
  /// The symbol of direction a at mode m.
  [[nodiscard]] std::complex<double> grad_at(int a, std::size_t m) const;
  std::vector<double> lap_;      // Laplacian symbol per mode
  std::vector<double> inv_lap_;  // 1 / lap_, and 0 for the mean mode (lap_ = 0)
  /// Points ub[b] at u_b averaged to the a-faces (the scratch averaged_[a D + b],
  /// sized here and filled by the caller), and ub[a] at u_a itself.
  std::array<const double*, D> averaged_for(const VectorField<D>& u, int a) const;
  mutable std::array<HostSpace::buffer<double>, D * D> averaged_;  // [a D + b]: u_b averaged to the a-faces (scratch)
  std::unique_ptr<Plans> plans_;
};

extern template class Fluid<2>;
extern template class Fluid<3>;

}  // namespace vpump::spectral
