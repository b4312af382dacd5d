#pragma once
// Delta kernels delta_h(x) = prod_d phi(x_d / h) / h (spec/model.md §1).
// Each kernel is a small functor with its support, selected by name.
#include <array>
#include <cmath>
#include <string>
#include <vector>

namespace vpump {

enum class KernelKind { cosine4, peskin4, roma3, linear2 };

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
      // The four cosines are cos(theta - a pi/2): one sincos gives all of them.
      const double theta = 1.5707963267948966 * (s - first);
      const double c = std::cos(theta), sn = std::sin(theta);
      w[0] = 0.25 * (1.0 + c);
      w[1] = 0.25 * (1.0 + sn);
      w[2] = 0.25 * (1.0 - c);
      w[3] = 0.25 * (1.0 - sn);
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
