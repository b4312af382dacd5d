#pragma once
// The periodic compress-and-release drive of the tank2d tube (paper Eq. 17,
// generalised to any sub-range of the tube, docs/model.md §2).
//
// With tau = mod(t, P), P = 1/f:
//   A(x, t) = a sin(pi (Z_x - x0) / l) sin(pi tau / (d P))   if tau <= d P,
//   A(x, t) = 0                                              otherwise.
// The upper wall's target is y = yc + r - A, the lower wall's y = yc - r + A.
#include <Eigen/Core>
#include <vector>

#include "geometry/structure.hpp"

namespace vpump {

struct PumpTiming {
  double frequency = 1.0;  // f, Hz
  double duty = 0.5;       // d, fraction of the period that squeezes
  [[nodiscard]] double period() const { return 1.0 / frequency; }
  /// tau = mod(t, P), in [0, P).
  [[nodiscard]] double phase(double t) const;
  /// sin(pi tau / (d P)) during the squeeze, 0 in the rest phase (Eq. 17's time factor).
  [[nodiscard]] double squeeze(double t) const;
};

class Config;

/// The [pump] keys, read and validated the same way for both models.
struct PumpParams {
  PumpTiming timing{1.0, 0.5};
  double amplitude = 0.0;  // a, cm, in [0, tube radius]
  double start = 0.0;      // the pumped section, as fractions of the pumpable tube's length
  double end = 1.0;

  /// `auto` pump.start and pump.end take the model's defaults.
  static PumpParams from_config(const Config& c, double tube_radius, double default_start, double default_end);
};

class TankPump {
 public:
  TankPump() = default;
  /// Pumps the points of `upper` and `lower` whose x lies in [x0, x0 + length].
  TankPump(const Structure<2>& structure, const PointGroup& upper, const PointGroup& lower, double x0, double length,
           double amplitude, PumpTiming timing);

  /// A(x, t) of Eq. 17 at target abscissa x.
  [[nodiscard]] double displacement(double x, double t) const;
  /// Moves the pumped targets to their positions at time t. Others stay put.
  void update_targets(double t, Points<2>& target) const;
  [[nodiscard]] const PumpTiming& timing() const { return timing_; }
  [[nodiscard]] double x0() const { return x0_; }
  [[nodiscard]] double length() const { return length_; }
  [[nodiscard]] double amplitude() const { return amplitude_; }
  [[nodiscard]] int pumped_points() const { return static_cast<int>(index_.size()); }

 private:
  double x0_ = 0.0;
  double length_ = 1.0;
  double amplitude_ = 0.0;
  PumpTiming timing_{};
  std::vector<int> index_;        // pumped points
  std::vector<double> rest_y_;    // their rest ordinates
  std::vector<double> toward_;    // -1 for the upper wall (moves down), +1 for the lower
  std::vector<double> shape_;     // sin(pi (Z_x - x0) / l)
};

}  // namespace vpump
