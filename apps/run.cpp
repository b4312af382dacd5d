// The run loop shared by both solvers and both models (spec/model.md §2, §3, §5, §6).
#include "apps/run.hpp"

#include <omp.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <map>
#include <sstream>
#include <stdexcept>
#include <fmt/format.h>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "apps/coupling.hpp"
#include "apps/progress.hpp"
#include "apps/run_folder.hpp"
#include "analysis/loops.hpp"
#include "apps/schema.hpp"
#include "core/error.hpp"
#include "geometry/loop3d.hpp"
#include "geometry/tank2d.hpp"
#include "ib/kernels.hpp"
#include "ib/section.hpp"
#include "output/checkpoint.hpp"
#include "output/series.hpp"
#include "output/summary.hpp"
#include "output/vortex.hpp"
#include "output/vtk_writer.hpp"

namespace vpump {

namespace {

using Clock = std::chrono::steady_clock;

/// The signal (SIGINT or SIGTERM) that asked the run to stop, or 0. The
/// handler only records it; the step loop stops at the end of the step.
volatile std::sig_atomic_t stop_signal = 0;
extern "C" void record_stop_signal(int sig) { stop_signal = sig; }

/// Installs the handlers for one run, and puts the old ones back after it.
class StopSignals {
 public:
  StopSignals() {
    stop_signal = 0;
    old_int_ = std::signal(SIGINT, record_stop_signal);
    old_term_ = std::signal(SIGTERM, record_stop_signal);
  }
  ~StopSignals() {
    std::signal(SIGINT, old_int_);
    std::signal(SIGTERM, old_term_);
  }
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;

 private:
  void (*old_int_)(int) = SIG_DFL;
  void (*old_term_)(int) = SIG_DFL;
};
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }
std::string exact(double v) { return fmt::format("{:.17g}", v); }

/// What both solvers read from the configuration for any model, validated
/// before any file is written.
struct RunSettings {
  double density = 1.0;
  double viscosity = 0.01;
  double t_end = 50.0;
  DeltaKernel kernel;
  double sample_interval = 0.001;
  long loop_periods = 5;
  long loop_bins = 100;
  long check_interval = 10;
  double field_interval = 0.0;
  double checkpoint_interval = 0.0;
  std::string out;

  /// Either solver's step, derived or given, must fit in the run.
  void check_dt(const Config& c, double dt) const {
    if (dt > t_end) c.reject("time.dt", fmt::format("a step no longer than time.t_end = {} s", t_end));
  }

  static RunSettings from_config(Config& c, const std::string& out_option) {
    RunSettings s;
    s.density = c.positive("fluid.density");
    s.viscosity = c.positive("fluid.viscosity");
    s.t_end = c.positive("time.t_end");
    s.kernel = make_kernel(c.choice("ib.kernel", kernel_names()));
    s.sample_interval = c.positive("diagnostics.sample_interval");
    s.loop_periods = c.integer("diagnostics.loop_periods");
    if (s.loop_periods < 1 || s.loop_periods > 10000) c.reject("diagnostics.loop_periods", "a whole number of periods in [1, 10000]");
    s.loop_bins = c.integer("diagnostics.loop_bins");
    if (s.loop_bins < 8 || s.loop_bins > 100000) c.reject("diagnostics.loop_bins", "a whole number of bins in [8, 100000]");
    s.check_interval = c.integer("diagnostics.check_interval");
    if (s.check_interval < 1) c.reject("diagnostics.check_interval", "a whole number of steps >= 1");
    s.field_interval = c.real("output.field_interval");
    if (s.field_interval < 0) c.reject("output.field_interval", "0 (no fields) or a positive interval in s");
    s.checkpoint_interval = c.real("output.checkpoint_interval");
    if (s.checkpoint_interval < 0) c.reject("output.checkpoint_interval", "0 (none) or a positive interval in s");
    s.out = run_folder_path(out_option, c);
    return s;
  }
};

/// One measurement at the model's flux section, in the fields' own units.
struct Measured {
  double flux = 0.0;
  double pressure = 0.0;
  double extra = 0.0;  // tank2d: the section's width; loop3d: the disk's area
};

/// Points interleaved as VTK wants them (3 per point, z = 0 in 2D).
template <int D>
std::vector<double> vtk_points(const Points<D>& X) {
  std::vector<double> pts(3 * X.cols(), 0.0);
  for (int k = 0; k < X.cols(); ++k)
    for (int d = 0; d < D; ++d) pts[3 * k + d] = X(d, k);
  return pts;
}

/// Model tank2d: the open tube in the tank (spec/model.md §2).
struct Tank2DCase {
  static constexpr int D = 2;
  static constexpr const char* name = "tank2d";
  using Lattice = lbm::D2Q9;
  static constexpr int flux_axis = 0;  // Q = Int u_x dy
  // The paper's 0.00195 s blows up at 512x128 and 0.001 s passes the CFL limit
  // at 2.15 Hz after 27 s (docs/spectral.md): 0.0005 s is the default.
  static constexpr double spectral_dt = 0.0005;

  Tank2D m;
  std::vector<FlowSection> sections;  // the paper's five named ones, then N evenly spaced
  int named = 0;

