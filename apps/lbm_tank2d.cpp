// vpump_lbm on model tank2d: the coupled LBM-IB time loop (spec/model.md §5).
#include "apps/lbm_tank2d.hpp"

#include <omp.h>

#include <chrono>
#include <cmath>
#include <fmt/format.h>
#include <iostream>
#include <nlohmann/json.hpp>

#include "apps/progress.hpp"
#include "apps/run_folder.hpp"
#include "apps/schema.hpp"
#include "core/error.hpp"
#include "geometry/tank2d.hpp"
#include "ib/forces.hpp"
#include "ib/interaction.hpp"
#include "ib/kernels.hpp"
#include "ib/section.hpp"
#include "lbm/fluid.hpp"
#include "lbm/units.hpp"
#include "output/series.hpp"
#include "output/summary.hpp"
#include "output/vtk_writer.hpp"

namespace vpump {

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

/// Everything vpump_lbm reads from the configuration, validated before any file is written.
struct LbmSettings {
  Tank2DParams model;
  double density = 1.0;
  double viscosity = 0.01;
  double t_end = 50.0;
  double dt = 0.0;
  double u_ref = 30.0;
  double mach_limit = 0.2;
  lbm::CollisionParams collision;
  DeltaKernel kernel;
  double sample_interval = 0.001;
  long check_interval = 10;
  double field_interval = 0.0;
  std::string out;

  static LbmSettings from_config(Config& c, const std::string& out_option) {
    LbmSettings s;
    const std::string name = c.choice("model.name", {"tank2d", "loop3d"});
    if (name != "tank2d")
      c.reject("model.name", "tank2d (vpump_lbm does not run loop3d yet: the D3Q19 loop model is issue #4)");
    s.model = Tank2DParams::from_config(c);
    s.density = c.positive("fluid.density");
    s.viscosity = c.positive("fluid.viscosity");
    s.t_end = c.positive("time.t_end");
    s.u_ref = c.positive("lbm.u_ref");
    const double h = s.model.h();
    if (c.is_auto("time.dt")) {
      const double mach = c.real_in("lbm.mach", 0.0, 0.5);
      s.dt = lbm::UnitConverter::dt_for_mach(mach, s.u_ref, h);
      c.resolve("time.dt", fmt::format("{:.17g}", s.dt));
    } else {
      s.dt = c.positive("time.dt");
    }
    if (s.dt > s.t_end) c.reject("time.dt", fmt::format("a step no longer than time.t_end = {} s", s.t_end));
    s.mach_limit = c.real_in("lbm.mach_limit", 0.0, 1.0);
    s.collision.kind = lbm::collision_from_name(c.choice("lbm.collision", {"bgk", "trt", "regularized"}));
    s.collision.trt_magic = c.positive("lbm.trt_magic");
    s.kernel = make_kernel(c.choice("ib.kernel", kernel_names()));
    s.sample_interval = c.positive("diagnostics.sample_interval");
    s.check_interval = c.integer("diagnostics.check_interval");
    if (s.check_interval < 1) c.reject("diagnostics.check_interval", "a whole number of steps >= 1");
    s.field_interval = c.real("output.field_interval");
    if (s.field_interval < 0) c.reject("output.field_interval", "0 (no fields) or a positive interval in s");
    s.out = run_folder_path(out_option, c);
    // Resolve the derived defaults so config.resolved.ini shows what was used.
    c.resolve("pump.start", fmt::format("{:.17g}", s.model.pump_start));
    c.resolve("pump.end", fmt::format("{:.17g}", s.model.pump_end));
    c.resolve("tank2d.tube_start", fmt::format("{:.17g}", s.model.tube_start));
    c.resolve("tank2d.tube_end", fmt::format("{:.17g}", s.model.tube_end));
    c.resolve("diagnostics.flux_x", fmt::format("{:.17g}", s.model.flux_x));
    return s;
  }
};

/// 2D vorticity dv/dx - du/dy by central differences on the periodic grid.
std::vector<double> vorticity(const VectorField<2>& u, double scale) {
  const Grid<2>& g = u.grid();
  const int nx = g.cells[0], ny = g.cells[1];
  std::vector<double> w(g.size());
  const double* ux = u.component(0);
  const double* uy = u.component(1);
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const double dvdx = uy[g.index(g.wrap(i + 1, 0), j)] - uy[g.index(g.wrap(i - 1, 0), j)];
      const double dudy = ux[g.index(i, g.wrap(j + 1, 1))] - ux[g.index(i, g.wrap(j - 1, 1))];
      w[static_cast<std::size_t>(j) * nx + i] = (dvdx - dudy) * scale / (2.0 * g.h);
    }
  return w;
}

