// Kernel properties (docs/model.md, the IB interaction): partition of unity, zero first moment,
// and the sum of squares where the kernel guarantees one.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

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

namespace {
/// Coordinates at and within a few ulps, 1e-12 and 1e-6 of integers and
/// half-integers, where the first node changes or the weights meet, around
/// zero and in a large box; and random ones.
std::vector<double> probe_coordinates() {
  std::vector<double> s;
  for (double base : {-3.0, -1.0, 0.0, 1.0, 2.0, 7.0, 40.0, 511.0}) {
    for (double c : {base, base + 0.5}) {
      s.push_back(c);
      double up = c, down = c;
      for (int u = 0; u < 3; ++u) {
        up = std::nextafter(up, 1e9);
        down = std::nextafter(down, -1e9);
        s.push_back(up);
        s.push_back(down);
      }
      for (double e : {1e-12, 1e-6}) {
        s.push_back(c + e);
        s.push_back(c - e);
      }
    }
  }
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> uni(-5.0, 300.0);
  for (int i = 0; i < 2000; ++i) s.push_back(uni(rng));
  return s;
}
}  // namespace

// Each kernel's fast weights (the cosine kernel's by the Taylor series, for
// one coordinate and for a block) are its formula phi to 1e-15, with the
// first node floor(s - support / 2) + 1; the block's are the single
// coordinate's, bit for bit, for full blocks and a last one that is not.
TEST_P(KernelTest, FastWeightsAreTheFormula) {
  const DeltaKernel k = make_kernel(GetParam());
  const std::vector<double> s = probe_coordinates();
  WeightBlock block;
  double worst = 0.0;
  for (std::size_t i0 = 0; i0 < s.size(); i0 += WeightBlock::capacity) {
    const int count = static_cast<int>(std::min<std::size_t>(WeightBlock::capacity, s.size() - i0));
    for (int i = 0; i < count; ++i) block.s[i] = s[i0 + i];
    k.weights(block, count);
    for (int i = 0; i < count; ++i) {
      const double x = s[i0 + i];
      int first = 0;
      double w[max_kernel_support];
      k.weights(x, first, w);
      ASSERT_EQ(first, static_cast<int>(std::floor(x - 0.5 * k.support)) + 1) << GetParam() << " s=" << x;
      ASSERT_EQ(block.first[i], first) << GetParam() << " s=" << x;
      for (int a = 0; a < k.support; ++a) {
        ASSERT_EQ(block.w[a][i], w[a]) << GetParam() << " s=" << x << " a=" << a;
        EXPECT_NEAR(w[a], k.phi(x - (first + a)), 1e-15) << GetParam() << " s=" << x << " a=" << a;
        worst = std::max(worst, std::abs(w[a] - k.phi(x - (first + a))));
      }
    }
  }
  EXPECT_LE(worst, 1e-15) << GetParam();
}
