#pragma once
// Model tank2d: the open tube in the tank (docs/model.md, tank2d), as a Model
// with tube sections (apps/model_case.hpp).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "apps/model_case.hpp"
#include "core/config.hpp"
#include "geometry/tank2d.hpp"
#include "ib/section.hpp"
#include "lbm/lattice.hpp"
#include "output/series.hpp"
#include "output/vtk_writer.hpp"

namespace vpump {

struct Tank2DCase {
  static constexpr int D = 2;
  static constexpr const char* name = "tank2d";
  using Lattice = lbm::D2Q9;
  using Sample = TubeSample;           // at the flux section: Q, P and its width
  static constexpr int flux_axis = 0;  // Q = Int u_x dy
  // The paper's 0.00195 s blows up at 512x128 and 0.001 s passes the CFL limit
  // at 2.15 Hz after 27 s (docs/validation.md): 0.0005 s is the default.
  static constexpr double spectral_dt = 0.0005;
  static constexpr int lbm_reference_nx = 512;  // the default grid's cells along x (lbm.scaling = diffusive)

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
    c.resolve("pump.start", exact(m.params.pump.start));
    c.resolve("pump.end", exact(m.params.pump.end));
    c.resolve("tank2d.tube_start", exact(m.params.tube_start));
    c.resolve("tank2d.tube_end", exact(m.params.tube_end));
    c.resolve("diagnostics.flux_x", exact(m.params.flux_x));
  }
  Grid<2>& grid() { return m.grid; }
  Structure<2>& structure() { return m.structure; }
  [[nodiscard]] const PumpTiming& timing() const { return m.params.pump.timing; }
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
  [[nodiscard]] TubeSample measure(const Points<2>& X, const Grid<2>& g, const double* u, const double* p,
                                   const std::array<double, 2>& u_offset, const std::array<double, 2>& p_offset) const {
    return sample_at(m.section, X, g, u, p, u_offset, p_offset);
  }
  /// Q, P and the width at sections [first, first + count), raw units.
  void measure_sections(int first, int count, const Points<2>& X, const Grid<2>& g, const double* u, const double* p,
                        const std::array<double, 2>& u_offset, const std::array<double, 2>& p_offset,
                        std::vector<TubeSample>& out) const {
    out.resize(count);
#pragma omp parallel for schedule(static)
    for (int k = 0; k < count; ++k) out[k] = sample_at(sections[first + k], X, g, u, p, u_offset, p_offset);
  }
  [[nodiscard]] int named_sections() const { return named; }
  [[nodiscard]] int loop_sections() const { return static_cast<int>(sections.size()) - named; }
  [[nodiscard]] double section_position(int k) const { return sections[k].x; }
  static constexpr const char* section_units = "cm^2/s";
  /// width: the walls' distance at the flux section; min_width: the smallest
  /// distance between facing wall points along the whole tube (its narrowest
  /// opening, in the pumped part while it squeezes).
  [[nodiscard]] static std::vector<std::string> columns() { return {"time", "flux", "pressure", "width", "min_width"}; }
  [[nodiscard]] static std::vector<std::string> units() { return {"s", "cm^2/s", "dyn/cm^2", "cm", "cm"}; }
  [[nodiscard]] std::vector<double> row(double t, const TubeSample& s, const Points<2>& X) const {
    return {t, s.flux, s.pressure, s.width, min_width(X)};
  }
  /// Facing points share their index along the two open fibers (geometry/tank2d.cpp).
  [[nodiscard]] double min_width(const Points<2>& X) const {
    double w = std::numeric_limits<double>::infinity();
    for (int k = 0; k < m.section.lower.count; ++k)
      w = std::min(w, (X.col(m.section.upper.first + k) - X.col(m.section.lower.first + k)).norm());
    return w;
  }
  void attributes(SeriesFile& f) const { f.attribute("flux_x", m.section.x); }
  void summarize(nlohmann::json& j) const { j["flux_x"] = m.section.x; }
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

 private:
  static TubeSample sample_at(const FlowSection& section, const Points<2>& X, const Grid<2>& g, const double* u,
                              const double* p, const std::array<double, 2>& u_offset,
                              const std::array<double, 2>& p_offset) {
    const SectionSample s = measure_section(section, X, g, u, p, SectionLayout{u_offset, p_offset});
    return {s.flux, s.pressure, s.y_upper - s.y_lower};
  }
};

}  // namespace vpump
