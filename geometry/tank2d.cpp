// Model tank2d (docs/model.md §2) and its pump (Eq. 17).
#include "geometry/tank2d.hpp"

#include <cmath>
#include <fmt/format.h>
#include <numbers>

#include "core/error.hpp"

namespace vpump {

TankPump::TankPump(const Structure<2>& structure, const PointGroup& upper, const PointGroup& lower, double x0,
                   double length, double amplitude, PumpTiming timing)
    : x0_(x0), length_(length), amplitude_(amplitude), timing_(timing) {
  auto collect = [&](const PointGroup& g, double toward) {
    for (int k = g.first; k < g.first + g.count; ++k) {
      const double x = structure.target(0, k);
      if (x < x0 || x > x0 + length) continue;
      index_.push_back(k);
      rest_y_.push_back(structure.target(1, k));
      toward_.push_back(toward);
      shape_.push_back(std::sin(std::numbers::pi * (x - x0) / length));
    }
  };
  collect(upper, -1.0);
  collect(lower, +1.0);
}

double TankPump::displacement(double x, double t) const {
  if (x < x0_ || x > x0_ + length_) return 0.0;
  return amplitude_ * std::sin(std::numbers::pi * (x - x0_) / length_) * timing_.squeeze(t);
}

void TankPump::update_targets(double t, Points<2>& target) const {
  const double s = amplitude_ * timing_.squeeze(t);
  for (std::size_t n = 0; n < index_.size(); ++n) target(1, index_[n]) = rest_y_[n] + toward_[n] * s * shape_[n];
}

int intervals_for(double length, double max_spacing) {
  // The smallest count whose spacing does not exceed max_spacing; the 1e-9
  // keeps exact multiples (the paper's grid) from gaining an interval to rounding.
  return static_cast<int>(std::ceil(length / max_spacing - 1e-9));
}

Tank2DParams Tank2DParams::from_config(const Config& c) {
  Tank2DParams p;
  const auto cells = c.integers("domain.cells");
  if (cells.size() != 2 || cells[0] <= 0 || cells[1] <= 0 || cells[0] > 1 << 16 || cells[1] > 1 << 16)
    c.reject("domain.cells", "two positive integers (nx ny) for tank2d, each at most 65536");
  p.cells = {static_cast<int>(cells[0]), static_cast<int>(cells[1])};
  const auto box = c.reals("tank2d.box");
  if (box.size() != 2 || !(box[0] > 0) || !(box[1] > 0)) c.reject("tank2d.box", "two positive lengths in cm (X Y)");
  p.box = {box[0], box[1]};
  const double hx = p.box[0] / p.cells[0];
  const double hy = p.box[1] / p.cells[1];
  if (std::abs(hx - hy) > 1e-12 * hx)
    c.reject("domain.cells", fmt::format("cells with square meshes: X/nx = Y/ny (here {} and {})", hx, hy));

  p.tube_center_y = c.real_in("tank2d.tube_center_y", 0.0, p.box[1]);
  p.tube_radius = c.real_in("tank2d.tube_radius", 0.0, p.box[1] / 2);
  p.tube_start = c.is_auto("tank2d.tube_start") ? p.box[0] / 3 : c.real_in("tank2d.tube_start", 0.0, p.box[0], true);
  p.tube_end = c.is_auto("tank2d.tube_end") ? 2 * p.box[0] / 3 : c.real_in("tank2d.tube_end", 0.0, p.box[0]);
  if (!(p.tube_end > p.tube_start)) c.reject("tank2d.tube_end", fmt::format("a value above tank2d.tube_start = {}", p.tube_start));
  const auto inset = c.reals("tank2d.tank_inset");
  const bool one_or_two = inset.size() == 1 || inset.size() == 2;
  if (one_or_two) p.tank_inset = {inset.front(), inset.back()};
  if (!one_or_two || !(p.tank_inset[0] > 0) || !(p.tank_inset[1] > 0) ||
      p.tube_start <= p.tank_inset[0] || p.tube_end >= p.box[0] - p.tank_inset[0] ||
      p.tube_center_y - p.tube_radius <= p.tank_inset[1] || p.tube_center_y + p.tube_radius >= p.box[1] - p.tank_inset[1])
    c.reject("tank2d.tank_inset",
             "one positive inset for every side, or two (from the left and right sides, from the bottom and top), "
             "in cm, that leave the tube strictly inside the tank");
  p.spacing_per_h = c.real_in("tank2d.spacing_per_h", 0.0, 1.0);
  p.tube_tether = c.real_in("tank2d.tube_tether", 0.0, 1e12, true);
  p.tank_tether = c.real_in("tank2d.tank_tether", 0.0, 1e12, true);
  p.stretch = c.real_in("tank2d.stretch", 0.0, 1e12, true);

  p.pump = PumpParams::from_config(c, p.tube_radius, 0.25, 0.5);
  p.flux_x = c.is_auto("diagnostics.flux_x") ? p.tube_end : c.real("diagnostics.flux_x");
  if (p.flux_x < p.tube_start || p.flux_x > p.tube_end)
    c.reject("diagnostics.flux_x", fmt::format("an x in [{}, {}] cm, along the tube", p.tube_start, p.tube_end));
  return p;
}

namespace {

/// Points at the centres of n equal intervals of the segment a -> b.
Points<2> open_line(Eigen::Vector2d a, Eigen::Vector2d b, int n) {
  Points<2> pts(2, n);
  for (int k = 0; k < n; ++k) pts.col(k) = a + (b - a) * ((k + 0.5) / n);
  return pts;
}

}  // namespace

Tank2D build_tank2d(const Tank2DParams& p) {
  Tank2D model;
  model.params = p;
  model.grid.cells = p.cells;
  model.grid.h = p.h();
  const double max_ds = p.spacing_per_h * p.h();

  // Elastic tube: two open fibers, linked to nothing; each point is the centre
  // of an interval of length ds, so its measure is ds (683 points at 512 x 128).
  const double tube_length = p.tube_end - p.tube_start;
  const int n_tube = intervals_for(tube_length, max_ds);
  const double ds_tube = tube_length / n_tube;
  const double y_lo = p.tube_center_y - p.tube_radius;
  const double y_hi = p.tube_center_y + p.tube_radius;
  auto& s = model.structure;
  const PointGroup lower = s.add_fiber("tube_lower", open_line({p.tube_start, y_lo}, {p.tube_end, y_lo}, n_tube), ds_tube,
                                       p.stretch, p.tube_tether, false);
  const PointGroup upper = s.add_fiber("tube_upper", open_line({p.tube_start, y_hi}, {p.tube_end, y_hi}, n_tube), ds_tube,
                                       p.stretch, p.tube_tether, false);

  // Rigid tank: one closed rectangular fiber, counter-clockwise from its lower
  // left corner. Each side gets its own even spacing (4704 points at 512 x 128).
  const double x0 = p.tank_inset[0], x1 = p.box[0] - p.tank_inset[0];
  const double y0 = p.tank_inset[1], y1 = p.box[1] - p.tank_inset[1];
  const Eigen::Vector2d corners[4] = {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
  std::vector<Eigen::Vector2d> tank;
  std::vector<double> tank_measure;
  for (int side = 0; side < 4; ++side) {
    const Eigen::Vector2d a = corners[side], b = corners[(side + 1) % 4];
    const int n = intervals_for((b - a).norm(), max_ds);
    for (int k = 0; k < n; ++k) {
      tank.push_back(a + (b - a) * (double(k) / n));
      tank_measure.push_back((b - a).norm() / n);
    }
  }
  Points<2> tank_points(2, static_cast<int>(tank.size()));
  for (std::size_t k = 0; k < tank.size(); ++k) tank_points.col(static_cast<int>(k)) = tank[k];
  const PointGroup& tank_group = s.add_fiber("tank", tank_points, 0.0, p.stretch, p.tank_tether, true);
  // A corner point's measure is the mean of its two sides' spacings; the others keep their own.
  const int m = tank_group.count;
  for (int k = 0; k < m; ++k)
    s.measure(tank_group.first + k) = 0.5 * (tank_measure[k] + tank_measure[(k + m - 1) % m]);

  model.pump = TankPump(s, upper, lower, p.tube_start + p.pump.start * tube_length,
                        (p.pump.end - p.pump.start) * tube_length, p.pump.amplitude, p.pump.timing);
  model.section = FlowSection{p.flux_x, lower, upper};
  return model;
}

}  // namespace vpump
