#pragma once
// The LBM solver of a model: D2Q9 or D3Q19 with Guo forcing, dt from the Mach
// target (docs/model.md, the LBM); a Solver (apps/model_case.hpp).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "apps/coupling.hpp"
#include "apps/model_case.hpp"
#include "apps/run_settings.hpp"
#include "core/config.hpp"
#include "core/error.hpp"
#include "lbm/units.hpp"

namespace vpump {

template <Model Case>
class LbmSolver {
 public:
  static constexpr int D = Case::D;
  static constexpr const char* name = "lbm";
  static constexpr const char* program = "vpump_lbm";

  LbmSolver(Config& c, const RunSettings& s, Case& model)
      : u_ref_(c.positive("lbm.u_ref")),
        mach_limit_(c.real_in("lbm.mach_limit", 0.0, 1.0)),
        collision_(collision_params(c)),
        units_(model.grid().h, lbm_dt(c, s, model.grid().h, u_ref_), s.viscosity / s.density, s.density),
        coupling_(model.structure(), model.grid(), units_, collision_, s.kernel, model.drive()),
        mass0_(coupling_.fluid().total_mass()) {
    model.mark_section_nodes(model.grid(), coupling_.diagnostic_nodes());
  }

  [[nodiscard]] double dt() const { return units_.dt(); }
  /// One step; `fields`: whether anything but section() reads the fields after it.
  void step(bool fields) { coupling_.step(fields); }
  [[nodiscard]] double time() const { return coupling_.time(); }
  [[nodiscard]] double ib_seconds() const { return coupling_.ib_seconds(); }
  [[nodiscard]] std::string describe() const {
    return fmt::format("collision {}; {}", lbm::collision_name(collision_.kind), units_.report(u_ref_));
  }
  /// The fluid (node fields, lattice units).
  [[nodiscard]] const lbm::Fluid<typename Case::Lattice>& fluid() const { return coupling_.fluid(); }

  /// Q and P at the model's section, in physical units (node fields), from
  /// the moments the step made where needed: the section's nodes are among
  /// them (Case::mark_section_nodes; tests/apps/test_sections.cpp).
  [[nodiscard]] typename Case::Sample section(const Case& model, const Points<D>& X) const {
    const auto& f = coupling_.fluid();
    auto s = model.measure(X, f.grid(), f.velocity_where_needed().component(Case::flux_axis),
                           f.density_where_needed().component(0), {}, {});
    s.flux = units_.velocity_to_physical(s.flux);
    s.pressure = units_.pressure_to_physical(s.pressure);  // affine in the density: the mean maps to the mean
    return s;
  }
  /// Q, P and the width at the model's sections [first, first + count), physical units.
  void sections(const Case& model, const Points<D>& X, int first, int count, std::vector<TubeSample>& out) const
    requires HasTubeSections<Case>
  {
    const auto& f = coupling_.fluid();
    model.measure_sections(first, count, X, f.grid(), f.velocity().component(Case::flux_axis), f.density().component(0),
                           {}, {}, out);
    for (auto& s : out) {
      s.flux = units_.velocity_to_physical(s.flux);
      s.pressure = units_.pressure_to_physical(s.pressure);
    }
  }
  /// The Mach and finiteness guard (exit 3), and the mass bookkeeping.
  void check() {
    const double ma = coupling_.fluid().max_speed() * std::sqrt(3.0);
    if (!std::isfinite(ma)) throw NumericalError(fmt::format("t = {:.6g} s: the velocity is not finite", time()));
    max_mach_ = std::max(max_mach_, ma);
    if (ma > mach_limit_)
      throw NumericalError(fmt::format("t = {:.6g} s: Mach number {:.4f} exceeds lbm.mach_limit = {} (lower lbm.mach)",
                                       time(), ma, mach_limit_));
    max_mass_drift_ = std::max(max_mass_drift_, mass_drift());
  }
  void snapshot(Snapshot<D>& s) const {
    const auto& f = coupling_.fluid();
    const auto& g = f.grid();
    const double vscale = units_.velocity_to_physical(1.0);
    const auto& u = f.velocity();
    const auto& rho = f.density();
    // Node by node, on all threads: it is taken at every check (the state a
    // numerical failure saves).
    const auto n = static_cast<std::ptrdiff_t>(g.storage_size());
    for (int d = 0; d < D; ++d) {
      const double* in = u.component(d);
      double* out = s.u.component(d);
#pragma omp parallel for simd schedule(static)
      for (std::ptrdiff_t i = 0; i < n; ++i) out[i] = in[i] * vscale;
    }
    const double* r = rho.component(0);
    double* p = s.p.component(0);
    const lbm::UnitConverter units = units_;
#pragma omp parallel for simd schedule(static)
    for (std::ptrdiff_t i = 0; i < n; ++i) p[i] = units.pressure_to_physical(r[i]);
  }
  void summarize(nlohmann::json& j) const {
    const double drift = mass_drift();
    j["max_mach"] = max_mach_;
    j["mass_drift_rel"] = drift;
    j["mass_drift_rel_max"] = std::max(max_mass_drift_, drift);
    j["tau"] = units_.tau();
    j["nu_lb"] = units_.nu_lb();
    j["grid_reynolds_u_ref"] = units_.grid_reynolds(u_ref_);
    j["collision"] = lbm::collision_name(collision_.kind);
    j["precision"] = lbm::precision_name(collision_.precision);
    j["lattice"] = D == 2 ? "D2Q9" : "D3Q19";
  }
  void summarize_failure(nlohmann::json& j) const { j["max_mach"] = max_mach_; }
  StateArrays state() { return coupling_.state(); }
  void restored(long steps, double ib_seconds) { coupling_.restored(steps, ib_seconds); }
  /// The guard's maxima over the run (HasCheckpointState).
  std::array<CheckpointScalar, 2> checkpoint_scalars() {
    return {{{"solver.max_mach", &max_mach_}, {"solver.max_mass_drift", &max_mass_drift_}}};
  }

 private:
  static lbm::CollisionParams collision_params(const Config& c) {
    lbm::CollisionParams p;
    p.kind = lbm::collision_from_name(c.choice("lbm.collision", {"bgk", "trt", "regularized"}));
    p.trt_magic = c.positive("lbm.trt_magic");
    p.precision = lbm::precision_from_name(c.choice("lbm.precision", {"double", "single"}));
    return p;
  }
  static double lbm_dt(Config& c, const RunSettings& s, double h, double u_ref) {
    double dt = 0.0;
    if (c.is_auto("time.dt")) {
      dt = lbm::UnitConverter::dt_for_mach(c.real_in("lbm.mach", 0.0, 0.5), u_ref, h);
      c.resolve("time.dt", exact(dt));
    } else {
      dt = c.positive("time.dt");
    }
    s.check_dt(c, dt);
    return dt;
  }
  [[nodiscard]] double mass_drift() const { return std::abs(coupling_.fluid().total_mass() - mass0_) / mass0_; }

  double u_ref_, mach_limit_;
  lbm::CollisionParams collision_;
  lbm::UnitConverter units_;
  LbmCoupling<typename Case::Lattice> coupling_;
  double mass0_;
  double max_mach_ = 0.0, max_mass_drift_ = 0.0;
};

}  // namespace vpump
