// The four 1D kernels (docs/model.md, the IB interaction) and their choice by name.
#include "ib/kernels.hpp"

#include <numbers>

#include "core/error.hpp"

namespace vpump {

namespace {
/// sin and cos of phi for |phi| <= pi/4, by their Taylor series to phi^17 and
/// phi^16 (truncation below 5e-17, so within an ulp or two of libm's).
inline void sincos_octant(double phi, double& s, double& c) {
  const double z = phi * phi;
  s = phi * (1.0 + z * (-1.0 / 6 + z * (1.0 / 120 + z * (-1.0 / 5040 + z * (1.0 / 362880 + z * (-1.0 / 39916800 +
      z * (1.0 / 6227020800.0 + z * (-1.0 / 1307674368000.0 + z * (1.0 / 355687428096000.0)))))))));
  c = 1.0 + z * (-0.5 + z * (1.0 / 24 + z * (-1.0 / 720 + z * (1.0 / 40320 + z * (-1.0 / 3628800 +
      z * (1.0 / 479001600 + z * (-1.0 / 87178291200.0 + z * (1.0 / 20922789888000.0))))))));
}

/// The cosine kernel's four weights (1 + cos(theta - a pi / 2)) / 4 at
/// r = s - first in [1, 2), theta = pi r / 2: from cos theta and sin theta,
/// taken through phi = theta - 3 pi / 4, in [-pi/4, pi/4).
inline void cosine4_at(double r, double& w0, double& w1, double& w2, double& w3) {
  double sp = 0.0, cp = 0.0;
  sincos_octant(1.5707963267948966 * (r - 1.5), sp, cp);
  constexpr double half_sqrt2 = 0.70710678118654752440;
  const double c = -half_sqrt2 * (cp + sp);  // cos theta
  const double sn = half_sqrt2 * (cp - sp);  // sin theta
  w0 = 0.25 * (1.0 + c);
  w1 = 0.25 * (1.0 + sn);
  w2 = 0.25 * (1.0 - c);
  w3 = 0.25 * (1.0 - sn);
}
}  // namespace

double Cosine4::phi(double r) {
  const double a = std::abs(r);
  return a < 2.0 ? 0.25 * (1.0 + std::cos(0.5 * std::numbers::pi * a)) : 0.0;
}

void Cosine4::weights(double s, int& first, double* w) {
  first = static_cast<int>(std::floor(s - 0.5 * support)) + 1;
  cosine4_at(s - first, w[0], w[1], w[2], w[3]);
}

void Cosine4::block_weights(WeightBlock& b, int count) {
#pragma omp simd
  for (int i = 0; i < count; ++i) {
    // floor(s - 2) + 1 as weights() makes it, the floor by truncation and a
    // correction below zero: GCC does not vectorise std::floor under -ftrapping-math.
    const double v = b.s[i] - 0.5 * support;
    const int t = static_cast<int>(v);
    b.first[i] = t - (static_cast<double>(t) > v) + 1;
  }
#pragma omp simd
  for (int i = 0; i < count; ++i) cosine4_at(b.s[i] - b.first[i], b.w[0][i], b.w[1][i], b.w[2][i], b.w[3][i]);
}

double Peskin4::phi(double r) {
  const double a = std::abs(r);
  if (a < 1.0) return 0.125 * (3.0 - 2.0 * a + std::sqrt(1.0 + 4.0 * a - 4.0 * a * a));
  if (a < 2.0) return 0.125 * (5.0 - 2.0 * a - std::sqrt(-7.0 + 12.0 * a - 4.0 * a * a));
  return 0.0;
}

double Roma3::phi(double r) {
  const double a = std::abs(r);
  if (a <= 0.5) return (1.0 + std::sqrt(1.0 - 3.0 * a * a)) / 3.0;
  if (a <= 1.5) return (5.0 - 3.0 * a - std::sqrt(1.0 - 3.0 * (1.0 - a) * (1.0 - a))) / 6.0;
  return 0.0;
}

double Linear2::phi(double r) {
  const double a = std::abs(r);
  return a < 1.0 ? 1.0 - a : 0.0;
}

std::string DeltaKernel::name() const { return kernel_names()[static_cast<int>(kind)]; }

const std::vector<std::string>& kernel_names() {
  static const std::vector<std::string> names{"cosine4", "peskin4", "roma3", "linear2"};
  return names;
}

DeltaKernel make_kernel(KernelKind kind) {
  switch (kind) {
    case KernelKind::cosine4: return DeltaKernel::of<Cosine4>(kind);
    case KernelKind::peskin4: return DeltaKernel::of<Peskin4>(kind);
    case KernelKind::roma3: return DeltaKernel::of<Roma3>(kind);
    case KernelKind::linear2: return DeltaKernel::of<Linear2>(kind);
  }
  return DeltaKernel::of<Cosine4>(kind);
}

DeltaKernel make_kernel(const std::string& name, const std::string& key) {
  const auto& names = kernel_names();
  for (std::size_t k = 0; k < names.size(); ++k)
    if (names[k] == name) return make_kernel(static_cast<KernelKind>(k));
  std::string accepted;
  for (const auto& n : names) accepted += (accepted.empty() ? "" : ", ") + n;
  throw InputError(key + " = '" + name + "' is unknown; accepted: " + accepted);
}

}  // namespace vpump