  explicit Tank2DCase(Config& c) : m(build_tank2d(Tank2DParams::from_config(c))) {
    // The paper's loop sections (Fig. 9), where they lie on this tube, then
    // diagnostics.sections evenly spaced ones (interval midpoints) for the space average.
    const long n = c.integer("diagnostics.sections");
    if (n < 0 || n > 100000) c.reject("diagnostics.sections", "a whole number of sections in [0, 100000]");
    for (double x : {6.77, 8.37, 10.00, 11.62, 13.23})
      if (x >= m.params.tube_start && x <= m.params.tube_end) sections.push_back({x, m.section.lower, m.section.upper});
    named = static_cast<int>(sections.size());
    const double length = m.params.tube_end - m.params.tube_start;
    for (long k = 0; k < n; ++k)
      sections.push_back({m.params.tube_start + (k + 0.5) * length / n, m.section.lower, m.section.upper});
    c.resolve("pump.start", exact(m.params.pump_start));
    c.resolve("pump.end", exact(m.params.pump_end));
    c.resolve("tank2d.tube_start", exact(m.params.tube_start));
    c.resolve("tank2d.tube_end", exact(m.params.tube_end));
    c.resolve("diagnostics.flux_x", exact(m.params.flux_x));
  }
  Grid<2>& grid() { return m.grid; }
  Structure<2>& structure() { return m.structure; }
  [[nodiscard]] const PumpTiming& timing() const { return m.params.timing; }
  TargetUpdate<2> drive() {
    return [this](double t, Points<2>& Z) { m.pump.update_targets(t, Z); };
  }
  [[nodiscard]] std::string describe() const {
    return fmt::format("tank2d {}x{}, h = {:.6g} cm, {} markers, {} pumped", m.grid.cells[0], m.grid.cells[1], m.grid.h,
                       m.structure.size(), m.pump.pumped_points());
  }
  /// Sets mask[i] = 1 at every node measure() reads on node fields (no
  /// offsets, the LBM's): the two columns around the section, whatever the walls do.
  void mark_section_nodes(const Grid<2>& g, std::vector<std::uint8_t>& mask) const {
    const int i0 = static_cast<int>(std::floor(m.section.x / g.h));
    for (int i : {g.wrap(i0, 0), g.wrap(i0 + 1, 0)})
      for (int j = 0; j < g.cells[1]; ++j) mask[g.index(i, j)] = 1;
  }
  Measured measure(const Points<2>& X, const Grid<2>& g, const double* u, const double* p,
                   const std::array<double, 2>& u_offset, const std::array<double, 2>& p_offset) const {
    const SectionSample s = measure_section(m.section, X, g, u, p, SectionLayout{u_offset, p_offset});
    return {s.flux, s.pressure, s.y_upper - s.y_lower};
  }
  /// Q, P and the width at sections [first, first + count), raw units.
  void measure_sections(int first, int count, const Points<2>& X, const Grid<2>& g, const double* u, const double* p,
                        const std::array<double, 2>& u_offset, const std::array<double, 2>& p_offset,
                        std::vector<Measured>& out) const {
    out.resize(count);
#pragma omp parallel for schedule(static)
    for (int k = 0; k < count; ++k) {
      const SectionSample s = measure_section(sections[first + k], X, g, u, p, SectionLayout{u_offset, p_offset});
      out[k] = {s.flux, s.pressure, s.y_upper - s.y_lower};
    }
  }
  [[nodiscard]] int named_sections() const { return named; }
  [[nodiscard]] int loop_sections() const { return static_cast<int>(sections.size()) - named; }
  [[nodiscard]] double section_position(int k) const { return sections[k].x; }
  static constexpr const char* section_units = "cm^2/s";
  [[nodiscard]] static std::vector<std::string> columns() { return {"time", "flux", "pressure", "width"}; }
  [[nodiscard]] static std::vector<std::string> units() { return {"s", "cm^2/s", "dyn/cm^2", "cm"}; }
  std::vector<double> row(double t, const Measured& s, const Points<2>&) { return {t, s.flux, s.pressure, s.extra}; }
  void attributes(SeriesFile& f) const { f.attribute("flux_x", m.section.x); }
  void summarize(nlohmann::json& j) const { j["flux_x"] = m.section.x; }
  void save(CheckpointWriter&) const {}  // no diagnostics accumulate in the model
  void load(const CheckpointReader&) {}
  void write_markers(const std::string& path, const Points<2>& X) const {
    NodeArray tether{"tether_displacement", 1, std::vector<double>(m.structure.size())};
    for (int k = 0; k < m.structure.size(); ++k) tether.values[k] = (m.structure.target.col(k) - X.col(k)).norm();
    std::vector<std::vector<int>> lines;
    for (const auto& grp : m.structure.groups) {
      std::vector<int> line;
      for (int k = 0; k < grp.count; ++k) line.push_back(grp.first + k);
      if (grp.closed) line.push_back(grp.first);
      lines.push_back(line);
    }
    write_vtp(path, vtk_points(X), lines, {tether});
  }
};

/// Model loop3d: the closed loop (spec/model.md §3).
struct Loop3DCase {
  static constexpr int D = 3;
  static constexpr const char* name = "loop3d";
  using Lattice = lbm::D3Q19;
  static constexpr int flux_axis = 1;  // Q = Int u_y dA through the top tube's disk
  static constexpr double spectral_dt = 0.001;  // the paper's step (docs/loop3d.md)

  Loop3D m;
  double volume0 = 0.0, volume = 0.0, max_drift = 0.0;

  explicit Loop3DCase(Config& c) : m(build_loop3d(Loop3DParams::from_config(c))) {
    c.resolve("pump.start", exact(m.params.pump_start));
    c.resolve("pump.end", exact(m.params.pump_end));
    volume0 = volume = m.volume(m.structure.position);
  }
  Grid<3>& grid() { return m.grid; }
  Structure<3>& structure() { return m.structure; }
  [[nodiscard]] const PumpTiming& timing() const { return m.params.timing; }
  TargetUpdate<3> drive() {
    return [this](double t, Points<3>& Z) { m.pump.update_targets(t, Z); };
  }
  [[nodiscard]] std::string describe() const {
    return fmt::format("loop3d {}x{}x{}, h = {:.6g} cm, {} markers ({} rings of {}), {} pumped on y in [{:.4g}, {:.4g}]",
                       m.grid.cells[0], m.grid.cells[1], m.grid.cells[2], m.grid.h, m.structure.size(), m.rings,
                       m.ring_points, m.pump.pumped_points(), m.pump.y_start(), m.pump.y_end());
  }
  /// As Tank2DCase's: the four planes of y nodes the disk's tricubic samples read.
  void mark_section_nodes(const Grid<3>& g, std::vector<std::uint8_t>& mask) const {
    const int j0 = static_cast<int>(std::floor(m.section.y / g.h));
    for (int b = -1; b <= 2; ++b) {
      const int j = g.wrap(j0 + b, 1);
      for (int k = 0; k < g.cells[2]; ++k)
        for (int i = 0; i < g.cells[0]; ++i) mask[g.index(i, j, k)] = 1;
    }
  }
  Measured measure(const Points<3>& X, const Grid<3>& g, const double* u, const double* p,
                   const std::array<double, 3>& u_offset, const std::array<double, 3>& p_offset) const {
    const DiskSample s = measure_disk(m, X, g, u, p, DiskLayout{u_offset, p_offset});
    return {s.flux, s.pressure, s.area};
  }
  // Sections along the tube and their loops are tank2d's so far.
  void measure_sections(int, int count, const Points<3>&, const Grid<3>&, const double*, const double*,
                        const std::array<double, 3>&, const std::array<double, 3>&, std::vector<Measured>& out) const {
    out.assign(count, Measured{});
  }
  [[nodiscard]] int named_sections() const { return 0; }
  [[nodiscard]] int loop_sections() const { return 0; }
  [[nodiscard]] double section_position(int) const { return 0.0; }
  static constexpr const char* section_units = "cm^3/s";
  [[nodiscard]] static std::vector<std::string> columns() { return {"time", "flux", "pressure", "disk_area", "volume"}; }
  [[nodiscard]] static std::vector<std::string> units() { return {"s", "cm^3/s", "dyn/cm^2", "cm^2", "cm^3"}; }
  std::vector<double> row(double t, const Measured& s, const Points<3>& X) {
    volume = m.volume(X);
    max_drift = std::max(max_drift, std::abs(volume - volume0) / volume0);
    return {t, s.flux, s.pressure, s.extra, volume};
  }
  void attributes(SeriesFile& f) const {
    f.attribute("flux_y", m.section.y);
    f.attribute("volume0", volume0);
  }
  void summarize(nlohmann::json& j) const {
    j["flux_y"] = m.section.y;
    j["volume0"] = volume0;
    j["volume_end"] = volume;
    j["volume_drift_rel"] = std::abs(volume - volume0) / volume0;
    j["volume_drift_rel_max"] = max_drift;
    j["pump_y"] = {m.pump.y_start(), m.pump.y_end()};
    j["amplitude"] = m.params.amplitude;
  }
  void save(CheckpointWriter& w) const {
    w.real("model.volume", volume);
    w.real("model.volume_drift_max", max_drift);
  }
  void load(const CheckpointReader& r) {
    volume = r.real("model.volume");
    max_drift = r.real("model.volume_drift_max");
  }
  void write_markers(const std::string& path, const Points<3>& X) const {
    const int na = m.rings, nc = m.ring_points;
    std::vector<std::array<int, 4>> quads;
    quads.reserve(static_cast<std::size_t>(na) * nc);
    for (int a = 0; a < na; ++a)
      for (int c = 0; c < nc; ++c) {
        const int a1 = (a + 1) % na, c1 = (c + 1) % nc;
        quads.push_back({a * nc + c, a * nc + c1, a1 * nc + c1, a1 * nc + c});  // outward
      }
    NodeArray tether{"tether_displacement", 1, std::vector<double>(m.structure.size())};
    NodeArray part{"part", 1, std::vector<double>(m.structure.size())};
    for (int k = 0; k < m.structure.size(); ++k) tether.values[k] = (m.structure.target.col(k) - X.col(k)).norm();
    for (std::size_t g = 0; g < m.structure.groups.size(); ++g)
      for (int k = 0; k < m.structure.groups[g].count; ++k) part.values[m.structure.groups[g].first + k] = static_cast<double>(g);
    write_vtp_quads(path, vtk_points(X), quads, {tether, part});
  }
};

/// A state in physical units at the nodes: what pictures and failure dumps show.
template <int D>
struct Snapshot {
  VectorField<D> u;  // cm/s
  ScalarField<D> p;  // dyn/cm^2
  Points<D> X;
  double t = 0.0;
};

/// Fields and markers for ParaView, and (3D) a picture of the vorticity on the
/// loop's mid-plane x = Lx/2.
template <class Case>
class FieldWriter {
 public:
  static constexpr int D = Case::D;
  FieldWriter(const RunFolder& folder, const Case& model)
      : folder_(folder), model_(model), pvd_(folder.fields + "/" + Case::name + ".pvd") {}

