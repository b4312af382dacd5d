// Tether and stretching forces equal minus the gradient of their discrete energy.
#include <gtest/gtest.h>

#include <random>

#include "ib/forces.hpp"

using namespace vpump;

namespace {
template <int D>
Structure<D> random_fiber(bool closed) {
  Structure<D> s;
  const int n = 17;
  Points<D> pts(D, n);
  for (int k = 0; k < n; ++k) {
    const double a = 2 * 3.14159265358979 * k / n;
    pts(0, k) = std::cos(a);
    pts(1, k) = 0.6 * std::sin(a);
    if constexpr (D == 3) pts(2, k) = 0.1 * std::sin(3 * a);
  }
  s.add_fiber("ring", pts, 0.37, 120.0, 900.0, closed);
  // Perturb away from the rest state; vary the per-point measure and tether.
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> uni(-0.05, 0.05);
  for (int k = 0; k < n; ++k) {
    for (int d = 0; d < D; ++d) s.position(d, k) += uni(rng);
    s.measure(k) = 0.3 + 0.01 * k;
    s.tether(k) = 500.0 + 10.0 * k;
    s.target(0, k) += 0.02 * k;
  }
  return s;
}

template <int D>
void check_gradient(bool closed, bool tether) {
  Structure<D> s = random_fiber<D>(closed);
  Points<D> F = Points<D>::Zero(D, s.size());
  tether ? add_tether_force(s, F) : add_stretch_force(s, F);
  auto energy = [&] { return tether ? tether_energy(s) : stretch_energy(s); };
  const double eps = 1e-6;
  double worst = 0.0, scale = 0.0;
  for (int k = 0; k < s.size(); ++k)
    for (int d = 0; d < D; ++d) {
      const double x0 = s.position(d, k);
      s.position(d, k) = x0 + eps;
      const double ep = energy();
      s.position(d, k) = x0 - eps;
      const double em = energy();
      s.position(d, k) = x0;
      const double grad = (ep - em) / (2 * eps);
      worst = std::max(worst, std::abs(F(d, k) * s.measure(k) + grad));
      scale = std::max(scale, std::abs(grad));
    }
  EXPECT_GT(scale, 1.0);  // the perturbed state is far from rest
  EXPECT_LT(worst, 1e-6 * scale);
}
}  // namespace

TEST(Forces, TetherIsMinusGradientOfItsEnergy) {
  check_gradient<2>(false, true);
  check_gradient<3>(true, true);
}

TEST(Forces, StretchIsMinusGradientOfItsEnergy) {
  check_gradient<2>(false, false);
  check_gradient<2>(true, false);
  check_gradient<3>(true, false);
}

TEST(Forces, StretchConservesMomentumAndVanishesAtRest) {
  Structure<2> s = random_fiber<2>(true);
  Points<2> F = Points<2>::Zero(2, s.size());
  add_stretch_force(s, F);
  Eigen::Vector2d total = Eigen::Vector2d::Zero();
  for (int k = 0; k < s.size(); ++k) total += F.col(k) * s.measure(k);
  EXPECT_LT(total.norm(), 1e-10);
  // A fiber built from any configuration is at rest there: no stretch, no tether force.
  Structure<2> r;
  r.add_fiber("r", s.position, 0.2, 120.0, 900.0, true);
  Points<2> G;
  compute_forces(r, G);
  EXPECT_LT(G.cwiseAbs().maxCoeff(), 1e-10);
}
