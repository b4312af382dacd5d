#pragma once
// The one physical <-> lattice unit converter (docs/model.md).
// dx = h; nu_lb = nu dt / h^2; tau = 3 nu_lb + 1/2; p = cs^2 (rho - rho0).
// Lattice density 1 is the physical density rho, so mass scales by rho h^D.
#include <string>

namespace vpump::lbm {

class UnitConverter {
 public:
  /// h (cm), dt (s), kinematic viscosity nu (cm^2/s), density rho (g/cm^D).
  UnitConverter(double h, double dt, double nu, double rho);
  /// dt from a target Mach number at a reference speed: Ma = sqrt(3) u_ref dt / h.
  static double dt_for_mach(double mach, double u_ref, double h);

  [[nodiscard]] double h() const { return h_; }
  [[nodiscard]] double dt() const { return dt_; }
  [[nodiscard]] double nu_lb() const { return nu_ * dt_ / (h_ * h_); }
  [[nodiscard]] double tau() const { return 3.0 * nu_lb() + 0.5; }
  [[nodiscard]] double velocity_to_lattice(double u) const { return u * dt_ / h_; }
  [[nodiscard]] double velocity_to_physical(double u_lb) const { return u_lb * h_ / dt_; }
  /// Force density (force per unit volume, or per unit area in 2D) to lattice units.
  [[nodiscard]] double force_density_to_lattice(double f) const { return f * dt_ * dt_ / (h_ * rho_); }
  /// p = cs^2 (rho_lb - 1), in physical pressure units.
  [[nodiscard]] double pressure_to_physical(double rho_lb) const {
    return (rho_lb - 1.0) / 3.0 * rho_ * (h_ / dt_) * (h_ / dt_);
  }
  [[nodiscard]] double mach(double u_physical) const { return velocity_to_lattice(u_physical) * 1.7320508075688772; }
  [[nodiscard]] double grid_reynolds(double u_physical) const { return u_physical * h_ / nu_; }
  /// One line: dt, tau, nu_lb, and Ma and Re_h at the reference speed.
  [[nodiscard]] std::string report(double u_ref) const;

 private:
  double h_, dt_, nu_, rho_;
};

}  // namespace vpump::lbm
