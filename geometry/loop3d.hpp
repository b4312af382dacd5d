#pragma once
// Model loop3d: a closed loop of a rigid tube, two half tori and a soft tube in
// a periodic 3D box (paper Sec. 2, Table 1; docs/model.md §3).
//
// The loop lies in the plane x = Lx/2. Its centreline runs, with arclength s:
//   the soft tube   (Lx/2, y, Lz/4),  y from Ly/4 to 3Ly/4   (+y);
//   the right torus, centre (3Ly/4, Lz/2), from below to above;
//   the rigid tube  (Lx/2, y, 3Lz/4), y from 3Ly/4 to Ly/4   (-y);
//   the left torus,  centre (Ly/4, Lz/2), from above to below.
// The torus major radius is (3Lz/4 - Lz/4)/2 = Lz/4. The surface is a
// structured quad mesh of Na rings of Nc points: each ring is a closed
// circumferential fiber, and the Nc axial fibers are closed loops of Na
// points. Point (a, c) has index a Nc + c;
// ring a sits at centreline point P_a with outward frame e_x, e_perp, at
//   X = P_a + R (cos phi_c e_x + sin phi_c e_perp),  phi_c = 2 pi c / Nc.
// Every point links to its 4 neighbours (stretching c_s) and bends along both
// families (c_b). The Lagrangian measure is the local axial spacing ds: the
// paper's units (c_t in g/(s^2 cm), c_s in g cm/s^2) make the fiber label r
// dimensionless, dr = 1 (docs/model.md §1).
#include <array>
#include <string>

#include "core/config.hpp"
#include "core/grid.hpp"
#include "geometry/pump.hpp"
#include "geometry/structure.hpp"

namespace vpump {

struct Loop3DParams {
  std::array<int, 3> cells{32, 128, 64};
  std::array<double, 3> box{4.0, 16.0, 8.0};  // cm
  double tube_radius = 0.8;
  double spacing_per_h = 0.5;  // Lagrangian spacing <= h/2 in both directions
  double soft_tether = 10.0;
  double rigid_tether = 1000.0;  // the rigid tube and both tori
  double stretch = 100.0;
  double bend = 0.2;
  PumpParams pump{{3.0, 0.5}, 0.375, 0.0, 1.0 / 3.0};  // start and end: fractions of the soft tube's length

  /// Reads and validates [domain], [loop3d] and [pump].
  static Loop3DParams from_config(const Config& config);
  [[nodiscard]] double h() const { return box[0] / cells[0]; }
  [[nodiscard]] double center_x() const { return box[0] / 2; }
  [[nodiscard]] double soft_z() const { return box[2] / 4; }
  [[nodiscard]] double rigid_z() const { return 3 * box[2] / 4; }
  [[nodiscard]] double y_left() const { return box[1] / 4; }
  [[nodiscard]] double y_right() const { return 3 * box[1] / 4; }
  [[nodiscard]] double torus_radius() const { return (rigid_z() - soft_z()) / 2; }
  [[nodiscard]] double soft_length() const { return y_right() - y_left(); }
  /// The centreline's length, 2 L + 2 pi R_torus.
  [[nodiscard]] double centreline_length() const;
};

/// The concentric squeeze of Eq. 11 on [y_start, y_end] of the soft tube:
///   A = -a c(t) (1 - cos(2 pi (y0 - y_start) / l)) / 2,  l = y_end - y_start,
///   c(t) = (1 - cos(2 pi tau / (d P))) / 2 for tau <= d P, else 0,
/// so A lies in [-a, 0]. A pumped point's target is C + (R + A) n.
class LoopPump {
 public:
  LoopPump() = default;
  LoopPump(const Structure<3>& structure, int first_point, int points, double axis_z, double center_x, double radius,
           double y_start, double y_end, double amplitude, PumpTiming timing);
  /// Eq. 11's A at rest ordinate y0 and time t.
  [[nodiscard]] double displacement(double y0, double t) const;
  void update_targets(double t, Points<3>& target) const;
  [[nodiscard]] int pumped_points() const { return static_cast<int>(index_.size()); }
  [[nodiscard]] double y_start() const { return y_start_; }
  [[nodiscard]] double y_end() const { return y_end_; }
  [[nodiscard]] const PumpTiming& timing() const { return timing_; }

 private:
  double y_start_ = 0.0, y_end_ = 1.0, amplitude_ = 0.0, radius_ = 1.0;
  PumpTiming timing_{};
  std::vector<int> index_;
  std::vector<double> shape_;              // (1 - cos(2 pi (y0 - y_start)/l)) / 2
  std::vector<Eigen::Vector3d> axis_, normal_;  // C and n of each pumped point
};

/// The disk where the loop's flux is measured: the ring at the middle of the
/// rigid tube, normal +y.
struct DiskSection {
  int ring = 0;        // axial index a of the ring
  double y = 0.0;      // the plane y = const
};

struct Loop3D {
  Loop3DParams params;
  Grid<3> grid;
  Structure<3> structure;
  LoopPump pump;
  DiskSection section;
  int rings = 0;              // Na
  int ring_points = 0;        // Nc
  std::array<int, 4> segment_rings{};  // centreline intervals: soft, right torus, rigid, left torus
  /// The volume enclosed by the surface X, by the divergence theorem over the
  /// mesh's two outward triangles per quad.
  [[nodiscard]] double volume(const Points<3>& X) const;
};

Loop3D build_loop3d(const Loop3DParams& params);

}  // namespace vpump