  void write(const std::string& tag, const Snapshot<D>& s) {
    const auto& g = s.u.grid();
    const std::size_t n = g.size();
    const int nz = D == 3 ? g.cells[2] : 1;
    NodeArray vel{"velocity", 3, std::vector<double>(3 * n, 0.0)};
    NodeArray p{"pressure", 1, std::vector<double>(n)};
    for (int k = 0; k < nz; ++k)
      for (int j = 0; j < g.cells[1]; ++j)
        for (int i = 0; i < g.cells[0]; ++i) {
          const std::size_t idx = g.index(i, j, k);
          const std::size_t out =
              static_cast<std::size_t>(i) + static_cast<std::size_t>(g.cells[0]) * (j + static_cast<std::size_t>(g.cells[1]) * k);
          for (int d = 0; d < D; ++d) vel.values[3 * out + d] = s.u.component(d)[idx];
          p.values[out] = s.p.component(0)[idx];
        }
    VortexFields vf = vortex_fields(s.u);
    std::vector<NodeArray> arrays{vel, p};
    if constexpr (D == 2) {
      std::vector<double> wz(n);
      for (std::size_t o = 0; o < n; ++o) wz[o] = vf.vorticity[3 * o + 2];
      arrays.push_back({"vorticity", 1, std::move(wz)});
      arrays.push_back({"q_criterion", 1, std::move(vf.q_criterion)});
    } else {
      write_picture(tag, g, vf.vorticity_magnitude, s.X);
      arrays.push_back({"vorticity", 3, std::move(vf.vorticity)});
      arrays.push_back({"vorticity_magnitude", 1, std::move(vf.vorticity_magnitude)});
      arrays.push_back({"q_criterion", 1, std::move(vf.q_criterion)});
      arrays.push_back({"lambda2", 1, std::move(vf.lambda2)});
    }
    const std::string vti = fmt::format("fluid_{}.vti", tag), vtp = fmt::format("markers_{}.vtp", tag);
    write_vti(folder_.fields + "/" + vti, {g.cells[0], g.cells[1], nz}, g.h, arrays);
    model_.write_markers(folder_.fields + "/" + vtp, s.X);
    add(s.t, tag);
  }
  /// A restarted run's collection: the dumps 000000, 000001, ... made before
  /// its checkpoint, at these times.
  void restore(const std::vector<double>& times) {
    for (std::size_t k = 0; k < times.size(); ++k) add(times[k], fmt::format("{:06d}", k));
  }

 private:
  /// |omega| on the node plane nearest x = Lx/2 (y across, z up), with the
  /// markers within h/2 of the plane drawn white: the loop's outline.
  void write_picture(const std::string& tag, const Grid<D>& g, const std::vector<double>& magnitude,
                     const Points<D>& X) {
    const int i = g.cells[0] / 2, ny = g.cells[1], nz = g.cells[2];
    std::vector<double> plane(static_cast<std::size_t>(ny) * nz);
    for (int k = 0; k < nz; ++k)
      for (int j = 0; j < ny; ++j)
        plane[static_cast<std::size_t>(k) * ny + j] =
            magnitude[static_cast<std::size_t>(i) + static_cast<std::size_t>(g.cells[0]) * (j + static_cast<std::size_t>(ny) * k)];
    std::vector<double> sorted = plane;
    const std::size_t q = sorted.size() * 99 / 100;
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(q), sorted.end());
    const double hi = std::max(sorted[q], 1e-12);
    std::vector<std::array<double, 2>> outline;
    const double x0 = i * g.h;
    for (int k = 0; k < X.cols(); ++k)
      if (std::abs(X(0, k) - x0) < 0.5 * g.h) outline.push_back({X(1, k) / g.h + 0.5, X(2, k) / g.h + 0.5});
    write_png(fmt::format("{}/vorticity_{}.png", folder_.fields, tag), ny, nz, plane, 0.0, hi, 4, outline);
  }

  void add(double t, const std::string& tag) {
    pvd_.add(t, fmt::format("fluid_{}.vti", tag), 0);
    pvd_.add(t, fmt::format("markers_{}.vtp", tag), 1);
  }

