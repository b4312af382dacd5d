#include "ib/section.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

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

double tricubic(const Grid<3>& g, const double* field, const Eigen::Vector3d& x, const std::array<double, 3>& offset) {
  std::array<std::array<int, 4>, 3> idx{};
  std::array<std::array<double, 4>, 3> w{};
  for (int d = 0; d < 3; ++d) {
    const double s = x[d] / g.h - offset[d];
    const int i0 = static_cast<int>(std::floor(s));
    const double t = s - i0;
    w[d] = {-t * (t - 1) * (t - 2) / 6, (t + 1) * (t - 1) * (t - 2) / 2, -(t + 1) * t * (t - 2) / 2,
            (t + 1) * t * (t - 1) / 6};
    for (int m = 0; m < 4; ++m) idx[d][m] = g.wrap(i0 - 1 + m, d);
  }
  double v = 0.0;
  for (int c = 0; c < 4; ++c)
    for (int b = 0; b < 4; ++b) {
      double row = 0.0;
      for (int a = 0; a < 4; ++a) row += w[0][a] * field[g.index(idx[0][a], idx[1][b], idx[2][c])];
      v += w[2][c] * w[1][b] * row;
    }
  return v;
}

DiskSample measure_disk(const Loop3D& model, const Points<3>& X, const Grid<3>& g, const double* u_y,
                        const double* pressure, const DiskLayout& layout) {
  const int nc = model.ring_points, first = model.section.ring * nc;
  double cx = 0.0, cz = 0.0;
  for (int c = 0; c < nc; ++c) {
    cx += X(0, first + c);
    cz += X(2, first + c);
  }
  cx /= nc;
  cz /= nc;
  double radius = 0.0;
  for (int c = 0; c < nc; ++c) radius += std::hypot(X(0, first + c) - cx, X(2, first + c) - cz);
  radius /= nc;
  DiskSample s;
  s.radius = radius;
  s.area = std::numbers::pi * radius * radius;
  if (!(radius > 0.0)) return s;
  // Equal-area annuli (midpoint in r^2) and a periodic midpoint rule in angle.
  const double step = 0.5 * g.h;
  const int nr = std::max(4, static_cast<int>(std::ceil(radius / step)));
  const int nt = std::max(8, static_cast<int>(std::ceil(2 * std::numbers::pi * radius / step)));
  const double w = s.area / (static_cast<double>(nr) * nt);
  // The samples on all threads, their sums in sample order on one.
  std::vector<double> uq(static_cast<std::size_t>(nr) * static_cast<std::size_t>(nt)), up(uq.size());
#pragma omp parallel for schedule(static) if (nr * nt >= 512)
  for (int a = 0; a < nr; ++a) {
    const double r = radius * std::sqrt((a + 0.5) / nr);
    for (int b = 0; b < nt; ++b) {
      const double th = 2 * std::numbers::pi * (b + 0.5) / nt;
      const Eigen::Vector3d x(cx + r * std::cos(th), model.section.y, cz + r * std::sin(th));
      uq[static_cast<std::size_t>(a * nt + b)] = tricubic(g, u_y, x, layout.flux_offset);
      up[static_cast<std::size_t>(a * nt + b)] = tricubic(g, pressure, x, layout.pressure_offset);
    }
  }
  double q = 0.0, p = 0.0;
  for (std::size_t i = 0; i < uq.size(); ++i) {
    q += uq[i];
    p += up[i];
  }
  q *= w;
  p /= static_cast<double>(nr) * nt;
  s.flux = q;
  s.pressure = p;
  return s;
}

}  // namespace vpump
