#include "lbm/units.hpp"

#include <cmath>
#include <fmt/format.h>

#include "core/error.hpp"

namespace vpump::lbm {

UnitConverter::UnitConverter(double h, double dt, double nu, double rho) : h_(h), dt_(dt), nu_(nu), rho_(rho) {
  if (!(h > 0) || !(dt > 0) || !(nu > 0) || !(rho > 0) || !std::isfinite(h * dt * nu * rho))
    throw InputError(fmt::format("lbm units: h = {}, dt = {}, nu = {} and rho = {} must all be positive and finite", h, dt,
                                 nu, rho));
  if (!(tau() > 0.5))
    throw InputError(fmt::format("lbm units: tau = {} is not above 1/2 (dt = {} s too small for nu = {}); accepted: tau > 1/2",
                                 tau(), dt, nu));
}

double UnitConverter::dt_for_mach(double mach, double u_ref, double h) { return mach / std::sqrt(3.0) * h / u_ref; }

std::string UnitConverter::report(double u_ref) const {
  return fmt::format("dt = {:.6g} s, tau = {:.6f}, nu_lb = {:.4g}, Ma(u_ref = {} cm/s) = {:.4f}, Re_h = {:.3g}", dt_, tau(),
                     nu_lb(), u_ref, mach(u_ref), grid_reynolds(u_ref));
}

}  // namespace vpump::lbm
