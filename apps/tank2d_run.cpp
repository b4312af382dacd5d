// The tank2d run loop shared by both solvers (spec/model.md §2, §5, §6).
#include "apps/tank2d_run.hpp"

#include <omp.h>

#include <chrono>
#include <cmath>
#include <fmt/format.h>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "apps/coupling.hpp"
#include "apps/progress.hpp"
#include "apps/run_folder.hpp"
#include "apps/schema.hpp"
#include "core/error.hpp"
#include "geometry/tank2d.hpp"
#include "ib/kernels.hpp"
#include "ib/section.hpp"
#include "output/series.hpp"
#include "output/summary.hpp"
#include "output/vtk_writer.hpp"

namespace vpump {

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }
std::string exact(double v) { return fmt::format("{:.17g}", v); }

/// What both solvers read from the configuration, validated before any file is written.
struct RunSettings {
  Tank2DParams model;
  double density = 1.0;
  double viscosity = 0.01;
  double t_end = 50.0;
  DeltaKernel kernel;
  double sample_interval = 0.001;
  long check_interval = 10;
  double field_interval = 0.0;
  std::string out;

  /// Either solver's step, derived or given, must fit in the run.
  void check_dt(const Config& c, double dt) const {
    if (dt > t_end) c.reject("time.dt", fmt::format("a step no longer than time.t_end = {} s", t_end));
  }

  static RunSettings from_config(Config& c, const std::string& out_option, const std::string& program) {
    RunSettings s;
    const std::string name = c.choice("model.name", {"tank2d", "loop3d"});
    if (name != "tank2d")
      c.reject("model.name", fmt::format("tank2d ({} does not run loop3d yet: the 3D loop model is issue #4)", program));
    s.model = Tank2DParams::from_config(c);
    s.density = c.positive("fluid.density");
    s.viscosity = c.positive("fluid.viscosity");
    s.t_end = c.positive("time.t_end");
    s.kernel = make_kernel(c.choice("ib.kernel", kernel_names()));
    s.sample_interval = c.positive("diagnostics.sample_interval");
    s.check_interval = c.integer("diagnostics.check_interval");
    if (s.check_interval < 1) c.reject("diagnostics.check_interval", "a whole number of steps >= 1");
    s.field_interval = c.real("output.field_interval");
    if (s.field_interval < 0) c.reject("output.field_interval", "0 (no fields) or a positive interval in s");
    s.out = run_folder_path(out_option, c);
    // Resolve the derived defaults so config.resolved.ini shows what was used.
    c.resolve("pump.start", exact(s.model.pump_start));
    c.resolve("pump.end", exact(s.model.pump_end));
    c.resolve("tank2d.tube_start", exact(s.model.tube_start));
    c.resolve("tank2d.tube_end", exact(s.model.tube_end));
    c.resolve("diagnostics.flux_x", exact(s.model.flux_x));
    return s;
  }
};

/// 2D vorticity dv/dx - du/dy of node velocities, central differences, periodic.
std::vector<double> vorticity(const VectorField<2>& u) {
  const Grid<2>& g = u.grid();
  const int nx = g.cells[0], ny = g.cells[1];
  std::vector<double> w(g.size());
  const double* ux = u.component(0);
  const double* uy = u.component(1);
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const double dvdx = uy[g.index(g.wrap(i + 1, 0), j)] - uy[g.index(g.wrap(i - 1, 0), j)];
      const double dudy = ux[g.index(i, g.wrap(j + 1, 1))] - ux[g.index(i, g.wrap(j - 1, 1))];
      w[static_cast<std::size_t>(j) * nx + i] = (dvdx - dudy) / (2.0 * g.h);
    }
  return w;
}

/// A state in physical units at the nodes: what pictures and failure dumps show.
struct Snapshot {
  VectorField<2> u;    // cm/s
  ScalarField<2> p;    // dyn/cm^2
  Points<2> X;
  double t = 0.0;
};

/// Fields and markers for ParaView.
class FieldWriter {
 public:
  explicit FieldWriter(const RunFolder& folder) : folder_(folder), pvd_(folder.fields + "/tank2d.pvd") {}

