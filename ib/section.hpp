#pragma once
// Measurements on a tube cross-section (docs/model.md):
//   Q(t) = Int u_x dy between the current lower and upper walls at x,
//   P(t) = the mean of p over the same segment.
// Wall ordinates come from linear interpolation along each wall fiber;
// u_x and p are sampled bilinearly at the midpoints of intervals of at most h/4.
#include <array>

#include "core/grid.hpp"
#include "geometry/structure.hpp"
#include "geometry/loop3d.hpp"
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

/// Bilinear interpolation of a field on the periodic grid whose node (i, j)
/// sits at ((i + offset_x) h, (j + offset_y) h).
double bilinear(const Grid<2>& grid, const double* field, double x, double y, double offset_x = 0.0,
                double offset_y = 0.0);

/// Where a field's node 0 sits, in meshwidths: 0 for node fields; a MAC u_x
/// sits at (0, 1/2) and a cell-centred pressure at (1/2, 1/2).
struct SectionLayout {
  std::array<double, 2> flux_offset{0.0, 0.0};
  std::array<double, 2> pressure_offset{0.0, 0.0};
};

/// Q and P on the section. `u_x` and `p` are the raw fields (any units the caller scales).
SectionSample measure_section(const FlowSection& section, const Points<2>& X, const Grid<2>& grid, const double* u_x,
                              const double* p, const SectionLayout& layout = {});
inline SectionSample measure_section(const FlowSection& section, const Points<2>& X, const VectorField<2>& velocity,
                                     const ScalarField<2>& pressure) {
  return measure_section(section, X, velocity.grid(), velocity.component(0), pressure.component(0));
}

// ---- loop3d (docs/model.md) ------------------------------------------------
//   Q(t) = Int u_y dA over the disk in the plane y = section.y bounded by the
//   flux ring's current points, P(t) = the mean of p over the same disk.
// The disk's centre is the ring's centroid and its radius the ring points' mean
// distance from it, in the x-z plane. The integral is a midpoint rule on
// equal-area annuli (midpoint in r^2) times a periodic midpoint rule in angle,
// with steps of about h/2, on tricubic (4-point Lagrange) samples. It is exact
// for fields quadratic in x and z (Poiseuille flow) and converges fast for
// smooth ones (tests/ib/test_disk.cpp). The real limit is the IB wall's
// smeared width of about 2h, not the quadrature.

struct DiskSample {
  double flux = 0.0;      // cm^3/s
  double pressure = 0.0;  // dyn/cm^2
  double radius = 0.0;    // cm
  double area = 0.0;      // pi radius^2, cm^2
};

/// Tricubic (4-point Lagrange per axis, exact for cubics) interpolation of a
/// field on the periodic grid whose node (i, j, k) sits at
/// ((i + offset_x) h, (j + offset_y) h, (k + offset_z) h).
double tricubic(const Grid<3>& grid, const double* field, const Eigen::Vector3d& x,
                const std::array<double, 3>& offset = {0.0, 0.0, 0.0});

struct DiskLayout {
  std::array<double, 3> flux_offset{0.0, 0.0, 0.0};  // where u_y's node 0 sits, in meshwidths
  std::array<double, 3> pressure_offset{0.0, 0.0, 0.0};
};

/// Q and P on the loop's flux disk. `u_y` and `p` are raw fields (the caller scales).
DiskSample measure_disk(const Loop3D& model, const Points<3>& X, const Grid<3>& grid, const double* u_y,
                        const double* p, const DiskLayout& layout = {});

}  // namespace vpump