  RunFolder folder_;
  const Case& model_;
  PvdCollection pvd_;
};

/// The LBM side: D2Q9 or D3Q19 with Guo forcing, dt from the Mach target.
template <class Case>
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
  void step(bool fields) {
    coupling_.step(fields);
    partial_ = !fields;
  }
  [[nodiscard]] double time() const { return coupling_.time(); }
  [[nodiscard]] double ib_seconds() const { return coupling_.ib_seconds(); }
  [[nodiscard]] std::string describe() const {
    return fmt::format("collision {}; {}", lbm::collision_name(collision_.kind), units_.report(u_ref_));
  }

  /// Q and P at the model's section, in physical units (node fields), from
  /// the moments the step made where needed (Case::mark_section_nodes). After
  /// the first such step and then every kVerifyEvery steps, the section is
  /// measured again on the completed fields: the two must agree to the bit,
  /// or the section read a node it did not mark (an internal error).
  [[nodiscard]] Measured section(const Case& model, const Points<D>& X) const {
    const auto& f = coupling_.fluid();
    Measured s = model.measure(X, f.grid(), f.velocity_where_needed().component(Case::flux_axis),
                               f.density_where_needed().component(0), {}, {});
    if (partial_ && coupling_.steps_done() >= next_verify_) {
      next_verify_ = coupling_.steps_done() + kVerifyEvery;
      const Measured full =
          model.measure(X, f.grid(), f.velocity().component(Case::flux_axis), f.density().component(0), {}, {});
      if (std::memcmp(&full, &s, sizeof s) != 0)
        throw std::logic_error(fmt::format("internal error at t = {:.6g} s: the section read a node whose moments the "
                                           "step did not make (flux {} against {} on the complete fields)",
                                           time(), s.flux, full.flux));
    }
    s.flux = units_.velocity_to_physical(s.flux);
    s.pressure = units_.pressure_to_physical(s.pressure);  // affine in the density: the mean maps to the mean
    return s;
  }
  /// Q, P and the extent at the model's sections [first, first + count), physical units.
  void sections(const Case& model, const Points<D>& X, int first, int count, std::vector<Measured>& out) const {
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
    // Node by node, on all threads: taken at every check (the state a
    // numerical failure saves), it is a pass over the fields worth a few
    // percent of a tank2d run.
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
  void save(CheckpointWriter& w) const {
    w.real("solver.max_mach", max_mach_);
    w.real("solver.max_mass_drift", max_mass_drift_);
  }
  void load(const CheckpointReader& r) {
    max_mach_ = r.real("solver.max_mach");
    max_mass_drift_ = r.real("solver.max_mass_drift");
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
  static constexpr long kVerifyEvery = 1000;
  bool partial_ = false;          // the last step made the moments where needed only
  mutable long next_verify_ = 0;  // section()'s next check of that
  double max_mach_ = 0.0, max_mass_drift_ = 0.0;
};

/// The spectral side: Peskin's IB method on the MAC grid (docs/spectral.md for its default dt).
template <class Case>
class SpectralSolver {
 public:
  static constexpr int D = Case::D;
  static constexpr const char* name = "spectral";
  static constexpr const char* program = "vpump_spectral";

  SpectralSolver(Config& c, const RunSettings& s, Case& model)
      : cfl_limit_(c.positive("spectral.cfl_limit")),
        coupling_(model.structure(), model.grid(), s.density, s.viscosity / s.density, spectral_dt(c, s, model.grid()),
                  s.kernel, model.drive()),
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
    return fmt::format("MAC grid, midpoint step, dt = {:.6g} s", coupling_.fluid().dt());
  }
  /// Q and P straight from the MAC velocity (u_a sits half a cell off the
  /// node in every direction but a) and the cell-centred pressure.
  [[nodiscard]] Measured section(const Case& model, const Points<D>& X) {
    auto& f = coupling_.fluid();
    std::array<double, D> u_offset{}, p_offset{};
    for (int d = 0; d < D; ++d) {
      u_offset[d] = d == Case::flux_axis ? 0.0 : 0.5;
      p_offset[d] = 0.5;
    }
    return model.measure(X, f.grid(), f.velocity().component(Case::flux_axis), f.pressure().component(0), u_offset,
                         p_offset);
  }
  void sections(const Case& model, const Points<D>& X, int first, int count, std::vector<Measured>& out) {
    auto& f = coupling_.fluid();
    std::array<double, D> u_offset{}, p_offset{};
    for (int d = 0; d < D; ++d) {
      u_offset[d] = d == Case::flux_axis ? 0.0 : 0.5;
      p_offset[d] = 0.5;
    }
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
  }
  void summarize_failure(nlohmann::json& j) const { j["max_cfl"] = max_cfl_; }
  StateArrays state() { return coupling_.state(); }
  void restored(long steps, double ib_seconds) {
    coupling_.restored(steps, ib_seconds);
    nodes_valid_ = false;
  }
  void save(CheckpointWriter& w) const {
    w.real("solver.max_cfl", max_cfl_);
    w.real("solver.max_divergence", max_divergence_);
  }
  void load(const CheckpointReader& r) {
    max_cfl_ = r.real("solver.max_cfl");
    max_divergence_ = r.real("solver.max_divergence");
  }

 private:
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

/// A marker outside the periodic box stops the run (exit 3).
template <int D>
void check_markers(const Points<D>& X, const Grid<D>& grid, double t) {
  const auto L = grid.length();
  for (int k = 0; k < X.cols(); ++k)
    for (int d = 0; d < D; ++d)
      if (!(X(d, k) >= 0.0 && X(d, k) < L[d])) {
        std::string at;
        for (int e = 0; e < D; ++e) at += fmt::format("{}{}", e ? ", " : "", X(e, k));
        throw NumericalError(fmt::format("t = {:.6g} s: marker {} left the box at ({})", t, k, at));
      }
}

/// The flow-pressure loop of every section over the last periods,
/// phase-averaged into bins (spec/model.md §4): each section's signed area and
/// its Eq. 21 split, their space average over the evenly spaced sections, and
/// the named sections' loops themselves, into series.h5 (/loops) and the
/// summary. Phase averaging over several periods is the deliberate treatment
/// of the LBM's acoustic waves: they are not locked to the drive, so they
/// average out, while the periodic response is kept (docs/loops.md).
template <class Case>
nlohmann::json loops(const std::vector<double>& time, const std::vector<std::vector<Measured>>& samples, int named,
                     double period, double t0, long periods, long max_bins, bool steady, const Case& model,
                     SeriesFile& series) {
  if (samples.empty() || samples.front().empty() || periods < 1) return nullptr;
  const int sections = static_cast<int>(samples.front().size());
  const long per_period = static_cast<long>(samples.size()) / periods;
  const int bins = static_cast<int>(std::min(max_bins, std::max(3L, per_period)));
  std::vector<int> count(bins, 0);
  std::vector<double> P(static_cast<std::size_t>(sections) * bins, 0.0), Q(P.size(), 0.0), A(P.size(), 0.0);
  for (std::size_t s = 0; s < samples.size(); ++s) {
    const double phase = (time[s] - t0) / period - std::floor((time[s] - t0) / period + 1e-12);
    const int b = std::min(bins - 1, std::max(0, static_cast<int>(phase * bins)));
    ++count[b];
    for (int k = 0; k < sections; ++k) {
      P[static_cast<std::size_t>(k) * bins + b] += samples[s][k].pressure;
      Q[static_cast<std::size_t>(k) * bins + b] += samples[s][k].flux;
      A[static_cast<std::size_t>(k) * bins + b] += samples[s][k].extra;
    }
  }
  std::vector<double> phase;
  std::vector<int> used;  // bins with samples, in phase order
  for (int b = 0; b < bins; ++b)
    if (count[b] > 0) {
      used.push_back(b);
      phase.push_back((b + 0.5) / bins);
    }
  std::vector<double> area(sections), pressure_power(sections), elastic_power(sections);
  std::vector<double> named_p, named_q, named_a;
  for (int k = 0; k < sections; ++k) {
    std::vector<double> p, q, a;
    for (int b : used) {
      const std::size_t i = static_cast<std::size_t>(k) * bins + b;
      p.push_back(P[i] / count[b]);
      q.push_back(Q[i] / count[b]);
      a.push_back(A[i] / count[b]);
    }
    area[k] = p.size() >= 3 ? signed_area(p, q) : std::nan("");
    const bool open = p.size() >= 3 && std::all_of(a.begin(), a.end(), [](double v) { return v > 0.0; });
    const PowerSplit split = open ? power_split(p, q, a) : PowerSplit{std::nan(""), std::nan("")};
    pressure_power[k] = split.pressure;
    elastic_power[k] = split.elastic;
    if (k < named) {
      named_p.insert(named_p.end(), p.begin(), p.end());
      named_q.insert(named_q.end(), q.begin(), q.end());
      named_a.insert(named_a.end(), a.begin(), a.end());
    }
  }
  auto finite = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); };
  nlohmann::json j = {{"periods", periods}, {"first_period", static_cast<long>(std::llround(t0 / period))},
                      {"bins", static_cast<int>(used.size())}, {"steady", steady}, {"sections", sections - named}};
  double sa = 0.0, sp = 0.0, se = 0.0;
  int n_open = 0;
  std::vector<double> xs;
  for (int k = named; k < sections; ++k) {
    xs.push_back(model.section_position(k));
    if (std::isfinite(pressure_power[k])) {
      sa += area[k];
      sp += pressure_power[k];
      se += elastic_power[k];
      ++n_open;
    }
  }
  j["space_average"] = {{"signed_area", n_open ? finite(sa / n_open) : nlohmann::json(nullptr)},
                        {"pressure_power", n_open ? finite(sp / n_open) : nlohmann::json(nullptr)},
                        {"elastic_power", n_open ? finite(se / n_open) : nlohmann::json(nullptr)},
                        {"open_sections", n_open}};
  nlohmann::json list = nlohmann::json::array();
  for (int k = 0; k < named; ++k)
    list.push_back({{"x", model.section_position(k)}, {"signed_area", finite(area[k])},
                    {"pressure_power", finite(pressure_power[k])}, {"elastic_power", finite(elastic_power[k])}});
  j["named"] = list;
  const std::size_t nb = used.size();
  series.write_dataset("/loops/phase", {nb}, phase, "1");
  const std::size_t nu = static_cast<std::size_t>(sections - named);
  series.write_dataset("/loops/x", {nu}, xs, "cm");
  series.write_dataset("/loops/signed_area", {nu}, std::vector<double>(area.begin() + named, area.end()), "dyn/s");
  series.write_dataset("/loops/pressure_power", {nu}, std::vector<double>(pressure_power.begin() + named, pressure_power.end()),
                       "dyn/s");
  series.write_dataset("/loops/elastic_power", {nu}, std::vector<double>(elastic_power.begin() + named, elastic_power.end()),
                       "dyn/s");
  if (named > 0) {
    const std::size_t nn = static_cast<std::size_t>(named);
    series.write_dataset("/loops/named_pressure", {nn, nb}, named_p, "dyn/cm^2");
    series.write_dataset("/loops/named_flux", {nn, nb}, named_q, Case::section_units);
    series.write_dataset("/loops/named_width", {nn, nb}, named_a, "cm");
    series.write_dataset("/loops/named_signed_area", {nn}, std::vector<double>(area.begin(), area.begin() + named), "dyn/s");
  }
  series.flush();
  return j;
}

