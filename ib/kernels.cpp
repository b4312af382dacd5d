// The four 1D kernels (spec/model.md §1).
#include "ib/kernels.hpp"

#include <numbers>

#include "core/error.hpp"

namespace vpump {

double phi_cosine4(double r) {
  // Jung & Peskin's cosine kernel: (1 + cos(pi r / 2)) / 4 on |r| <= 2.
  const double a = std::abs(r);
  return a < 2.0 ? 0.25 * (1.0 + std::cos(0.5 * std::numbers::pi * a)) : 0.0;
}

double phi_peskin4(double r) {
  // Peskin (2002), Eq. 6.27: the standard 4-point kernel.
  const double a = std::abs(r);
  if (a < 1.0) return 0.125 * (3.0 - 2.0 * a + std::sqrt(1.0 + 4.0 * a - 4.0 * a * a));
  if (a < 2.0) return 0.125 * (5.0 - 2.0 * a - std::sqrt(-7.0 + 12.0 * a - 4.0 * a * a));
  return 0.0;
}

double phi_roma3(double r) {
  // Roma, Peskin & Berger (1999): the 3-point kernel.
  const double a = std::abs(r);
  if (a <= 0.5) return (1.0 + std::sqrt(1.0 - 3.0 * a * a)) / 3.0;
  if (a <= 1.5) return (5.0 - 3.0 * a - std::sqrt(1.0 - 3.0 * (1.0 - a) * (1.0 - a))) / 6.0;
  return 0.0;
}

double phi_linear2(double r) {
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
    case KernelKind::cosine4: return {kind, &phi_cosine4, 4};
    case KernelKind::peskin4: return {kind, &phi_peskin4, 4};
    case KernelKind::roma3: return {kind, &phi_roma3, 3};
    case KernelKind::linear2: return {kind, &phi_linear2, 2};
  }
  return {kind, &phi_cosine4, 4};
}

DeltaKernel make_kernel(const std::string& name, const std::string& key) {
  const auto& names = kernel_names();
  for (std::size_t k = 0; k < names.size(); ++k)
    if (names[k] == name) return make_kernel(static_cast<KernelKind>(k));
  throw InputError(key + " = '" + name + "' is unknown; accepted: cosine4, peskin4, roma3, linear2");
}

}  // namespace vpump
