#pragma once
// Model tank2d: an open elastic tube inside a rigid tank in a periodic 2D box
// (paper Sec. 3, Table 2; docs/model.md §2). Everything scales with the grid:
// the spacing is the nearest ds <= spacing_per_h * h dividing each length.
#include <array>

#include "core/config.hpp"
#include "core/grid.hpp"
#include "geometry/pump.hpp"
#include "geometry/structure.hpp"

namespace vpump {

struct Tank2DParams {
  std::array<int, 2> cells{512, 128};
  std::array<double, 2> box{20.0, 5.0};  // cm
  double tube_center_y = 2.5;
  double tube_radius = 0.5;
  double tube_start = 20.0 / 3.0;        // x of the tube's left end
  double tube_end = 40.0 / 3.0;          // x of the tube's right end
  // Inset of the tank from the left/right and the bottom/top sides of the box:
  // 13 h at 512 x 128 on every side, deduced from M2 = 4704 with equal insets.
  std::array<double, 2> tank_inset{0.5078125, 0.5078125};
  double spacing_per_h = 0.25;           // Lagrangian spacing ds <= h / 4
  double tube_tether = 900.0;
  double tank_tether = 26000.0;
  double stretch = 120.0;                // c_s on the tube lines and the tank
  PumpParams pump{{1.05, 0.5}, 0.5, 0.25, 0.5};  // start and end: fractions of the tube length
  double flux_x = 40.0 / 3.0;

  /// Reads and validates [domain], [tank2d], [pump] and [diagnostics].
  static Tank2DParams from_config(const Config& config);
  [[nodiscard]] double h() const { return box[0] / cells[0]; }
};

/// A cross-section of the tube at abscissa x between its current walls.
struct FlowSection {
  double x = 0.0;
  PointGroup lower;
  PointGroup upper;
};

struct Tank2D {
  Tank2DParams params;
  Grid<2> grid;
  Structure<2> structure;
  TankPump pump;
  FlowSection section;  // where /flux is measured
};

/// Builds the structures, the pump and the flux section.
Tank2D build_tank2d(const Tank2DParams& params);

/// The number of equal intervals of size <= max_spacing that divide `length`.
int intervals_for(double length, double max_spacing);

}  // namespace vpump