/// The cell counts as "nx ny [nz]", as a checkpoint records the grid.
template <int D>
std::string cells_text(const Grid<D>& grid) {
  std::string out;
  for (int d = 0; d < D; ++d) out += fmt::format("{}{}", d ? " " : "", grid.cells[d]);
  return out;
}

/// The configuration as "section.key = value" lines, for a checkpoint.
std::string config_lines(const Config& c) {
  std::string out;
  for (const auto& [key, value] : c.entries()) out += key + " = " + value + "\n";
  return out;
}

/// A restart's checkpoint, checked against the run about to continue it: the
/// same solver, model, grid, structure and configuration (only the [output]
/// keys may differ). Anything else is an InputError naming the difference.
template <class Solver, class Case>
std::unique_ptr<CheckpointReader> open_restart(const std::string& path, const Config& config, Case& model) {
  auto r = std::make_unique<CheckpointReader>(path);
  auto refuse = [&](const std::string& what, const std::string& accepted) {
    throw InputError(fmt::format("{}: checkpoint {}; accepted: {}", path, what, accepted));
  };
  const std::string solver = r->text("solver"), name = r->text("model");
  if (solver != Solver::name)
    refuse(fmt::format("of the {} solver, this is {}", solver, Solver::program), fmt::format("a checkpoint of {}", Solver::program));
  if (name != Case::name) refuse(fmt::format("of model {}, this run is {}", name, Case::name), fmt::format("a {} checkpoint", Case::name));
  const std::string here = cells_text(model.grid());
  if (r->text("grid.cells") != here)
    refuse(fmt::format("on grid {}, this run's is {}", r->text("grid.cells"), here), "a checkpoint of this grid");
  if (r->integer("structure.markers") != model.structure().size())
    refuse(fmt::format("with {} markers, this run has {}", r->integer("structure.markers"), model.structure().size()),
           "a checkpoint of this structure");
  std::map<std::string, std::string> written;
  std::istringstream lines(r->text("config"));
  for (std::string line; std::getline(lines, line);) {
    const auto eq = line.find(" = ");
    if (eq != std::string::npos) written[line.substr(0, eq)] = line.substr(eq + 3);
  }
  for (const auto& [key, value] : config.entries()) {
    if (key.rfind("output.", 0) == 0) continue;
    const auto it = written.find(key);
    const std::string then = it == written.end() ? "(absent)" : it->second;
    if (then != value)
      refuse(fmt::format("written with {} = {}, this run has {}", key, then, value),
             "the checkpoint's own configuration (its run's config.resolved.ini; only [output] keys may differ)");
  }
  return r;
}