/// The coupled tank2d run. One step reads like the IB algorithm:
/// interpolate, move the markers, compute the forces, spread, collide and stream.
class LbmTank2D {
 public:
  explicit LbmTank2D(const LbmSettings& s)
      : settings_(s),
        model_(build_tank2d(s.model)),
        units_(model_.grid.h, s.dt, s.viscosity / s.density, s.density),
        fluid_(model_.grid, [&] {
          auto p = s.collision;
          p.tau = units_.tau();
          return p;
        }()) {
    velocity_.resize(2, model_.structure.size());
    force_.setZero(2, model_.structure.size());
    stencils_.update(settings_.kernel, model_.grid, model_.structure.position);
  }

  void step() {
    const auto t0 = Clock::now();
    interpolate_velocity();
    move_markers();
    compute_forces();
    spread_forces();
    ib_seconds_ += seconds_since(t0);
    lbm_step();
    ++step_;
  }

  [[nodiscard]] double time() const { return step_ * settings_.dt; }
  [[nodiscard]] long steps_done() const { return step_; }
  [[nodiscard]] const Tank2D& model() const { return model_; }
  [[nodiscard]] const lbm::UnitConverter& units() const { return units_; }
  [[nodiscard]] const lbm::Fluid<lbm::D2Q9>& fluid() const { return fluid_; }
  [[nodiscard]] double ib_seconds() const { return ib_seconds_; }

  /// Q and P at the flux section, in physical units.
  [[nodiscard]] SectionSample section() const {
    SectionSample s = measure_section(model_.section, model_.structure.position, fluid_.velocity(), fluid_.density());
    s.flux = units_.velocity_to_physical(s.flux);
    s.pressure = units_.pressure_to_physical(s.pressure);
    return s;
  }

  /// A marker outside the periodic box stops the run (exit 3).
  void check_markers() const {
    const auto& X = model_.structure.position;
    const auto L = model_.grid.length();
    for (int k = 0; k < X.cols(); ++k)
      for (int d = 0; d < 2; ++d)
        if (!(X(d, k) >= 0.0 && X(d, k) < L[d]))
          throw NumericalError(fmt::format("t = {:.6g} s: marker {} left the box at ({}, {})", time(), k, X(0, k), X(1, k)));
  }

 private:
  void interpolate_velocity() {
    interpolate(stencils_, fluid_.velocity(), velocity_);
    velocity_ *= units_.velocity_to_physical(1.0);
  }
  void move_markers() {
    model_.structure.position += settings_.dt * velocity_;
    // The new positions' weights serve this step's spreading and the next step's interpolation.
    stencils_.update(settings_.kernel, model_.grid, model_.structure.position);
  }
  void compute_forces() {
    model_.pump.update_targets(time() + settings_.dt, model_.structure.target);
    vpump::compute_forces(model_.structure, force_);
  }
  void spread_forces() {
    auto& f = fluid_.force();
    f.fill(0.0);
    lattice_force_ = force_ * units_.force_density_to_lattice(1.0);
    spread(stencils_, lattice_force_, model_.structure.measure, f);
  }
  void lbm_step() { fluid_.step(); }

  LbmSettings settings_;
  Tank2D model_;
  lbm::UnitConverter units_;
  lbm::Fluid<lbm::D2Q9> fluid_;
  Points<2> velocity_, force_, lattice_force_;
  Stencils<2> stencils_;
  long step_ = 0;
  double ib_seconds_ = 0.0;
};

/// Fields and markers for ParaView, in physical units.
class FieldWriter {
 public:
  FieldWriter(const RunFolder& folder) : folder_(folder), pvd_(folder.fields + "/tank2d.pvd") {}

