#include <gtest/gtest.h>

#include "core/error.hpp"
#include "lbm/units.hpp"

using vpump::lbm::UnitConverter;

TEST(Units, PaperGridAtTheSpectralStep) {
  const double h = 20.0 / 512;
  const UnitConverter u(h, 0.00195, 0.01, 1.0);
  EXPECT_NEAR(u.nu_lb(), 0.01 * 0.00195 / (h * h), 1e-15);
  EXPECT_NEAR(u.tau(), 3 * u.nu_lb() + 0.5, 1e-15);
  // docs/model.md §5: u ~ 10 cm/s gives u_lb ~ 0.5 at dt = 0.00195.
  EXPECT_NEAR(u.velocity_to_lattice(10.0), 0.4992, 1e-4);
  EXPECT_NEAR(u.grid_reynolds(10.0), 39.0625, 1e-10);
  EXPECT_NEAR(u.velocity_to_physical(u.velocity_to_lattice(3.7)), 3.7, 1e-13);
}

TEST(Units, MachTargetSetsDt) {
  const double h = 20.0 / 512;
  const double dt = UnitConverter::dt_for_mach(0.08, 30.0, h);
  const UnitConverter u(h, dt, 0.01, 1.0);
  EXPECT_NEAR(u.mach(30.0), 0.08, 1e-14);
  EXPECT_GT(u.tau(), 0.5);
  // Pressure: p = cs2 (rho - 1) in lattice units, times rho (h/dt)^2.
  EXPECT_NEAR(u.pressure_to_physical(1.003), 0.001 * (h / dt) * (h / dt), 1e-9);
  EXPECT_NEAR(u.force_density_to_lattice(2.0), 2.0 * dt * dt / h, 1e-20);
}

TEST(Units, RefusesNonsense) {
  EXPECT_THROW(UnitConverter(0.1, 0.0, 0.01, 1.0), vpump::InputError);
  EXPECT_THROW(UnitConverter(0.1, 1e-3, -0.01, 1.0), vpump::InputError);
  // dt so small that tau rounds to 1/2.
  EXPECT_THROW(UnitConverter(1.0, 1e-20, 1e-3, 1.0), vpump::InputError);
}
