// Model loop3d (docs/model.md §3) and its pump (Eq. 11).
#include "geometry/loop3d.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <numbers>
#include <vector>

#include <Eigen/Geometry>

#include "core/balance.hpp"
#include "core/error.hpp"
#include "geometry/tank2d.hpp"  // intervals_for

namespace vpump {

namespace {
constexpr double pi = std::numbers::pi;
}

double Loop3DParams::centreline_length() const { return 2 * soft_length() + 2 * pi * torus_radius(); }

Loop3DParams Loop3DParams::from_config(const Config& c) {
  Loop3DParams p;
  const auto cells = c.integers("domain.cells");
  if (cells.size() != 3 || cells[0] <= 0 || cells[1] <= 0 || cells[2] <= 0 || cells[0] > 4096 || cells[1] > 4096 ||
      cells[2] > 4096)
    c.reject("domain.cells", "three positive integers (nx ny nz) for loop3d, each at most 4096");
  p.cells = {static_cast<int>(cells[0]), static_cast<int>(cells[1]), static_cast<int>(cells[2])};
  const auto box = c.reals("loop3d.box");
  if (box.size() != 3 || !(box[0] > 0) || !(box[1] > 0) || !(box[2] > 0))
    c.reject("loop3d.box", "three positive lengths in cm (X Y Z)");
  p.box = {box[0], box[1], box[2]};
  const double hx = p.box[0] / p.cells[0];
  for (int d = 1; d < 3; ++d)
    if (std::abs(p.box[d] / p.cells[d] - hx) > 1e-12 * hx)
      c.reject("domain.cells", fmt::format("cells with cubic meshes: X/nx = Y/ny = Z/nz (here {}, {} and {})", hx,
                                           p.box[1] / p.cells[1], p.box[2] / p.cells[2]));
  // The loop must not cut itself (R below the torus radius Lz/4) and must stay
  // inside the box with a kernel's width (2h) to spare.
  const double r_max =
      std::min({p.torus_radius(), p.center_x(), p.y_left() - p.torus_radius(), p.soft_z()}) - 2 * hx;
  p.tube_radius = c.real("loop3d.tube_radius");
  if (!(p.tube_radius > 0) || !(p.tube_radius < r_max))
    c.reject("loop3d.tube_radius",
             fmt::format("a radius in (0, {:.6g}) cm, which keeps the loop off itself and 2h inside the box", r_max));
  p.spacing_per_h = c.real_in("loop3d.spacing_per_h", 0.0, 1.0);
  p.soft_tether = c.real_in("loop3d.soft_tether", 0.0, 1e12, true);
  p.rigid_tether = c.real_in("loop3d.rigid_tether", 0.0, 1e12, true);
  p.stretch = c.real_in("loop3d.stretch", 0.0, 1e12, true);
  p.bend = c.real_in("loop3d.bend", 0.0, 1e12, true);

  p.pump = PumpParams::from_config(c, p.tube_radius, 0.0, 1.0 / 3.0);
  return p;
}

LoopPump::LoopPump(const Structure<3>& s, int first, int count, double axis_z, double center_x, double radius,
                   double y_start, double y_end, double amplitude, PumpTiming timing)
    : y_start_(y_start), y_end_(y_end), amplitude_(amplitude), radius_(radius), timing_(timing) {
  const double length = y_end - y_start;
  for (int k = first; k < first + count; ++k) {
    const Eigen::Vector3d z = s.target.col(k);
    if (z.y() < y_start || z.y() > y_end) continue;
    const Eigen::Vector3d axis(center_x, z.y(), axis_z);
    index_.push_back(k);
    axis_.push_back(axis);
    normal_.push_back((z - axis).normalized());
    shape_.push_back(0.5 * (1.0 - std::cos(2 * pi * (z.y() - y_start) / length)));
  }
}

double LoopPump::displacement(double y0, double t) const {
  if (y0 < y_start_ || y0 > y_end_) return 0.0;
  const double tau = timing_.phase(t), active = timing_.duty * timing_.period();
  if (tau > active) return 0.0;
  const double time = 0.5 * (1.0 - std::cos(2 * pi * tau / active));
  return -amplitude_ * time * 0.5 * (1.0 - std::cos(2 * pi * (y0 - y_start_) / (y_end_ - y_start_)));
}

void LoopPump::update_targets(double t, Points<3>& target) const {
  const double tau = timing_.phase(t), active = timing_.duty * timing_.period();
  const double time = tau > active ? 0.0 : 0.5 * (1.0 - std::cos(2 * pi * tau / active));
  for (std::size_t n = 0; n < index_.size(); ++n)
    target.col(index_[n]) = axis_[n] + (radius_ - amplitude_ * time * shape_[n]) * normal_[n];
}

double Loop3D::volume(const Points<3>& X) const {
  // V = 1/6 sum over outward triangles of p0 . (p1 x p2). Per quad
  // (a, c) (a, c+1) (a+1, c+1) (a+1, c): the triangles 00-01-11 and 00-11-10.
  // The quads' terms on all threads, their sum in quad order on one.
  const int na = rings, nc = ring_points;
  std::vector<double> term(static_cast<std::size_t>(na) * static_cast<std::size_t>(nc));
#pragma omp parallel for schedule(static) if (static_cast<std::size_t>(na * nc) >= kParallelMarkers)
  for (int a = 0; a < na; ++a)
    for (int c = 0; c < nc; ++c) {
      const int a1 = (a + 1) % na, c1 = (c + 1) % nc;
      const Eigen::Vector3d p00 = X.col(a * nc + c), p01 = X.col(a * nc + c1), p11 = X.col(a1 * nc + c1),
                            p10 = X.col(a1 * nc + c);
      term[static_cast<std::size_t>(a * nc + c)] = p00.dot(p01.cross(p11)) + p00.dot(p11.cross(p10));
    }
  double v = 0.0;
  for (const double t : term) v += t;
  return v / 6.0;
}

Loop3D build_loop3d(const Loop3DParams& p) {
  Loop3D m;
  m.params = p;
  m.grid.cells = p.cells;
  m.grid.h = p.h();
  const double max_ds = p.spacing_per_h * p.h();
  const double R = p.tube_radius, Rt = p.torus_radius(), L = p.soft_length();
  const double cx = p.center_x(), y0 = p.y_left(), y1 = p.y_right(), zc = 0.5 * (p.soft_z() + p.rigid_z());

  // Ring counts: a multiple of 4, so that the mesh has the loop's mirror
  // symmetries; axial counts per segment, the tori counted on their outer side.
  const int nc = 4 * intervals_for(2 * pi * R, 4 * max_ds);
  const int n_tube = intervals_for(L, max_ds);
  const int n_torus = intervals_for(pi * (Rt + R), max_ds);
  m.segment_rings = {n_tube, n_torus, n_tube, n_torus};
  m.rings = 2 * n_tube + 2 * n_torus;
  m.ring_points = nc;

  // Centreline points and their in-plane outward normals e_perp = t x e_x.
  std::vector<Eigen::Vector3d> centre, perp;
  for (int k = 0; k < n_tube; ++k) {  // soft tube, +y
    centre.emplace_back(cx, y0 + L * k / n_tube, p.soft_z());
    perp.emplace_back(0.0, 0.0, -1.0);
  }
  for (int k = 0; k < n_torus; ++k) {  // right torus, theta from -pi/2 to pi/2
    const double th = -0.5 * pi + pi * k / n_torus;
    centre.emplace_back(cx, y1 + Rt * std::cos(th), zc + Rt * std::sin(th));
    perp.emplace_back(0.0, std::cos(th), std::sin(th));
  }
  for (int k = 0; k < n_tube; ++k) {  // rigid tube, -y
    centre.emplace_back(cx, y1 - L * k / n_tube, p.rigid_z());
    perp.emplace_back(0.0, 0.0, 1.0);
  }
  for (int k = 0; k < n_torus; ++k) {  // left torus, theta from pi/2 to 3 pi/2
    const double th = 0.5 * pi + pi * k / n_torus;
    centre.emplace_back(cx, y0 + Rt * std::cos(th), zc + Rt * std::sin(th));
    perp.emplace_back(0.0, std::cos(th), std::sin(th));
  }

  auto& s = m.structure;
  const int total = m.rings * nc;
  s.position.resize(3, total);
  for (int a = 0; a < m.rings; ++a)
    for (int c = 0; c < nc; ++c) {
      const double phi = 2 * pi * c / nc;
      s.position.col(a * nc + c) = centre[a] + R * (std::cos(phi) * Eigen::Vector3d::UnitX() + std::sin(phi) * perp[a]);
    }
  s.target = s.position;
  s.tether.resize(total);
  s.measure.resize(total);
  // Parts: the soft tube owns both of its end rings (y = Ly/4 and 3Ly/4, on
  // z = Lz/4), so that the loop's mirror symmetry y -> Ly - y holds for the
  // tethers too; the right torus starts one ring later.
  const char* names[4] = {"soft", "torus_right", "rigid", "torus_left"};
  const std::array<int, 4> part_rings = {n_tube + 1, n_torus - 1, n_tube, n_torus};
  int first_ring = 0;
  for (int g = 0; g < 4; ++g) {
    s.groups.push_back({names[g], first_ring * nc, part_rings[g] * nc, false});
    s.tether.segment(first_ring * nc, part_rings[g] * nc).setConstant(g == 0 ? p.soft_tether : p.rigid_tether);
    first_ring += part_rings[g];
  }
  auto id = [&](int a, int c) { return ((a + m.rings) % m.rings) * nc + (c + nc) % nc; };
  auto dist = [&](int i, int j) { return (s.position.col(j) - s.position.col(i)).norm(); };
  for (int a = 0; a < m.rings; ++a)
    for (int c = 0; c < nc; ++c) {
      const int k = id(a, c);
      s.links.push_back({k, id(a, c + 1), dist(k, id(a, c + 1)), p.stretch});  // ring
      s.links.push_back({k, id(a + 1, c), dist(k, id(a + 1, c)), p.stretch});  // axial
      // dA = the local axial spacing (dr = 1: the fiber label is dimensionless).
      s.measure(k) = 0.5 * (dist(id(a - 1, c), k) + dist(k, id(a + 1, c)));
    }
  if (p.bend > 0.0)
    for (int a = 0; a < m.rings; ++a)
      for (int c = 0; c < nc; ++c) {
        s.add_bend(id(a, c - 1), id(a, c), id(a, c + 1), p.bend);
        s.add_bend(id(a - 1, c), id(a, c), id(a + 1, c), p.bend);
      }
  s.shrink_bends();

  const double ys = y0 + p.pump.start * L, ye = y0 + p.pump.end * L;
  m.pump = LoopPump(s, 0, (n_tube + 1) * nc, p.soft_z(), cx, R, ys, ye, p.pump.amplitude, p.pump.timing);
  // The flux disk: the ring nearest the middle of the rigid tube.
  const int mid = n_tube + n_torus + n_tube / 2;
  m.section.ring = mid;
  m.section.y = centre[mid].y();
  return m;
}

}  // namespace vpump
