#pragma once
// Measurements on a tube cross-section (spec/model.md §2):
//   Q(t) = Int u_x dy between the current lower and upper walls at x,
//   P(t) = the mean of p over the same segment.
// Wall ordinates come from linear interpolation along each wall fiber;
// u_x and p are sampled bilinearly at the midpoints of intervals of at most h/4.
#include "core/grid.hpp"
#include "geometry/structure.hpp"
#include "geometry/tank2d.hpp"

namespace vpump {

struct SectionSample {
  double flux = 0.0;      // cm^2/s
  double pressure = 0.0;  // dyn/cm^2 (2D: per unit depth)
  double y_lower = 0.0;
  double y_upper = 0.0;
};

/// The ordinate of a wall fiber (points ordered by x) at abscissa x; beyond
/// its ends, the nearest end point's ordinate.
double wall_height(const Points<2>& X, const PointGroup& wall, double x);

/// Bilinear interpolation of a node field on the periodic grid.
double bilinear(const Grid<2>& grid, const double* field, double x, double y);

SectionSample measure_section(const FlowSection& section, const Points<2>& X, const VectorField<2>& velocity,
                              const ScalarField<2>& pressure);

}  // namespace vpump