  void write(const LbmTank2D& run, const std::string& tag, const VectorField<2>& u_lb, const ScalarField<2>& rho_lb,
             const Points<2>& X, double t) {
    const auto& g = u_lb.grid();
    const auto& units = run.units();
    const std::size_t n = g.size();
    NodeArray vel{"velocity", 3, std::vector<double>(3 * n, 0.0)};
    NodeArray p{"pressure", 1, std::vector<double>(n)};
    NodeArray rho{"density_lattice", 1, std::vector<double>(n)};
    const double vscale = units.velocity_to_physical(1.0);
    for (int j = 0; j < g.cells[1]; ++j)
      for (int i = 0; i < g.cells[0]; ++i) {
        const std::size_t idx = g.index(i, j), out = static_cast<std::size_t>(j) * g.cells[0] + i;
        vel.values[3 * out] = u_lb.component(0)[idx] * vscale;
        vel.values[3 * out + 1] = u_lb.component(1)[idx] * vscale;
        p.values[out] = units.pressure_to_physical(rho_lb.component(0)[idx]);
        rho.values[out] = rho_lb.component(0)[idx];
      }
    NodeArray w{"vorticity", 1, vorticity(u_lb, vscale)};
    const std::string vti = fmt::format("fluid_{}.vti", tag), vtp = fmt::format("markers_{}.vtp", tag);
    write_vti(folder_.fields + "/" + vti, {g.cells[0], g.cells[1], 1}, g.h, {vel, p, w, rho});

    const auto& s = run.model().structure;
    std::vector<double> pts(3 * s.size(), 0.0);
    NodeArray tether{"tether_displacement", 1, std::vector<double>(s.size())};
    for (int k = 0; k < s.size(); ++k) {
      pts[3 * k] = X(0, k);
      pts[3 * k + 1] = X(1, k);
      tether.values[k] = (s.target.col(k) - X.col(k)).norm();
    }
    std::vector<std::vector<int>> lines;
    for (const auto& grp : s.groups) {
      std::vector<int> line;
      for (int k = 0; k < grp.count; ++k) line.push_back(grp.first + k);
      if (grp.closed) line.push_back(grp.first);
      lines.push_back(line);
    }
    write_vtp(folder_.fields + "/" + vtp, pts, lines, {tether});
    pvd_.add(t, vti, 0);
    pvd_.add(t, vtp, 1);
  }

 private:
  RunFolder folder_;
  PvdCollection pvd_;
};

/// The last state that passed the guards, kept so a failure can write it.
struct Snapshot {
  VectorField<2> u;
  ScalarField<2> rho;
  Points<2> X;
  double t = 0.0;
};

}  // namespace

