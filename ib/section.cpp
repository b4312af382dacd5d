#include "ib/section.hpp"

#include <algorithm>
#include <cmath>

namespace vpump {

double wall_height(const Points<2>& X, const PointGroup& wall, double x) {
  const int first = wall.first, last = wall.first + wall.count - 1;
  if (x <= X(0, first)) return X(1, first);
  if (x >= X(0, last)) return X(1, last);
  for (int k = first; k < last; ++k) {
    const double xa = X(0, k), xb = X(0, k + 1);
    if ((xa <= x && x <= xb) || (xb <= x && x <= xa)) {
      const double t = xb == xa ? 0.5 : (x - xa) / (xb - xa);
      return X(1, k) + t * (X(1, k + 1) - X(1, k));
    }
  }
  return X(1, last);
}

double bilinear(const Grid<2>& g, const double* field, double x, double y, double offset_x, double offset_y) {
  const double sx = x / g.h - offset_x, sy = y / g.h - offset_y;
  const int i0 = static_cast<int>(std::floor(sx)), j0 = static_cast<int>(std::floor(sy));
  const double tx = sx - i0, ty = sy - j0;
  const int i1 = g.wrap(i0 + 1, 0), j1 = g.wrap(j0 + 1, 1);
  const int ia = g.wrap(i0, 0), ja = g.wrap(j0, 1);
  return (1 - tx) * (1 - ty) * field[g.index(ia, ja)] + tx * (1 - ty) * field[g.index(i1, ja)] +
         (1 - tx) * ty * field[g.index(ia, j1)] + tx * ty * field[g.index(i1, j1)];
}

SectionSample measure_section(const FlowSection& section, const Points<2>& X, const Grid<2>& g, const double* u_x,
                              const double* pressure, const SectionLayout& layout) {
  SectionSample s;
  s.y_lower = wall_height(X, section.lower, section.x);
  s.y_upper = wall_height(X, section.upper, section.x);
  const double width = s.y_upper - s.y_lower;
  if (!(width > 0.0)) return s;  // walls touching or crossed: no open section
  const int n = std::max(1, static_cast<int>(std::ceil(width / (0.25 * g.h))));
  const double dy = width / n;
  double q = 0.0, p = 0.0;
  for (int m = 0; m < n; ++m) {
    const double y = s.y_lower + (m + 0.5) * dy;
    q += bilinear(g, u_x, section.x, y, layout.flux_offset[0], layout.flux_offset[1]);
    p += bilinear(g, pressure, section.x, y, layout.pressure_offset[0], layout.pressure_offset[1]);
  }
  s.flux = q * dy;
  s.pressure = p / n;
  return s;
}

}  // namespace vpump
