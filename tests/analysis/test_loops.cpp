// Signed areas, the Eq. 21 split and the steady-state detector on analytic loops.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "analysis/loops.hpp"

using namespace vpump;

namespace {
constexpr double pi = std::numbers::pi;

/// An ellipse (P, Q) = (a cos th, c + b sin th), n samples, th increasing (counter-clockwise) or not.
void ellipse(double a, double b, double c, int n, bool reverse, std::vector<double>& P, std::vector<double>& Q) {
  P.resize(n);
  Q.resize(n);
  for (int i = 0; i < n; ++i) {
    const double th = 2 * pi * i / n * (reverse ? -1 : 1);
    P[i] = a * std::cos(th);
    Q[i] = c + b * std::sin(th);
  }
}
}  // namespace

TEST(SignedArea, EllipseAboveTheAxisHasItsAreaWithTheOrientationsSign) {
  // Counter-clockwise with Q > 0: closed-integral Q dP = -pi a b. Clockwise: +pi a b.
  std::vector<double> P, Q;
  ellipse(3.0, 0.5, 2.0, 400, false, P, Q);
  EXPECT_NEAR(signed_area(P, Q), -pi * 3.0 * 0.5, 1e-3);
  ellipse(3.0, 0.5, 2.0, 400, true, P, Q);
  EXPECT_NEAR(signed_area(P, Q), pi * 3.0 * 0.5, 1e-3);
  // Second order in the sampling.
  ellipse(3.0, 0.5, 2.0, 50, true, P, Q);
  const double e50 = std::abs(signed_area(P, Q) - pi * 1.5);
  ellipse(3.0, 0.5, 2.0, 100, true, P, Q);
  const double e100 = std::abs(signed_area(P, Q) - pi * 1.5);
  EXPECT_GT(std::log2(e50 / e100), 1.8);
}

TEST(SignedArea, LoopCrossingZeroFlowCountsBothHalves) {
  // c = 0: the halves above and below Q = 0 cancel, A+ = A- = ab.
  std::vector<double> P, Q;
  ellipse(2.0, 1.0, 0.0, 2000, true, P, Q);
  EXPECT_NEAR(signed_area(P, Q), 0.0, 1e-9);
  // c = b/2 crosses Q = 0: the part below the axis now subtracts less than it would add.
  const double a = 2.0, b = 1.0, c = 0.5;
  ellipse(a, b, c, 20000, true, P, Q);
  // Independent check: the plain integral of |Q| dP by a fine midpoint rule in theta.
  double ref = 0.0;
  const int m = 2000000;
  for (int i = 0; i < m; ++i) {
    const double th = -2 * pi * (i + 0.5) / m;
    ref += std::abs(c + b * std::sin(th)) * a * std::sin(th) * (2 * pi / m);  // dP = -a sin th dth, dth < 0
  }
  EXPECT_NEAR(signed_area(P, Q), ref, 1e-6);
  EXPECT_GT(signed_area(P, Q), 0.0);
  EXPECT_LT(signed_area(P, Q), pi * a * b);  // less than the loop with no part below Q = 0
}

TEST(SignedArea, ReversedTraversalFlipsTheSign) {
  std::vector<double> P, Q;
  ellipse(1.3, 0.7, 0.2, 301, false, P, Q);
  const double forward = signed_area(P, Q);
  std::reverse(P.begin(), P.end());
  std::reverse(Q.begin(), Q.end());
  EXPECT_NEAR(signed_area(P, Q), -forward, 1e-12);
  EXPECT_NE(forward, 0.0);
}

TEST(PowerSplit, PressureAndElasticPowerSumToTheSignedArea) {
  // A section whose width breathes with the pressure: A = 1 + 0.3 cos(th + 0.4).
  const int n = 4000;
  std::vector<double> P(n), Q(n), A(n);
  for (int i = 0; i < n; ++i) {
    const double th = -2 * pi * i / n;
    P[i] = 2.0 * std::cos(th);
    Q[i] = 0.4 + std::sin(th);
    A[i] = 1.0 + 0.3 * std::cos(th + 0.4);
  }
  const PowerSplit s = power_split(P, Q, A);
  // Sum = closed-integral |v| A dP = closed-integral |Q| dP, exactly in the discrete split.
  EXPECT_NEAR(s.pressure + s.elastic, signed_area(P, Q), 1e-12);
  // Each part converges: the elastic power of the breathing section against a finer loop.
  std::vector<double> P2(2 * n), Q2(2 * n), A2(2 * n);
  for (int i = 0; i < 2 * n; ++i) {
    const double th = -2 * pi * i / (2 * n);
    P2[i] = 2.0 * std::cos(th);
    Q2[i] = 0.4 + std::sin(th);
    A2[i] = 1.0 + 0.3 * std::cos(th + 0.4);
  }
  EXPECT_NEAR(power_split(P2, Q2, A2).elastic, s.elastic, 1e-5 * std::abs(s.elastic));
  EXPECT_GT(std::abs(s.elastic), 1e-3);  // the breathing section does elastic work
  // A rigid section does none.
  std::fill(A.begin(), A.end(), 1.7);
  const PowerSplit r = power_split(P, Q, A);
  EXPECT_NEAR(r.elastic, 0.0, 1e-14);
  EXPECT_NEAR(r.pressure, signed_area(P, Q), 1e-12);
}

TEST(SteadyState, FindsTheSettledTailAndItsUncertainty) {
  // A transient decaying onto 1.2, with small alternating noise.
  std::vector<double> m;
  for (int k = 0; k < 60; ++k) m.push_back(1.2 - 2.0 * std::exp(-k / 4.0) + 0.01 * (k % 2 ? 1 : -1));
  const auto s = steady_state(m, 0.05, 5);
  ASSERT_TRUE(s.has_value());
  EXPECT_NEAR(s->mean, 1.2, 0.01);
  EXPECT_LE(s->spread, 0.05);
  EXPECT_GT(s->first_period, 8);   // the transient is excluded ...
  EXPECT_LT(s->first_period, 25);  // ... but not the settled periods
  EXPECT_EQ(s->periods, 60 - s->first_period);
  EXPECT_GT(s->uncertainty, 0.0);
  EXPECT_LT(s->uncertainty, 0.01);
  // A flow that keeps drifting never settles.
  std::vector<double> drift;
  for (int k = 0; k < 60; ++k) drift.push_back(0.1 * k);
  EXPECT_FALSE(steady_state(drift, 0.05, 5).has_value());
}
