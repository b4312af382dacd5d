#pragma once
// Delta kernels delta_h(x) = prod_d phi(x_d / h) / h (spec/model.md §1).
// Each kernel is a small functor with its support, selected by name.
#include <array>
#include <cmath>
#include <string>
#include <vector>

namespace vpump {

enum class KernelKind { cosine4, peskin4, roma3, linear2 };

/// sin and cos of phi for |phi| <= pi/4, by their Taylor series to phi^17 and
/// phi^16 (truncation below 5e-17, so within an ulp or two of libm's). Plain
/// arithmetic, so a loop over many markers vectorises, which a libm call does not.
inline void sincos_octant(double phi, double& s, double& c) {
  const double z = phi * phi;
  s = phi * (1.0 + z * (-1.0 / 6 + z * (1.0 / 120 + z * (-1.0 / 5040 + z * (1.0 / 362880 + z * (-1.0 / 39916800 +
      z * (1.0 / 6227020800.0 + z * (-1.0 / 1307674368000.0 + z * (1.0 / 355687428096000.0)))))))));
  c = 1.0 + z * (-0.5 + z * (1.0 / 24 + z * (-1.0 / 720 + z * (1.0 / 40320 + z * (-1.0 / 3628800 +
      z * (1.0 / 479001600 + z * (-1.0 / 87178291200.0 + z * (1.0 / 20922789888000.0))))))));
}

/// The cosine kernel's weights are (1 + cos(pi (r - a) / 2)) / 4 for a = 0..3,
/// at r = s - first in [1, 2). The four cosines are cos(theta - a pi/2),
/// theta = pi r / 2, so one sine and cosine give all of them: cos theta and
/// sin theta, taken through phi = theta - 3 pi / 4, in [-pi/4, pi/4).
inline void cosine4_cos_sin(double r, double& c, double& sn) {
  double sp = 0.0, cp = 0.0;
  sincos_octant(1.5707963267948966 * (r - 1.5), sp, cp);
  constexpr double half_sqrt2 = 0.70710678118654752440;
  c = -half_sqrt2 * (cp + sp);  // cos theta
  sn = half_sqrt2 * (cp - sp);  // sin theta
}
/// The four weights at r = s - first in [1, 2).
inline void cosine4_weights(double r, double* w) {
  double c = 0.0, sn = 0.0;
  cosine4_cos_sin(r, c, sn);
  w[0] = 0.25 * (1.0 + c);
  w[1] = 0.25 * (1.0 + sn);
  w[2] = 0.25 * (1.0 - c);
  w[3] = 0.25 * (1.0 - sn);
}

struct DeltaKernel {
  KernelKind kind = KernelKind::cosine4;
  /// phi(r), r in meshwidths.
  double (*phi)(double) = nullptr;
  /// Number of grid points with nonzero weight in each direction.
  int support = 4;

  [[nodiscard]] std::string name() const;
  /// The grid points a marker at s (in meshwidths) touches in one direction:
  /// first index and the `support` weights phi(s - i).
  void weights(double s, int& first, double* w) const {
    first = static_cast<int>(std::floor(s - 0.5 * support)) + 1;
    if (kind == KernelKind::cosine4) {
      cosine4_weights(s - first, w);
      return;
    }
    for (int a = 0; a < support; ++a) w[a] = phi(s - (first + a));
  }
};

/// The kernel of that name, or InputError naming `key` and the accepted names.
DeltaKernel make_kernel(const std::string& name, const std::string& key = "ib.kernel");
DeltaKernel make_kernel(KernelKind kind);
const std::vector<std::string>& kernel_names();

inline constexpr int max_kernel_support = 4;

double phi_cosine4(double r);
double phi_peskin4(double r);
double phi_roma3(double r);
double phi_linear2(double r);

}  // namespace vpump
