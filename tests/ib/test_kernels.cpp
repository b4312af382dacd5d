// Kernel properties (spec/model.md §1): partition of unity, zero first moment,
// and the sum of squares where the kernel guarantees one.
#include <gtest/gtest.h>

#include "ib/kernels.hpp"

using namespace vpump;

namespace {
struct Moments {
  double sum = 0, first = 0, squares = 0;
};
Moments moments(const DeltaKernel& k, double s) {
  Moments m;
  int first = 0;
  double w[max_kernel_support];
  k.weights(s, first, w);
  for (int a = 0; a < k.support; ++a) {
    EXPECT_NEAR(w[a], k.phi(s - (first + a)), 1e-15) << k.name() << ": fast weights differ from phi";
    m.sum += w[a];
    m.first += (s - (first + a)) * w[a];
    m.squares += w[a] * w[a];
  }
  // No weight is missed outside the stencil.
  for (int i = first - 3; i < first + k.support + 3; ++i)
    if (i < first || i >= first + k.support) EXPECT_EQ(k.phi(s - i), 0.0) << k.name() << " s=" << s << " i=" << i;
  return m;
}
}  // namespace

class KernelTest : public ::testing::TestWithParam<std::string> {};

TEST_P(KernelTest, PartitionOfUnityAndFirstMoment) {
  const DeltaKernel k = make_kernel(GetParam());
  for (double s = 10.0; s < 11.0; s += 0.0625 / 3) {
    const Moments m = moments(k, s);
    EXPECT_NEAR(m.sum, 1.0, 1e-14) << GetParam() << " s=" << s;
    if (k.kind != KernelKind::cosine4) EXPECT_NEAR(m.first, 0.0, 1e-14) << GetParam() << " s=" << s;
    if (k.kind == KernelKind::peskin4) EXPECT_NEAR(m.squares, 3.0 / 8.0, 1e-14);
    if (k.kind == KernelKind::roma3) EXPECT_NEAR(m.squares, 1.0 / 2.0, 1e-14);
  }
}

INSTANTIATE_TEST_SUITE_P(AllKernels, KernelTest, ::testing::Values("cosine4", "peskin4", "roma3", "linear2"));

TEST(Kernel, CosineFirstMomentVanishesOnlyBySymmetry) {
  // The cosine kernel is even, so its first moment is zero at nodes and midpoints
  // and small in between; it is not exactly zero in general (Peskin 2002, §6).
  const DeltaKernel k = make_kernel("cosine4");
  EXPECT_NEAR(moments(k, 5.0).first, 0.0, 1e-15);
  EXPECT_NEAR(moments(k, 5.5).first, 0.0, 1e-15);
  const double off = moments(k, 5.25).first;
  EXPECT_GT(std::abs(off), 1e-6);
  EXPECT_LT(std::abs(off), 3e-2);  // 0.0206 at a quarter meshwidth
}

TEST(Kernel, UnknownNameIsAnInputError) {
  EXPECT_THROW(make_kernel("gauss"), std::exception);
  EXPECT_EQ(make_kernel("roma3").support, 3);
  EXPECT_EQ(make_kernel("linear2").support, 2);
}
