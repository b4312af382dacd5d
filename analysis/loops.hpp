#pragma once
// Flow-pressure loops and the periodic steady state (docs/model.md §4).
//
// A loop is one period of samples (P_i, Q_i), i = 0..n-1, taken as closed (the
// last sample joins the first). Its signed area is the closed integral
//   A_signed = closed-integral |Q| dP = A+ - A-,
// by the trapezoidal rule on each segment: sum_i (|Q_i| + |Q_i+1|)/2 (P_i+1 - P_i).
// A loop traversed clockwise in the (P, Q) plane with Q > 0 has a positive
// signed area; reversing the traversal flips the sign. Eq. 21 splits it, with
// v = Q / A, F = A P and A(t) the section's width (2D) or area (3D), into
//   pressure power  closed-integral |v| dF,
//   elastic power   - closed-integral |v| P dA,
// whose sum is closed-integral |v| A dP = A_signed. Discretely, on each segment
// |v| = (|Q_i| + |Q_j|) / (A_i + A_j), F and P A are differenced exactly and
// P dA uses the mean P, so the two parts sum to the signed area to rounding.
#include <optional>
#include <vector>

namespace vpump {

/// closed-integral |Q| dP over one closed loop of samples.
double signed_area(const std::vector<double>& P, const std::vector<double>& Q);

struct PowerSplit {
  double pressure = 0.0;  // closed-integral |v| dF
  double elastic = 0.0;   // - closed-integral |v| P dA
};
/// Eq. 21 over one closed loop; A > 0 is the section's width or area.
PowerSplit power_split(const std::vector<double>& P, const std::vector<double>& Q, const std::vector<double>& A);

/// When the flow settles into a periodic steady state: the first period k such
/// that every period mean from k on lies within `tolerance` of the mean of
/// those periods, with at least `min_periods` of them. Empty if none.
struct SteadyState {
  int first_period = 0;
  int periods = 0;          // the steady periods used
  double mean = 0.0;        // their mean of Q: the net flow in the steady state
  double uncertainty = 0.0; // the standard error of that mean (0 for one period)
  double spread = 0.0;      // max |period mean - mean| over the steady periods
};
std::optional<SteadyState> steady_state(const std::vector<double>& period_means, double tolerance, int min_periods);

}  // namespace vpump