  void write(const std::string& tag, const Snapshot& s, const Structure<2>& structure) {
    const auto& g = s.u.grid();
    const std::size_t n = g.size();
    NodeArray vel{"velocity", 3, std::vector<double>(3 * n, 0.0)};
    NodeArray p{"pressure", 1, std::vector<double>(n)};
    for (int j = 0; j < g.cells[1]; ++j)
      for (int i = 0; i < g.cells[0]; ++i) {
        const std::size_t idx = g.index(i, j), out = static_cast<std::size_t>(j) * g.cells[0] + i;
        vel.values[3 * out] = s.u.component(0)[idx];
        vel.values[3 * out + 1] = s.u.component(1)[idx];
        p.values[out] = s.p.component(0)[idx];
      }
    NodeArray w{"vorticity", 1, vorticity(s.u)};
    const std::string vti = fmt::format("fluid_{}.vti", tag), vtp = fmt::format("markers_{}.vtp", tag);
    write_vti(folder_.fields + "/" + vti, {g.cells[0], g.cells[1], 1}, g.h, {vel, p, w});

    std::vector<double> pts(3 * structure.size(), 0.0);
    NodeArray tether{"tether_displacement", 1, std::vector<double>(structure.size())};
    for (int k = 0; k < structure.size(); ++k) {
      pts[3 * k] = s.X(0, k);
      pts[3 * k + 1] = s.X(1, k);
      tether.values[k] = (structure.target.col(k) - s.X.col(k)).norm();
    }
    std::vector<std::vector<int>> lines;
    for (const auto& grp : structure.groups) {
      std::vector<int> line;
      for (int k = 0; k < grp.count; ++k) line.push_back(grp.first + k);
      if (grp.closed) line.push_back(grp.first);
      lines.push_back(line);
    }
    write_vtp(folder_.fields + "/" + vtp, pts, lines, {tether});
    pvd_.add(s.t, vti, 0);
    pvd_.add(s.t, vtp, 1);
  }

 private:
  RunFolder folder_;
  PvdCollection pvd_;
};

/// The LBM side: D2Q9 with Guo forcing, dt from the Mach target.
class LbmSolver {
 public:
  static constexpr const char* name = "lbm";
  static constexpr const char* program = "vpump_lbm";

  LbmSolver(Config& c, const RunSettings& s, Tank2D& model)
      : u_ref_(c.positive("lbm.u_ref")),
        mach_limit_(c.real_in("lbm.mach_limit", 0.0, 1.0)),
        collision_(collision_params(c)),
        units_(model.grid.h, lbm_dt(c, s, model.grid.h, u_ref_), s.viscosity / s.density, s.density),
        coupling_(model.structure, model.grid, units_, collision_, s.kernel,
                  [&model](double t, Points<2>& Z) { model.pump.update_targets(t, Z); }),
        mass0_(coupling_.fluid().total_mass()) {}

  [[nodiscard]] double dt() const { return units_.dt(); }
  void step() { coupling_.step(); }
  [[nodiscard]] double time() const { return coupling_.time(); }
  [[nodiscard]] double ib_seconds() const { return coupling_.ib_seconds(); }
  [[nodiscard]] std::string describe() const {
    return fmt::format("collision {}; {}", lbm::collision_name(collision_.kind), units_.report(u_ref_));
  }

