#include "analysis/loops.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace vpump {

double signed_area(const std::vector<double>& P, const std::vector<double>& Q) {
  if (P.size() != Q.size() || P.size() < 3) throw std::invalid_argument("signed_area: a loop needs 3 or more (P, Q) samples");
  const std::size_t n = P.size();
  double a = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t j = (i + 1) % n;
    a += 0.5 * (std::abs(Q[i]) + std::abs(Q[j])) * (P[j] - P[i]);
  }
  return a;
}

PowerSplit power_split(const std::vector<double>& P, const std::vector<double>& Q, const std::vector<double>& A) {
  if (P.size() != Q.size() || P.size() != A.size() || P.size() < 3)
    throw std::invalid_argument("power_split: a loop needs 3 or more (P, Q, A) samples");
  const std::size_t n = P.size();
  PowerSplit s;
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t j = (i + 1) % n;
    if (!(A[i] > 0.0) || !(A[j] > 0.0)) throw std::invalid_argument("power_split: the section must stay open (A > 0)");
    // |v| on the segment as (|Q_i| + |Q_j|) / (A_i + A_j): then |v| (dF - P dA) = |v| A_mid dP
    // is exactly the signed area's |Q|_mid dP, and the discrete split sums to it.
    const double v = (std::abs(Q[i]) + std::abs(Q[j])) / (A[i] + A[j]);
    const double p = 0.5 * (P[i] + P[j]);
    s.pressure += v * (A[j] * P[j] - A[i] * P[i]);
    s.elastic -= v * p * (A[j] - A[i]);
  }
  return s;
}

std::optional<SteadyState> steady_state(const std::vector<double>& m, double tolerance, int min_periods) {
  const int n = static_cast<int>(m.size());
  if (min_periods < 1) throw std::invalid_argument("steady_state: min_periods must be at least 1");
  // Grow the trailing window backwards while it stays within the tolerance of its mean.
  std::optional<SteadyState> best;
  for (int k = n - min_periods; k >= 0; --k) {
    double mean = 0.0;
    for (int p = k; p < n; ++p) mean += m[p];
    mean /= n - k;
    double spread = 0.0;
    for (int p = k; p < n; ++p) spread = std::max(spread, std::abs(m[p] - mean));
    if (spread > tolerance) break;
    SteadyState s;
    s.first_period = k;
    s.periods = n - k;
    s.mean = mean;
    s.spread = spread;
    double var = 0.0;
    for (int p = k; p < n; ++p) var += (m[p] - mean) * (m[p] - mean);
    s.uncertainty = s.periods > 1 ? std::sqrt(var / (s.periods - 1) / s.periods) : 0.0;
    best = s;
  }
  return best;
}

}  // namespace vpump
