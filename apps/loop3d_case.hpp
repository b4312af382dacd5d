#pragma once
// Model loop3d: the closed loop (docs/model.md, loop3d), as a Model whose
// volume statistics a checkpoint carries (apps/model_case.hpp). It has no
// sections along the tube: its only section is the top tube's flux disk.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "apps/model_case.hpp"
#include "core/config.hpp"
#include "geometry/loop3d.hpp"
#include "ib/section.hpp"
#include "lbm/lattice.hpp"
#include "output/series.hpp"
#include "output/vtk_writer.hpp"

namespace vpump {

struct Loop3DCase {
  static constexpr int D = 3;
  static constexpr const char* name = "loop3d";
  using Lattice = lbm::D3Q19;
  using Sample = DiskSample;                    // at the top tube's disk: Q, P, its radius and area
  static constexpr int flux_axis = 1;           // Q = Int u_y dA through the top tube's disk
  static constexpr double spectral_dt = 0.001;  // the paper's step (docs/model.md §6)
  static constexpr int lbm_reference_nx = 32;  // the default grid's cells along x (lbm.scaling = diffusive)

  Loop3D m;
  double volume0 = 0.0, volume = 0.0, max_drift = 0.0;

  explicit Loop3DCase(Config& c) : m(build_loop3d(Loop3DParams::from_config(c))) {
    c.resolve("pump.start", exact(m.params.pump.start));
    c.resolve("pump.end", exact(m.params.pump.end));
    volume0 = volume = m.volume(m.structure.position);
  }
  Grid<3>& grid() { return m.grid; }
  Structure<3>& structure() { return m.structure; }
  [[nodiscard]] const PumpTiming& timing() const { return m.params.pump.timing; }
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
  [[nodiscard]] DiskSample measure(const Points<3>& X, const Grid<3>& g, const double* u, const double* p,
                                   const std::array<double, 3>& u_offset, const std::array<double, 3>& p_offset) const {
    return measure_disk(m, X, g, u, p, DiskLayout{u_offset, p_offset});
  }
  [[nodiscard]] static std::vector<std::string> columns() { return {"time", "flux", "pressure", "disk_area", "volume"}; }
  [[nodiscard]] static std::vector<std::string> units() { return {"s", "cm^3/s", "dyn/cm^2", "cm^2", "cm^3"}; }
  /// The series row of a sample; the enclosed volume it records is also the
  /// one the summary reports, and its largest drift so far is kept.
  std::vector<double> row(double t, const DiskSample& s, const Points<3>& X) {
    volume = m.volume(X);
    max_drift = std::max(max_drift, std::abs(volume - volume0) / volume0);
    return {t, s.flux, s.pressure, s.area, volume};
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
    j["amplitude"] = m.params.pump.amplitude;
  }
  /// The last sample's volume and the largest drift (HasCheckpointState).
  std::array<CheckpointScalar, 2> checkpoint_scalars() {
    return {{{"model.volume", &volume}, {"model.volume_drift_max", &max_drift}}};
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

}  // namespace vpump