  /// Q and P at the flux section, in physical units.
  [[nodiscard]] SectionSample section(const Tank2D& model) const {
    const auto& f = coupling_.fluid();
    SectionSample s = measure_section(model.section, model.structure.position, f.velocity(), f.density());
    s.flux = units_.velocity_to_physical(s.flux);
    s.pressure = units_.pressure_to_physical(s.pressure);
    return s;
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
  void snapshot(Snapshot& s) const {
    const auto& f = coupling_.fluid();
    const auto& g = f.grid();
    const double vscale = units_.velocity_to_physical(1.0);
    for (std::size_t i = 0; i < g.storage_size(); ++i) {
      for (int d = 0; d < 2; ++d) s.u.component(d)[i] = f.velocity().component(d)[i] * vscale;
      s.p.component(0)[i] = units_.pressure_to_physical(f.density().component(0)[i]);
    }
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
  }
  void summarize_failure(nlohmann::json& j) const { j["max_mach"] = max_mach_; }

 private:
  static lbm::CollisionParams collision_params(const Config& c) {
    lbm::CollisionParams p;
    p.kind = lbm::collision_from_name(c.choice("lbm.collision", {"bgk", "trt", "regularized"}));
    p.trt_magic = c.positive("lbm.trt_magic");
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
  LbmCoupling<lbm::D2Q9> coupling_;
  double mass0_;
  double max_mach_ = 0.0, max_mass_drift_ = 0.0;
};

/// The spectral side: Peskin's IB method on the MAC grid (docs/spectral.md for its default dt).
class SpectralSolver {
 public:
  static constexpr const char* name = "spectral";
  static constexpr const char* program = "vpump_spectral";

  SpectralSolver(Config& c, const RunSettings& s, Tank2D& model)
      : cfl_limit_(c.positive("spectral.cfl_limit")),
        coupling_(model.structure, model.grid, s.density, s.viscosity / s.density, spectral_dt(c, s), s.kernel,
                  [&model](double t, Points<2>& Z) { model.pump.update_targets(t, Z); }),
        node_u_(model.grid),
        node_p_(model.grid) {}

  [[nodiscard]] double dt() const { return coupling_.fluid().dt(); }
  void step() {
    coupling_.step();
    nodes_valid_ = false;
  }
  [[nodiscard]] double time() const { return coupling_.time(); }
  [[nodiscard]] double ib_seconds() const { return coupling_.ib_seconds(); }
  [[nodiscard]] std::string describe() const {
    return fmt::format("MAC grid, midpoint step, dt = {:.6g} s", coupling_.fluid().dt());
  }
  /// Q and P straight from the MAC u_x (at (i, j + 1/2) h) and the cell-centred pressure.
  [[nodiscard]] SectionSample section(const Tank2D& model) {
    auto& f = coupling_.fluid();
    return measure_section(model.section, model.structure.position, f.grid(), f.velocity().component(0),
                           f.pressure().component(0), SectionLayout{{0.0, 0.5}, {0.5, 0.5}});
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
  void snapshot(Snapshot& s) {
    update_nodes();
    s.u = node_u_;
    s.p = node_p_;
  }
  void summarize(nlohmann::json& j) const {
    j["max_cfl"] = max_cfl_;
    j["max_divergence"] = max_divergence_;
  }
  void summarize_failure(nlohmann::json& j) const { j["max_cfl"] = max_cfl_; }

 private:
  static double spectral_dt(Config& c, const RunSettings& s) {
    // The real-to-complex transforms and the MAC symbols assume even cell counts.
    if (s.model.cells[0] % 2 != 0 || s.model.cells[1] % 2 != 0)
      c.reject("domain.cells", "even cell counts for vpump_spectral");
    // The paper's step, 0.00195 s (spec/model.md §6), blows up on tank2d at
    // 512x128, and 0.001 s passes the CFL limit at 2.15 Hz after 27 s
    // (docs/spectral.md); 0.0005 s is the default.
    double dt = 0.0005;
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
  SpectralCoupling<2> coupling_;
  VectorField<2> node_u_;
  ScalarField<2> node_p_;
  bool nodes_valid_ = false;
  double max_cfl_ = 0.0, max_divergence_ = 0.0;
};

/// A marker outside the periodic box stops the run (exit 3).
void check_markers(const Points<2>& X, const Grid<2>& grid, double t) {
  const auto L = grid.length();
  for (int k = 0; k < X.cols(); ++k)
    for (int d = 0; d < 2; ++d)
      if (!(X(d, k) >= 0.0 && X(d, k) < L[d]))
        throw NumericalError(fmt::format("t = {:.6g} s: marker {} left the box at ({}, {})", t, k, X(0, k), X(1, k)));
}

template <class Solver>
int run_tank2d(const RunOptions& options) {
  const auto wall0 = Clock::now();
  Config config = Config::load(options.config, options.overrides, vpump_schema());
  const RunSettings settings = RunSettings::from_config(config, options.out, Solver::program);
  Tank2D model = build_tank2d(settings.model);
  Solver solver(config, settings, model);  // may still refuse input (tau), before anything is written
  const double dt = solver.dt();
  const long steps = static_cast<long>(std::ceil(settings.t_end / dt - 1e-9));
  const double period = model.params.timing.period();

  const RunFolder folder = RunFolder::create(settings.out, config, settings.field_interval > 0);
  if (!options.quiet) {
    std::cerr << fmt::format("{}: tank2d {}x{}, h = {:.6g} cm, {} markers, {} pumped, kernel {}\n", Solver::program,
                             model.grid.cells[0], model.grid.cells[1], model.grid.h, model.structure.size(),
                             model.pump.pumped_points(), settings.kernel.name());
    std::cerr << "  " << solver.describe() << ", " << steps << " steps -> " << folder.path << "\n";
  }

  SeriesFile series(folder.file("series.h5"), {"time", "flux", "pressure", "width"}, {"s", "cm^2/s", "dyn/cm^2", "cm"});
  series.attribute("dt", dt);
  series.attribute("flux_x", model.section.x);
  std::unique_ptr<FieldWriter> fields;
  if (settings.field_interval > 0) fields = std::make_unique<FieldWriter>(folder);

  double flux_integral = 0.0;
  std::vector<double> period_integral(static_cast<std::size_t>(std::ceil(settings.t_end / period)) + 2, 0.0);
  const long sample_every = std::max(1L, std::lround(settings.sample_interval / dt));
  const long field_every = settings.field_interval > 0 ? std::max(1L, std::lround(settings.field_interval / dt)) : 0;
  Snapshot last{VectorField<2>(model.grid), ScalarField<2>(model.grid), model.structure.position, 0.0};
  solver.snapshot(last);
  int field_count = 0;
  auto sample = [&](const SectionSample& s) { series.append({solver.time(), s.flux, s.pressure, s.y_upper - s.y_lower}); };
  sample(solver.section(model));
  if (fields) fields->write(fmt::format("{:06d}", field_count++), last, model.structure);
  Progress progress(settings.t_end, steps, options.quiet);
  const auto loop0 = Clock::now();

  nlohmann::json summary = {{"solver", Solver::name}, {"model", "tank2d"}, {"dt", dt}};
  try {
    for (long n = 1; n <= steps; ++n) {
      solver.step();
      const SectionSample s = solver.section(model);
      if (!std::isfinite(s.flux) || !std::isfinite(s.pressure))
        throw NumericalError(fmt::format("t = {:.6g} s: the flux or pressure at the section is not finite", solver.time()));
      flux_integral += s.flux * dt;
      period_integral[static_cast<std::size_t>((solver.time() - 0.5 * dt) / period)] += s.flux * dt;
      if (n % sample_every == 0 || n == steps) sample(s);
      if (n % settings.check_interval == 0 || n == steps) {
        solver.check();
        check_markers(model.structure.position, model.grid, solver.time());
        last.X = model.structure.position;
        last.t = solver.time();
        solver.snapshot(last);
      }
      if (field_every > 0 && n % field_every == 0) {
        Snapshot now{VectorField<2>(model.grid), ScalarField<2>(model.grid), model.structure.position, solver.time()};
        solver.snapshot(now);
        fields->write(fmt::format("{:06d}", field_count++), now, model.structure);
      }
      if (n % 20000 == 0) series.flush();
      progress.update(solver.time(), n);
    }
  } catch (const NumericalError& e) {
    // The last state that passed the guards first, then the series and a summary saying what happened.
    if (!fields) fields = std::make_unique<FieldWriter>(RunFolder::create(settings.out, config, true));
    fields->write("last_finite", last, model.structure);
    series.flush();
    summary["status"] = "numerical_failure";
    summary["error"] = e.what();
    summary["steps"] = std::lround(solver.time() / dt);
    summary["t_failed"] = solver.time();
    summary["last_finite_time"] = last.t;
    summary["wall_seconds"] = seconds_since(wall0);
    solver.summarize_failure(summary);
    write_json(folder.file("summary.json"), summary);
    throw;
  }
  series.flush();
  const double loop_seconds = seconds_since(loop0);

  // Net flow over the run, and over the last whole periods (the last fifth of them, at least one).
  const long whole = static_cast<long>(std::floor(settings.t_end / period + 1e-9));
  const long used = whole > 0 ? std::max(1L, whole / 5) : 0;
  double last_sum = 0.0;
  for (long p = whole - used; p < whole; ++p) last_sum += period_integral[p];
  std::vector<double> period_means;
  for (long p = 0; p < whole; ++p) period_means.push_back(period_integral[p] / period);
  const double cells = static_cast<double>(model.grid.size());
  const double net = flux_integral / solver.time();

  summary["status"] = "completed";
  summary["steps"] = steps;
  summary["t_end"] = solver.time();
  summary["net_flow"] = net;
  summary["net_flow_last_periods"] = used > 0 ? nlohmann::json(last_sum / (used * period)) : nlohmann::json(nullptr);
  summary["periods_used"] = used;
  summary["period_mean_flux"] = period_means;
  summary["wall_seconds"] = seconds_since(wall0);
  summary["kernel"] = settings.kernel.name();
  summary["cells"] = {model.grid.cells[0], model.grid.cells[1]};
  summary["h"] = model.grid.h;
  summary["markers"] = model.structure.size();
  summary["frequency"] = model.params.timing.frequency;
  summary["flux_x"] = model.section.x;
  summary["threads"] = omp_get_max_threads();
  summary["steps_per_second"] = steps / loop_seconds;
  summary["mlups"] = cells * steps / loop_seconds / 1e6;
  summary["ib_fraction"] = solver.ib_seconds() / loop_seconds;
  solver.summarize(summary);
  write_json(folder.file("summary.json"), summary);
  if (!options.quiet)
    std::cerr << fmt::format("  net flow {:+.5g} cm^2/s (last {} periods {}), {:.1f} MLUPS, IB {:.0f}% of the step, {:.1f} s\n",
                             net, used, summary["net_flow_last_periods"].dump(), cells * steps / loop_seconds / 1e6,
                             100.0 * solver.ib_seconds() / loop_seconds, seconds_since(wall0));
  return 0;
}

}  // namespace

int run_lbm(const RunOptions& options) { return run_tank2d<LbmSolver>(options); }
int run_spectral(const RunOptions& options) { return run_tank2d<SpectralSolver>(options); }

}  // namespace vpump