template <template <class> class SolverT, class Case>
int run_case(Config& config, const RunOptions& options, Clock::time_point wall0) {
  using Solver = SolverT<Case>;
  constexpr int D = Case::D;
  const RunSettings settings = RunSettings::from_config(config, options.out);
  Case model(config);
  Solver solver(config, settings, model);  // may still refuse input (tau), before anything is written
  const double dt = solver.dt();
  const long steps = static_cast<long>(std::ceil(settings.t_end / dt - 1e-9));
  const double period = model.timing().period();

  // A restart continues the checkpoint's run in the checkpoint's own folder.
  std::unique_ptr<CheckpointReader> resume;
  std::string folder_path = settings.out;
  long first_step = 0;
  if (!options.restart.empty()) {
    namespace fs = std::filesystem;
    resume = open_restart<Solver, Case>(options.restart, config, model);
    folder_path = fs::path(options.restart).parent_path().string();
    if (folder_path.empty()) folder_path = ".";
    std::error_code ec;
    if (!options.out.empty() && !fs::equivalent(options.out, folder_path, ec))
      throw InputError(fmt::format("--out {}: a restart continues in the checkpoint's run folder {}; accepted: that "
                                   "folder, or no --out",
                                   options.out, folder_path));
    first_step = resume->integer("step");
    if (first_step < 0 || first_step > steps)
      throw InputError(fmt::format("{}: checkpoint at step {}, outside this run's 0 to {} steps", options.restart,
                                   first_step, steps));
    // Everything is checked before the run folder is touched.
    resume->verify();
    std::vector<std::string> datasets;
    for (const auto& c : Case::columns()) datasets.push_back("/" + c);
    if (model.named_sections() > 0)
      for (const char* m : {"/sections/flux", "/sections/pressure", "/sections/width"}) datasets.emplace_back(m);
    check_resumable((fs::path(folder_path) / "series.h5").string(), datasets,
                    static_cast<std::uint64_t>(resume->integer("series.rows")));
  }
  if (options.check) return 0;

  const RunFolder folder = resume ? RunFolder::reopen(folder_path, config, settings.field_interval > 0)
                                  : RunFolder::create(folder_path, config, settings.field_interval > 0, options.force);
  if (!options.quiet) {
    std::cerr << fmt::format("{}: {}, kernel {}\n", Solver::program, model.describe(), settings.kernel.name());
    std::cerr << "  " << solver.describe() << ", " << steps << " steps -> " << folder.path << "\n";
    if (resume)
      std::cerr << fmt::format("  restarted from {} at step {} (t = {:.6g} s)\n", options.restart, first_step,
                               resume->real("time"));
  }

  const std::unique_ptr<SeriesFile> series_file =
      resume ? std::make_unique<SeriesFile>(folder.file("series.h5"), Case::columns(),
                                            SeriesFile::Resume{static_cast<std::uint64_t>(resume->integer("series.rows"))})
             : std::make_unique<SeriesFile>(folder.file("series.h5"), Case::columns(), Case::units());
  SeriesFile& series = *series_file;
  series.attribute("dt", dt);
  model.attributes(series);
  std::unique_ptr<FieldWriter<Case>> fields;
  if (settings.field_interval > 0) fields = std::make_unique<FieldWriter<Case>>(folder, model);

  Grid<D>& grid = model.grid();
  const Points<D>& X = model.structure().position;

  // Sections: the named ones go to /sections at every sample; all of them are
  // recorded over the last diagnostics.loop_periods whole periods, at a step
  // that resolves a period (at most P / (2 bins)), for the loops.
  const int named = model.named_sections(), all_sections = named + model.loop_sections();
  std::unique_ptr<MatrixSeries> named_q, named_p, named_w;
  if (named > 0) {
    std::vector<double> xs;
    for (int k = 0; k < named; ++k) xs.push_back(model.section_position(k));
    series.write_dataset("/sections/x", {static_cast<std::size_t>(named)}, xs, "cm");
    if (resume) {
      const SeriesFile::Resume rows{series.rows()};
      named_q = std::make_unique<MatrixSeries>(series, "/sections/flux", named, rows);
      named_p = std::make_unique<MatrixSeries>(series, "/sections/pressure", named, rows);
      named_w = std::make_unique<MatrixSeries>(series, "/sections/width", named, rows);
    } else {
      named_q = std::make_unique<MatrixSeries>(series, "/sections/flux", named, Case::section_units);
      named_p = std::make_unique<MatrixSeries>(series, "/sections/pressure", named, "dyn/cm^2");
      named_w = std::make_unique<MatrixSeries>(series, "/sections/width", named, "cm");
    }
  }
  const long whole = static_cast<long>(std::floor(settings.t_end / period + 1e-9));
  const long loop_periods = std::min<long>(settings.loop_periods, whole);
  const double loop_t0 = (whole - loop_periods) * period, loop_t1 = whole * period;
  const long loop_every =
      std::max(1L, static_cast<long>(std::floor(std::min(settings.sample_interval, period / (2.0 * settings.loop_bins)) / dt)));
  std::vector<double> loop_time;
  std::vector<std::vector<Measured>> loop_samples;
  std::vector<Measured> section_now;
  auto record_named = [&] {
    if (named == 0) return;
    solver.sections(model, X, 0, named, section_now);
    std::vector<double> q(named), p(named), w(named);
    for (int k = 0; k < named; ++k) {
      q[k] = section_now[k].flux;
      p[k] = section_now[k].pressure;
      w[k] = section_now[k].extra;
    }
    named_q->append(q);
    named_p->append(p);
    named_w->append(w);
  };
  // The matrices first: series.flush() then flushes HDF5's caches for the
  // whole file, so a file killed after it holds every row of every dataset.
  auto flush_all = [&] {
    if (named_q) {
      named_q->flush();
      named_p->flush();
      named_w->flush();
    }
    series.flush();
  };
  double flux_integral = 0.0, flux_square_integral = 0.0;
  std::vector<double> period_integral(static_cast<std::size_t>(std::ceil(settings.t_end / period)) + 2, 0.0);
  const long sample_every = std::max(1L, std::lround(settings.sample_interval / dt));
  const long field_every = settings.field_interval > 0 ? std::max(1L, std::lround(settings.field_interval / dt)) : 0;
  const long checkpoint_every =
      settings.checkpoint_interval > 0 ? std::max(1L, std::lround(settings.checkpoint_interval / dt)) : 0;
  std::vector<double> field_times;  // of the numbered dumps
  double earlier_wall = 0.0, earlier_loop = 0.0;  // of the processes before a restart
  if (resume) {
    // Everything the next step and the summary read, exactly as it was.
    for (const StateArray& a : solver.state()) resume->array_into("fluid/" + a.name, a.data, a.size);
    auto& st = model.structure();
    resume->array_into("structure/position", st.position.data(), static_cast<std::size_t>(st.position.size()));
    resume->array_into("structure/target", st.target.data(), static_cast<std::size_t>(st.target.size()));
    solver.restored(first_step, resume->real("run.ib_seconds"));
    solver.load(*resume);
    model.load(*resume);
    flux_integral = resume->real("run.flux_integral");
    flux_square_integral = resume->real("run.flux_square_integral");
    resume->array_into("run/period_integral", period_integral.data(), period_integral.size());
    loop_time = resume->array("run/loop_time");
    const std::vector<double> flat = resume->array("run/loop_samples");
    const std::size_t width = 3 * static_cast<std::size_t>(all_sections);
    if (flat.size() != loop_time.size() * width)
      throw InputError(fmt::format("{}: checkpoint loop samples do not match {} sections", options.restart, all_sections));
    for (std::size_t s = 0; s < loop_time.size(); ++s) {
      std::vector<Measured> row(all_sections);
      for (int k = 0; k < all_sections; ++k) row[k] = {flat[s * width + 3 * k], flat[s * width + 3 * k + 1], flat[s * width + 3 * k + 2]};
      loop_samples.push_back(std::move(row));
    }
    field_times = resume->array("run/field_times");
    earlier_wall = resume->real("run.wall_seconds");
    earlier_loop = resume->real("run.loop_seconds");
  }
  Snapshot<D> last{VectorField<D>(grid), ScalarField<D>(grid), X, solver.time()};
  solver.snapshot(last);
  auto sample = [&](const Measured& s) {
    series.append(model.row(solver.time(), s, X));
    record_named();
  };
  auto dump_fields = [&](const Snapshot<D>& now) {
    fields->write(fmt::format("{:06d}", field_times.size()), now);
    field_times.push_back(now.t);
  };
  if (!resume) {
    sample(solver.section(model, X));
    if (fields) dump_fields(last);
  } else if (fields) {
    fields->restore(field_times);
  }
  Progress progress(settings.t_end, steps, options.quiet, first_step);
  const auto loop0 = Clock::now();
  auto total_wall = [&] { return earlier_wall + seconds_since(wall0); };
  auto total_loop = [&] { return earlier_loop + seconds_since(loop0); };

  // The checkpoint: the series flushed first, so that the rows it counts are
  // on disk; then the whole state, into checkpoint.h5.tmp, renamed when complete.
  auto write_checkpoint = [&](long n) {
    flush_all();
    CheckpointWriter w(folder.file("checkpoint.h5"));
    w.text("solver", Solver::name);
    w.text("model", Case::name);
    w.text("grid.cells", cells_text(grid));
    w.integer("structure.markers", model.structure().size());
    w.text("config", config_lines(config));
    w.integer("step", n);
    w.real("time", solver.time());
    w.integer("series.rows", static_cast<long long>(series.rows()));
    for (const StateArray& a : solver.state()) w.array("fluid/" + a.name, a.data, a.size);
    const auto& st = model.structure();
    w.array("structure/position", st.position.data(), static_cast<std::size_t>(st.position.size()));
    w.array("structure/target", st.target.data(), static_cast<std::size_t>(st.target.size()));
    solver.save(w);
    model.save(w);
    w.real("run.flux_integral", flux_integral);
    w.real("run.flux_square_integral", flux_square_integral);
    w.array("run/period_integral", period_integral);
    w.array("run/loop_time", loop_time);
    std::vector<double> flat;
    flat.reserve(loop_samples.size() * 3 * static_cast<std::size_t>(all_sections));
    for (const auto& row : loop_samples)
      for (const Measured& m : row) flat.insert(flat.end(), {m.flux, m.pressure, m.extra});
    w.array("run/loop_samples", flat);
    w.array("run/field_times", field_times);
    w.real("run.ib_seconds", solver.ib_seconds());
    w.real("run.wall_seconds", total_wall());
    w.real("run.loop_seconds", total_loop());
    w.commit();
  };

  nlohmann::json summary = {{"solver", Solver::name}, {"model", Case::name}, {"dt", dt}};
  const StopSignals stop_signals;
  try {
    for (long n = first_step + 1; n <= steps; ++n) {
      if (stop_signal != 0) {
        // SIGINT or SIGTERM: keep what was computed. A checkpoint of the last
        // whole step (--restart continues from it), the series up to it, the
        // current state as VTK, and a summary that says so.
        const int sig = stop_signal;
        std::string checkpoint_note;
        try {
          write_checkpoint(n - 1);
          checkpoint_note = fmt::format("; --restart {} continues it", folder.file("checkpoint.h5"));
        } catch (const std::exception& e) {
          checkpoint_note = fmt::format("; no checkpoint: {}", e.what());
        }
        last.X = X;
        last.t = solver.time();
        solver.snapshot(last);
        folder.ensure_fields();
        if (!fields) fields = std::make_unique<FieldWriter<Case>>(folder, model);
        fields->write("interrupted", last);
        flush_all();
        summary["status"] = "interrupted";
        summary["signal"] = sig == SIGINT ? "SIGINT" : "SIGTERM";
        summary["steps"] = n - 1;
        summary["t_stopped"] = solver.time();
        summary["net_flow"] = solver.time() > 0 ? nlohmann::json(flux_integral / solver.time()) : nlohmann::json(nullptr);
        summary["frequency"] = model.timing().frequency;
        summary["wall_seconds"] = total_wall();
        solver.summarize(summary);
        write_json(folder.file("summary.json"), summary);
        if (!options.quiet)
          std::cerr << fmt::format("\n{}: stopped by {} at t = {:.6g} s; the series, the state and the summary are saved{}\n",
                                   Solver::program, summary["signal"].get<std::string>(), solver.time(), checkpoint_note);
        return 128 + sig;
      }
      // What this step is followed by, decided once: the actions below, and
      // whether any of them reads the whole fields (the LBM then makes its
      // moments everywhere; else where needed, and the rest only if asked
      // for after all, as by a signal's snapshot). A loop step reads the
      // sections only inside the loop window, checked after the step.
      const bool sample_step = n % sample_every == 0 || n == steps;
      const bool loop_step = all_sections > 0 && loop_periods > 0 && n % loop_every == 0;
      const bool check_step = n % settings.check_interval == 0 || n == steps;
      const bool field_step = field_every > 0 && n % field_every == 0;
      const bool checkpoint_step = checkpoint_every > 0 && n % checkpoint_every == 0;
      solver.step(check_step || (named > 0 && sample_step) || loop_step || field_step || checkpoint_step);
      const Measured s = solver.section(model, X);
      if (!std::isfinite(s.flux) || !std::isfinite(s.pressure))
        throw NumericalError(fmt::format("t = {:.6g} s: the flux or pressure at the section is not finite", solver.time()));
      flux_integral += s.flux * dt;
      flux_square_integral += s.flux * s.flux * dt;
      period_integral[static_cast<std::size_t>((solver.time() - 0.5 * dt) / period)] += s.flux * dt;
      if (sample_step) sample(s);
      if (loop_step && solver.time() >= loop_t0 - 0.5 * dt && solver.time() < loop_t1 - 0.5 * dt) {
        solver.sections(model, X, 0, all_sections, section_now);
        loop_time.push_back(solver.time());
        loop_samples.push_back(section_now);
      }
      if (check_step) {
        solver.check();
        check_markers(X, grid, solver.time());
        last.X = X;
        last.t = solver.time();
        solver.snapshot(last);
      }
      if (field_step) {
        Snapshot<D> now{VectorField<D>(grid), ScalarField<D>(grid), X, solver.time()};
        solver.snapshot(now);
        dump_fields(now);
      }
      // Without checkpoints the series is flushed every 20000 steps; with them
      // at each checkpoint only, so that between checkpoints series.h5 is not
      // written at all and a SIGKILL finds it as the last checkpoint left it.
      if (checkpoint_every > 0) {
        if (checkpoint_step) write_checkpoint(n);
      } else if (n % 20000 == 0) {
        flush_all();
      }
      progress.update(solver.time(), n);
    }
  } catch (const NumericalError& e) {
    // The last state that passed the guards first, then the series and a summary saying what happened.
    if (!fields) {
      folder.ensure_fields();
      fields = std::make_unique<FieldWriter<Case>>(folder, model);
    }
    fields->write("last_finite", last);
    flush_all();
    summary["status"] = "numerical_failure";
    summary["error"] = e.what();
    summary["steps"] = std::lround(solver.time() / dt);
    summary["t_failed"] = solver.time();
    summary["last_finite_time"] = last.t;
    summary["wall_seconds"] = total_wall();
    solver.summarize_failure(summary);
    write_json(folder.file("summary.json"), summary);
    throw;
  }
  flush_all();
  const double loop_seconds = total_loop();

  // Net flow over the run, and over the last whole periods. Those are the
  // periodic steady state where there is one (analysis/loops.hpp: the longest
  // tail of at least 5 whole periods whose means all lie within 2% of the
  // run's RMS flux of their mean), else the last fifth of the periods (at
  // least one). The uncertainty is the standard error of the period means.
  std::vector<double> period_means;
  for (long p = 0; p < whole; ++p) period_means.push_back(period_integral[p] / period);
  const double rms_flux = std::sqrt(flux_square_integral / solver.time());
  const double tolerance = 0.02 * rms_flux;
  const auto steady = steady_state(period_means, tolerance, 5);
  long used = whole > 0 ? std::max(1L, whole / 5) : 0;
  double last_mean = 0.0, last_se = 0.0;
  if (steady) {
    used = steady->periods;
    last_mean = steady->mean;
    last_se = steady->uncertainty;
  } else if (used > 0) {
    for (long p = whole - used; p < whole; ++p) last_mean += period_means[p] / used;
    double var = 0.0;
    for (long p = whole - used; p < whole; ++p) var += (period_means[p] - last_mean) * (period_means[p] - last_mean);
    last_se = used > 1 ? std::sqrt(var / (used - 1) / used) : 0.0;
  }
  summary["steady_state"] = {{"reached", steady.has_value()},
                             {"tolerance", tolerance},
                             {"rms_flux", rms_flux},
                             {"first_period", steady ? nlohmann::json(steady->first_period) : nlohmann::json(nullptr)},
                             {"spread", steady ? nlohmann::json(steady->spread) : nlohmann::json(nullptr)}};
  const double cells = static_cast<double>(grid.size());
  const double net = flux_integral / solver.time();

  summary["loops"] = loops(loop_time, loop_samples, named, period, loop_t0, loop_periods, settings.loop_bins,
                           steady && steady->first_period <= whole - loop_periods, model, series);
  summary["status"] = "completed";
  summary["steps"] = steps;
  summary["t_end"] = solver.time();
  summary["net_flow"] = net;
  summary["net_flow_last_periods"] = used > 0 ? nlohmann::json(last_mean) : nlohmann::json(nullptr);
  summary["net_flow_last_periods_uncertainty"] = used > 0 ? nlohmann::json(last_se) : nlohmann::json(nullptr);
  summary["periods_used"] = used;
  summary["period_mean_flux"] = period_means;
  summary["wall_seconds"] = total_wall();
  summary["kernel"] = settings.kernel.name();
  summary["cells"] = grid.cells;
  summary["h"] = grid.h;
  summary["markers"] = model.structure().size();
  summary["frequency"] = model.timing().frequency;
  summary["threads"] = omp_get_max_threads();
  summary["steps_per_second"] = steps / loop_seconds;
  summary["mlups"] = cells * steps / loop_seconds / 1e6;
  summary["ib_fraction"] = solver.ib_seconds() / loop_seconds;
  model.summarize(summary);
  solver.summarize(summary);
  write_json(folder.file("summary.json"), summary);
  if (!options.quiet)
    std::cerr << fmt::format("  net flow {:+.5g} (last {} periods {}), {:.1f} MLUPS, IB {:.0f}% of the step, {:.1f} s\n",
                             net, used, summary["net_flow_last_periods"].dump(), cells * steps / loop_seconds / 1e6,
                             100.0 * solver.ib_seconds() / loop_seconds, total_wall());
  return 0;
}

template <template <class> class SolverT>
int run_model(const RunOptions& options) {
  const auto wall0 = Clock::now();
  Config config = Config::load(options.config, options.overrides, vpump_schema());
  const std::string name = config.choice("model.name", {"tank2d", "loop3d"});
  if (name == "loop3d") return run_case<SolverT, Loop3DCase>(config, options, wall0);
  return run_case<SolverT, Tank2DCase>(config, options, wall0);
}

}  // namespace

int run_lbm(const RunOptions& options) { return run_model<LbmSolver>(options); }
int run_spectral(const RunOptions& options) { return run_model<SpectralSolver>(options); }

}  // namespace vpump