int run_lbm(const RunOptions& options) {
  const auto wall0 = Clock::now();
  Config config = Config::load(options.config, options.overrides, vpump_schema());
  const LbmSettings settings = LbmSettings::from_config(config, options.out);
  LbmTank2D run(settings);  // may still refuse input (tau), before anything is written
  const auto& units = run.units();
  const auto& model = run.model();
  const long steps = static_cast<long>(std::ceil(settings.t_end / settings.dt - 1e-9));
  const double period = model.params.timing.period();

  const RunFolder folder = RunFolder::create(settings.out, config, settings.field_interval > 0);
  if (!options.quiet) {
    std::cerr << fmt::format("vpump_lbm: tank2d {}x{}, h = {:.6g} cm, {} markers, {} pumped, kernel {}, collision {}\n",
                             model.grid.cells[0], model.grid.cells[1], model.grid.h, model.structure.size(),
                             model.pump.pumped_points(), settings.kernel.name(),
                             lbm::collision_name(settings.collision.kind));
    std::cerr << "  " << units.report(settings.u_ref) << ", " << steps << " steps -> " << folder.path << "\n";
  }

  SeriesFile series(folder.file("series.h5"), {"time", "flux", "pressure", "width"}, {"s", "cm^2/s", "dyn/cm^2", "cm"});
  series.attribute("dt", settings.dt);
  series.attribute("tau", units.tau());
  series.attribute("flux_x", model.section.x);
  std::unique_ptr<FieldWriter> fields;
  if (settings.field_interval > 0) fields = std::make_unique<FieldWriter>(folder);

  const double mass0 = run.fluid().total_mass();
  double max_mass_drift = 0.0;
  double max_mach = 0.0;
  double flux_integral = 0.0;
  std::vector<double> period_integral(static_cast<std::size_t>(std::ceil(settings.t_end / period)) + 1, 0.0);
  const long sample_every = std::max(1L, std::lround(settings.sample_interval / settings.dt));
  const long field_every = settings.field_interval > 0 ? std::max(1L, std::lround(settings.field_interval / settings.dt)) : 0;
  Snapshot last{run.fluid().velocity(), run.fluid().density(), model.structure.position, 0.0};
  int field_count = 0;
  auto dump_fields = [&](const std::string& tag, const Snapshot& s) {
    if (fields) fields->write(run, tag, s.u, s.rho, s.X, s.t);
  };
  auto sample = [&](const SectionSample& s) { series.append({run.time(), s.flux, s.pressure, s.y_upper - s.y_lower}); };
  sample(run.section());
  if (fields) dump_fields(fmt::format("{:06d}", field_count++), last);
  Progress progress(settings.t_end, steps, options.quiet);
  const auto loop0 = Clock::now();

  nlohmann::json summary;
  try {
    for (long n = 1; n <= steps; ++n) {
      run.step();
      const SectionSample s = run.section();
      if (!std::isfinite(s.flux) || !std::isfinite(s.pressure))
        throw NumericalError(fmt::format("t = {:.6g} s: the flux or pressure at the section is not finite", run.time()));
      flux_integral += s.flux * settings.dt;
      const double t_mid = run.time() - 0.5 * settings.dt;
      period_integral[static_cast<std::size_t>(t_mid / period)] += s.flux * settings.dt;
      if (n % sample_every == 0 || n == steps) sample(s);
      if (n % settings.check_interval == 0 || n == steps) {
        const double ma = run.fluid().max_speed() * std::sqrt(3.0);
        if (!std::isfinite(ma)) throw NumericalError(fmt::format("t = {:.6g} s: the velocity is not finite", run.time()));
        max_mach = std::max(max_mach, ma);
        if (ma > settings.mach_limit)
          throw NumericalError(fmt::format("t = {:.6g} s: Mach number {:.4f} exceeds lbm.mach_limit = {} (lower lbm.mach)",
                                           run.time(), ma, settings.mach_limit));
        run.check_markers();
        max_mass_drift = std::max(max_mass_drift, std::abs(run.fluid().total_mass() - mass0) / mass0);
        last = Snapshot{run.fluid().velocity(), run.fluid().density(), model.structure.position, run.time()};
      }
      if (field_every > 0 && n % field_every == 0) {
        Snapshot now{run.fluid().velocity(), run.fluid().density(), model.structure.position, run.time()};
        dump_fields(fmt::format("{:06d}", field_count++), now);
      }
      if (n % 20000 == 0) series.flush();
      progress.update(run.time(), n);
    }
  } catch (const NumericalError& e) {
    // The last finite state first, then the series and a summary saying what happened.
    if (!fields) fields = std::make_unique<FieldWriter>(RunFolder::create(settings.out, config, true));
    dump_fields("last_finite", last);
    series.flush();
    summary = {{"solver", "lbm"}, {"model", "tank2d"}, {"status", "numerical_failure"}, {"error", e.what()},
               {"steps", run.steps_done()}, {"dt", settings.dt}, {"t_failed", run.time()}, {"last_finite_time", last.t},
               {"max_mach", max_mach}, {"wall_seconds", seconds_since(wall0)}};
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
  const double net_last = used > 0 ? last_sum / (used * period) : std::nan("");
  const double mass_drift = std::abs(run.fluid().total_mass() - mass0) / mass0;
  const double cells = static_cast<double>(model.grid.size());
  std::vector<double> period_means;
  for (long p = 0; p < whole; ++p) period_means.push_back(period_integral[p] / period);

  summary = {{"solver", "lbm"},
             {"model", "tank2d"},
             {"status", "completed"},
             {"steps", steps},
             {"dt", settings.dt},
             {"t_end", run.time()},
             {"net_flow", flux_integral / run.time()},
             {"net_flow_last_periods", used > 0 ? nlohmann::json(net_last) : nlohmann::json(nullptr)},
             {"periods_used", used},
             {"period_mean_flux", period_means},
             {"wall_seconds", seconds_since(wall0)},
             {"max_mach", max_mach},
             {"mass_drift_rel", mass_drift},
             {"mass_drift_rel_max", std::max(max_mass_drift, mass_drift)},
             {"tau", units.tau()},
             {"nu_lb", units.nu_lb()},
             {"grid_reynolds_u_ref", units.grid_reynolds(settings.u_ref)},
             {"collision", lbm::collision_name(settings.collision.kind)},
             {"kernel", settings.kernel.name()},
             {"cells", {model.grid.cells[0], model.grid.cells[1]}},
             {"h", model.grid.h},
             {"markers", model.structure.size()},
             {"frequency", model.params.timing.frequency},
             {"flux_x", model.section.x},
             {"threads", omp_get_max_threads()},
             {"steps_per_second", steps / loop_seconds},
             {"mlups", cells * steps / loop_seconds / 1e6},
             {"ib_fraction", run.ib_seconds() / loop_seconds}};
  write_json(folder.file("summary.json"), summary);
  if (!options.quiet)
    std::cerr << fmt::format("  net flow {:+.5g} cm^2/s (last {} periods {:+.5g}), max Ma {:.4f}, mass drift {:.2e}, "
                             "{:.1f} MLUPS, IB {:.0f}% of the step, {:.1f} s\n",
                             flux_integral / run.time(), used, net_last, max_mach, mass_drift,
                             cells * steps / loop_seconds / 1e6, 100.0 * run.ib_seconds() / loop_seconds,
                             seconds_since(wall0));
  return 0;
}

}  // namespace vpump
