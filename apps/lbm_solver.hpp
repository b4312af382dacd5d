#pragma once
// The LBM solver of a model: D2Q9 or D3Q19 with Guo forcing, dt from the Mach
// target (docs/model.md, the LBM); a Solver (apps/model_case.hpp).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <iterator>
#include <optional>
#include <type_traits>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "apps/coupling.hpp"
#include "apps/model_case.hpp"
#include "apps/run_settings.hpp"
#include "apps/slab_gather.hpp"
#include "core/comm.hpp"
#include "core/slabs.hpp"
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

  /// Under a launcher with several ranks, each rank holds one slab of the
  /// lattice (core/slabs.hpp) and every call below is collective: all ranks
  /// make it, in the same order; the results are the same bits as on one
  /// process, on every rank (the fields and state arrays on rank 0).
  LbmSolver(Config& c, const RunSettings& s, Case& model)
      : u_ref_(c.positive("lbm.u_ref")),
        mach_limit_(c.real_in("lbm.mach_limit", 0.0, 1.0)),
        collision_(collision_params(c)),
        scaling_(c.choice("lbm.scaling", {"acoustic", "diffusive"})),
        units_(model.grid().h, lbm_dt(c, s, model.grid(), u_ref_, scaling_ == "diffusive"), s.viscosity / s.density,
               s.density),
        slabs_(decompose(model.grid(), s.kernel, model.structure().position)),
        coupling_(model.structure(), model.grid(), units_, collision_, s.kernel, model.drive(),
                  slabs_ ? &*slabs_ : nullptr),
        mass0_(coupling_.fluid().total_mass()) {
    std::vector<std::uint8_t> mask(model.grid().storage_size(), 0);
    model.mark_section_nodes(model.grid(), mask);
    coupling_.set_diagnostic_nodes(mask);
    if (slabs_) {
      gather_.emplace(*slabs_);
      gather_->select_nodes(mask);
      flux_ = ScalarField<D>(model.grid());
      rho_ = ScalarField<D>(model.grid(), 1.0);
    }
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
  [[nodiscard]] typename Case::Sample section(const Case& model, const Points<D>& X) {
    const auto& f = coupling_.fluid();
    typename Case::Sample s{};
    if (gather_) {
      // The section's nodes gathered to rank 0, measured there, and the
      // sample sent to all (the guards and the net flow run on every rank).
      gather_->gather_nodes(f.velocity_where_needed().component(Case::flux_axis), f.density_where_needed().component(0),
                            flux_.component(0), rho_.component(0));
      if (comm::rank() == 0) s = model.measure(X, slabs_->global(), flux_.component(0), rho_.component(0), {}, {});
      broadcast(s);
    } else {
      s = model.measure(X, f.grid(), f.velocity_where_needed().component(Case::flux_axis),
                        f.density_where_needed().component(0), {}, {});
    }
    s.flux = units_.velocity_to_physical(s.flux);
    s.pressure = units_.pressure_to_physical(s.pressure);  // affine in the density: the mean maps to the mean
    return s;
  }
  /// Q, P and the width at the model's sections [first, first + count), physical units.
  void sections(const Case& model, const Points<D>& X, int first, int count, std::vector<TubeSample>& out)
    requires HasTubeSections<Case>
  {
    const auto& f = coupling_.fluid();
    if (gather_) {
      gather_->gather(f.velocity().component(Case::flux_axis), flux_.component(0));
      gather_->gather(f.density().component(0), rho_.component(0));
      out.resize(count);
      if (comm::rank() == 0)
        model.measure_sections(first, count, X, slabs_->global(), flux_.component(0), rho_.component(0), {}, {}, out);
      for (auto& sample : out) broadcast(sample);
    } else {
      model.measure_sections(first, count, X, f.grid(), f.velocity().component(Case::flux_axis),
                             f.density().component(0), {}, {}, out);
    }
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
  void snapshot(Snapshot<D>& s) {
    const auto& f = coupling_.fluid();
    if (gather_) {
      // The whole fields on rank 0 (the only one that writes them).
      for (int d = 0; d < D; ++d) gather_->gather(f.velocity().component(d), s.u.component(d));
      gather_->gather(f.density().component(0), s.p.component(0));
      if (comm::rank() == 0) to_physical(s, s.u, s.p);
      return;
    }
    to_physical(s, f.velocity(), f.density());
  }
  /// s.u and s.p from a velocity and a density in lattice units (which may be s's own fields).
  void to_physical(Snapshot<D>& s, const VectorField<D>& u, const ScalarField<D>& rho) const {
    const auto& g = s.u.grid();
    const double vscale = units_.velocity_to_physical(1.0);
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
    j["scaling"] = scaling_;
    j["tau"] = units_.tau();
    j["nu_lb"] = units_.nu_lb();
    j["grid_reynolds_u_ref"] = units_.grid_reynolds(u_ref_);
    j["collision"] = lbm::collision_name(collision_.kind);
    j["precision"] = lbm::precision_name(collision_.precision);
    j["lattice"] = D == 2 ? "D2Q9" : "D3Q19";
    if (const auto* halo = coupling_.fluid().halo()) {
      // Rank 0's exchange of populations: its time and what it sends per step.
      const std::size_t value = collision_.precision == lbm::Precision::single ? sizeof(float) : sizeof(double);
      j["halo"] = {{"seconds", halo->seconds()},
                   {"exchanges", halo->exchanges()},
                   {"bytes_per_step", halo->bytes_per_step(value)},
                   {"populations_per_face", halo->populations_per_face()},
                   {"slab_begins", slabs_->begins()},
                   {"ghost_units", slabs_->ghost()}};
    }
  }
  void summarize_failure(nlohmann::json& j) const { j["max_mach"] = max_mach_; }
  /// The state arrays as one process has them (the whole grid, its
  /// layout and pads): on a slab, gathered to rank 0, and the arrays a
  /// restart reads on every rank.
  StateArrays state() {
    StateArrays local = coupling_.state();
    if (!gather_) return local;
    if (global_.empty()) {
      for (const StateArray& a : local) global_.emplace_back(global_size(a), a.name == "density" ? 1.0 : 0.0);
    }
    StateArrays out;
    for (std::size_t i = 0; i < local.size(); ++i) {
      for_each_component(local[i], [&](const double* l, std::size_t c) { gather_->gather(l, global_[i].data() + c); });
      out.push_back({local[i].name, global_[i].data(), global_[i].size()});
    }
    return out;
  }
  /// After a restart read state() back: a slab takes its own units of it.
  void restored(long steps, double ib_seconds) {
    if (gather_) {
      StateArrays local = coupling_.state();
      for (std::size_t i = 0; i < local.size(); ++i)
        for_each_component(local[i], [&](double* l, std::size_t c) { gather_->take(global_[i].data() + c, l); });
    }
    coupling_.restored(steps, ib_seconds);
  }
  /// The slabs of a distributed run (nullptr on one process).
  [[nodiscard]] const Slabs<D>* slabs() const { return slabs_ ? &*slabs_ : nullptr; }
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
  /// Acoustic scaling: lbm.mach at u_ref on this grid (dt ~ h, tau - 1/2 ~ 1/h).
  /// Diffusive scaling: the tau of acoustic scaling on the reference grid of
  /// lbm.reference_nx cells along x, kept on every grid (dt ~ h^2, Ma ~ h): the
  /// route to the incompressible limit (docs/model.md).
  static double lbm_dt(Config& c, const RunSettings& s, const Grid<D>& grid, double u_ref, bool diffusive) {
    double dt = 0.0;
    const double h = grid.h;
    long ref_nx = Case::lbm_reference_nx;
    if (!c.is_auto("lbm.reference_nx")) {
      ref_nx = c.integer("lbm.reference_nx");
      if (ref_nx < 1 || ref_nx > 1 << 16) c.reject("lbm.reference_nx", "a whole number of cells in [1, 65536]");
    }
    c.resolve("lbm.reference_nx", std::to_string(ref_nx));
    if (c.is_auto("time.dt")) {
      const double mach = c.real_in("lbm.mach", 0.0, 0.5);
      if (diffusive) {
        const double h_ref = h * grid.cells[0] / static_cast<double>(ref_nx);
        dt = lbm::UnitConverter::dt_for_mach(mach, u_ref, h_ref) * (h / h_ref) * (h / h_ref);
      } else {
        dt = lbm::UnitConverter::dt_for_mach(mach, u_ref, h);
      }
      c.resolve("time.dt", exact(dt));
    } else {
      dt = c.positive("time.dt");
    }
    s.check_dt(c, dt);
    return dt;
  }
  [[nodiscard]] double mass_drift() const { return std::abs(coupling_.fluid().total_mass() - mass0_) / mass0_; }
  /// The slabs when several ranks run: the ghost units as wide as the
  /// kernel's stencils reach beyond a slab (and one for the populations),
  /// and the slabs sized for equal work: a unit weighs its nodes plus
  /// kMarkerWeight per marker in it at the start.
  static std::optional<Slabs<D>> decompose(const Grid<D>& grid, const DeltaKernel& kernel, const Points<D>& X) {
    if (comm::size() == 1) return std::nullopt;
    const int n = grid.cells[D - 1];
    std::vector<double> weight(n, static_cast<double>(grid.size() / n));
    for (Eigen::Index k = 0; k < X.cols(); ++k)
      weight[grid.wrap(static_cast<int>(std::floor(X(D - 1, k) / grid.h)), D - 1)] += kMarkerWeight;
    return Slabs<D>(grid, comm::size(), comm::rank(), std::max(1, kernel.support - 1), weight);
  }
  /// A marker's IB work in a step (its stencil, spreading, interpolation and
  /// forces) in units of one node's LBM work: about 23 ns against 4 ns in
  /// 2D, 65 against 8 in 3D, on one thread (docs/performance.md).
  static constexpr double kMarkerWeight = 6.0;
  /// A sample's doubles from rank 0 to all.
  template <class Sample>
  static void broadcast(Sample& s) {
    static_assert(std::is_trivially_copyable_v<Sample> && sizeof(Sample) % sizeof(double) == 0);
    double v[sizeof(Sample) / sizeof(double)];
    std::memcpy(v, &s, sizeof s);
    comm::broadcast(v, std::size(v));
    std::memcpy(&s, v, sizeof s);
  }
  /// The whole grid's size of a slab's state array (its components at the whole grid's stride).
  [[nodiscard]] std::size_t global_size(const StateArray& a) const {
    return a.size / local_stride() * padded_stride(slabs_->global().storage_size());
  }
  [[nodiscard]] std::size_t local_stride() const { return padded_stride(slabs_->local().storage_size()); }
  /// body(component c's local data, c's offset in the whole grid's array) for each component of a.
  template <class Body>
  void for_each_component(const StateArray& a, Body&& body) const {
    const std::size_t ls = local_stride(), gs = padded_stride(slabs_->global().storage_size());
    for (std::size_t c = 0; c < a.size / ls; ++c) body(a.data + c * ls, c * gs);  // a.size: whole strides
  }

  double u_ref_, mach_limit_;
  lbm::CollisionParams collision_;
  std::string scaling_;
  lbm::UnitConverter units_;
  std::optional<Slabs<D>> slabs_;
  LbmCoupling<typename Case::Lattice> coupling_;
  double mass0_;
  // A distributed run's gathers, rank 0's whole-grid flux component and
  // density for the diagnostics, and the whole state arrays (state()).
  std::optional<SlabGather<D>> gather_;
  ScalarField<D> flux_, rho_;
  std::vector<std::vector<double>> global_;
  double max_mach_ = 0.0, max_mass_drift_ = 0.0;
};

}  // namespace vpump
