#pragma once
// The spectral solver of a model: Peskin's IB method on the MAC grid
// (docs/model.md; docs/validation.md for its default dt); a Solver (apps/model_case.hpp).
#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "apps/coupling.hpp"
#include "apps/model_case.hpp"
#include "apps/run_settings.hpp"
#include "core/config.hpp"
#include "core/error.hpp"

namespace vpump {

template <Model Case>
class SpectralSolver {
 public:
  static constexpr int D = Case::D;
  static constexpr const char* name = "spectral";
  static constexpr const char* program = "vpump_spectral";

  SpectralSolver(Config& c, const RunSettings& s, Case& model)
      : cfl_limit_(c.positive("spectral.cfl_limit")),
        coupling_(model.structure(), model.grid(), s.density, s.viscosity / s.density, spectral_dt(c, s, model.grid()),
                  s.kernel, model.drive(), c.choice("spectral.coupling", {"staggered", "collocated"}) == "collocated"),
        node_u_(model.grid()),
        node_p_(model.grid()) {}

  [[nodiscard]] double dt() const { return coupling_.fluid().dt(); }
  void step(bool /*fields: the spectral fluid always has them*/) {
    coupling_.step();
    nodes_valid_ = false;
  }
  [[nodiscard]] double time() const { return coupling_.time(); }
  [[nodiscard]] double ib_seconds() const { return coupling_.ib_seconds(); }
  [[nodiscard]] std::string describe() const {
    return fmt::format("MAC grid, {} IB, midpoint step, dt = {:.6g} s", coupling_name(), coupling_.fluid().dt());
  }
  /// Q and P straight from the MAC velocity and the cell-centred pressure.
  [[nodiscard]] typename Case::Sample section(const Case& model, const Points<D>& X) {
    auto& f = coupling_.fluid();
    const auto [u_offset, p_offset] = layout();
    return model.measure(X, f.grid(), f.velocity().component(Case::flux_axis), f.pressure().component(0), u_offset,
                         p_offset);
  }
  void sections(const Case& model, const Points<D>& X, int first, int count, std::vector<TubeSample>& out)
    requires HasTubeSections<Case>
  {
    auto& f = coupling_.fluid();
    const auto [u_offset, p_offset] = layout();
    model.measure_sections(first, count, X, f.grid(), f.velocity().component(Case::flux_axis), f.pressure().component(0),
                           u_offset, p_offset, out);
  }
  void check() {
    auto& f = coupling_.fluid();
    const double cfl = f.max_speed() * f.dt() / f.grid().h;
    if (!std::isfinite(cfl)) throw NumericalError(fmt::format("t = {:.6g} s: the velocity is not finite", time()));
    max_cfl_ = std::max(max_cfl_, cfl);
    if (cfl > cfl_limit_)
      throw NumericalError(fmt::format("t = {:.6g} s: CFL number {:.3f} exceeds spectral.cfl_limit = {} (lower time.dt)",
                                       time(), cfl, cfl_limit_));
    max_divergence_ = std::max(max_divergence_, f.max_divergence());
  }
  void snapshot(Snapshot<D>& s) {
    update_nodes();
    s.u = node_u_;
    s.p = node_p_;
  }
  void summarize(nlohmann::json& j) const {
    j["max_cfl"] = max_cfl_;
    j["max_divergence"] = max_divergence_;
    j["coupling"] = coupling_name();
  }
  void summarize_failure(nlohmann::json& j) const { j["max_cfl"] = max_cfl_; }
  StateArrays state() { return coupling_.state(); }
  void restored(long steps, double ib_seconds) {
    coupling_.restored(steps, ib_seconds);
    nodes_valid_ = false;
  }
  /// The guard's maxima over the run (HasCheckpointState).
  std::array<CheckpointScalar, 2> checkpoint_scalars() {
    return {{{"solver.max_cfl", &max_cfl_}, {"solver.max_divergence", &max_divergence_}}};
  }

 private:
  [[nodiscard]] const char* coupling_name() const { return coupling_.collocated() ? "collocated" : "staggered"; }
  /// Where the flux component's and the pressure's node 0 sit, in meshwidths:
  /// u_a half a cell off the node in every direction but a, p cell-centred.
  static std::pair<std::array<double, D>, std::array<double, D>> layout() {
    std::array<double, D> u_offset{}, p_offset{};
    for (int d = 0; d < D; ++d) {
      u_offset[d] = d == Case::flux_axis ? 0.0 : 0.5;
      p_offset[d] = 0.5;
    }
    return {u_offset, p_offset};
  }
  static double spectral_dt(Config& c, const RunSettings& s, const Grid<D>& grid) {
    // The real-to-complex transforms and the MAC symbols assume even cell counts.
    for (int d = 0; d < D; ++d)
      if (grid.cells[d] % 2 != 0) c.reject("domain.cells", "even cell counts for vpump_spectral");
    double dt = Case::spectral_dt;
    if (c.is_auto("time.dt")) c.resolve("time.dt", exact(dt));
    else dt = c.positive("time.dt");
    s.check_dt(c, dt);
    return dt;
  }
  void update_nodes() {
    if (nodes_valid_) return;
    auto& f = coupling_.fluid();
    f.velocity_at_nodes(node_u_);
    f.pressure_at_nodes(node_p_);
    nodes_valid_ = true;
  }

  double cfl_limit_;
  SpectralCoupling<D> coupling_;
  VectorField<D> node_u_;
  ScalarField<D> node_p_;
  bool nodes_valid_ = false;
  double max_cfl_ = 0.0, max_divergence_ = 0.0;
};

}  // namespace vpump
