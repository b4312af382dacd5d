// The field allocator (core/grid.hpp): small buffers on a 64-byte line,
// large ones on a 2 MiB page boundary with whole pages, values as asked, and
// a field built on each behaves alike.
#include <gtest/gtest.h>

#include <cstdint>
#include <numeric>

#include "core/grid.hpp"

using namespace vpump;

namespace {
bool aligned_to(const void* p, std::size_t a) { return reinterpret_cast<std::uintptr_t>(p) % a == 0; }
}  // namespace

TEST(FieldMemory, SmallBuffersStartOnALineAndLargeOnesOnAHugePage) {
  HostSpace::buffer<double> small(1000, 2.5);
  EXPECT_TRUE(aligned_to(small.data(), kFieldAlignment));
  EXPECT_EQ(std::accumulate(small.begin(), small.end(), 0.0), 2500.0);
  // Just under and over the threshold, and a size of no whole pages.
  for (const std::size_t bytes : {kHugePage - 8, kHugePage, 3 * kHugePage + 808}) {
    const std::size_t n = bytes / sizeof(double);
    HostSpace::buffer<double> v(n, 1.0);
    EXPECT_TRUE(aligned_to(v.data(), bytes < kHugePage ? kFieldAlignment : kHugePage)) << bytes;
    v.back() = 3.0;  // the last element is writable
    EXPECT_EQ(std::accumulate(v.begin(), v.end(), 0.0), static_cast<double>(n) + 2.0) << bytes;
    v.resize(2 * n, 4.0);  // a reallocation across the threshold keeps the values
    EXPECT_EQ(v[n - 1], 3.0);
    EXPECT_EQ(v[2 * n - 1], 4.0);
  }
}

TEST(FieldMemory, ALargeFieldIsAFieldLikeASmallOne) {
  Grid<3> g;
  g.cells = {64, 64, 64};  // 2 MiB per component
  VectorField<3> f(g, 0.5);
  EXPECT_TRUE(aligned_to(f.component(0), kHugePage));
  for (int c = 0; c < 3; ++c) {
    EXPECT_TRUE(aligned_to(f.component(c), kFieldAlignment)) << c;
    EXPECT_EQ(f.component(c)[g.index(63, 63, 63)], 0.5) << c;
  }
  f.component(2)[g.index(1, 2, 3)] = -1.0;
  EXPECT_EQ(f.component(2)[g.index(1, 2, 3)], -1.0);
  EXPECT_EQ(f.component(1)[g.index(1, 2, 3)], 0.5);  // the components do not overlap
}
