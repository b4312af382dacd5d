#pragma once
// SIMD blocks of doubles as GCC vector types, shared by the LBM's node code
// (lbm/node.hpp) and the spectral fluid's row loops: several nodes of a row
// per vector operation, with the same arithmetic per lane as one double.
namespace vpump::simd {

/// W doubles processed per vector operation (W nodes at once). Spelled out
/// per width: GCC drops a vector_size attribute that depends on an alias
/// template's parameter, and the "vector" would silently be one double.
template <int W>
struct VecOf;
template <>
struct VecOf<4> {
  using type = double __attribute__((vector_size(4 * sizeof(double))));
};
template <>
struct VecOf<8> {
  using type = double __attribute__((vector_size(8 * sizeof(double))));
};
template <int W>
using VecW = typename VecOf<W>::type;
static_assert(sizeof(VecW<4>) == 4 * sizeof(double) && sizeof(VecW<8>) == 8 * sizeof(double));
/// The same W lanes in float: single-precision storage of populations.
template <int W>
struct FloatVecOf;
template <>
struct FloatVecOf<4> {
  using type = float __attribute__((vector_size(4 * sizeof(float))));
};
template <>
struct FloatVecOf<8> {
  using type = float __attribute__((vector_size(8 * sizeof(float))));
};
template <int W>
using FloatVecW = typename FloatVecOf<W>::type;
static_assert(sizeof(FloatVecW<4>) == 4 * sizeof(float) && sizeof(FloatVecW<8>) == 8 * sizeof(float));

/// Lanes of T: 1 for double, W for VecW<W>.
template <class T>
inline constexpr int kLanes = static_cast<int>(sizeof(T) / sizeof(double));

/// The lanes of a block of a periodic row shifted by one node across its
/// edge (the LBM's wrap blocks, lbm/sweep_rows.hpp walk_row; the spectral rows),
/// from two whole-vector loads: the row's last value then the first block's
/// first W - 1 ([last[W-1], first[0], ..., first[W-2]], x - 1 at the row's
/// start), and the last block's last W - 1 then the row's first value
/// ([last[1], ..., last[W-1], first[0]], x + 1 at its end).
/// (The masks spelled out per width, as VecOf's types are.)
using Mask4 = long long __attribute__((vector_size(4 * sizeof(long long))));
using Mask8 = long long __attribute__((vector_size(8 * sizeof(long long))));
template <class T>
inline __attribute__((always_inline)) T rotate_in_last(const T& first, const T& last) {
  if constexpr (kLanes<T> == 4) return __builtin_shuffle(first, last, Mask4{7, 0, 1, 2});
  else return __builtin_shuffle(first, last, Mask8{15, 0, 1, 2, 3, 4, 5, 6});
}
template <class T>
inline __attribute__((always_inline)) T rotate_in_first(const T& last, const T& first) {
  if constexpr (kLanes<T> == 4) return __builtin_shuffle(last, first, Mask4{1, 2, 3, 4});
  else return __builtin_shuffle(last, first, Mask8{1, 2, 3, 4, 5, 6, 7, 8});
}

/// A block of kLanes<V> doubles from p (any alignment), and its store.
template <class V>
inline __attribute__((always_inline)) V load(const double* p) {
  V v;
  __builtin_memcpy(&v, p, sizeof(V));
  return v;
}
template <class V>
inline __attribute__((always_inline)) void store(double* p, const V& v) {
  __builtin_memcpy(p, &v, sizeof(V));
}

/// Lanes l = 0 .. W-1 of a periodic row of nx doubles (nx a multiple of W)
/// at x = wrap(i + l + sx), for the block at i (a multiple of W) and a shift
/// sx of -1, 0 or +1: one load, or at the row's ends two rotated into one.
template <class V>
inline __attribute__((always_inline)) V periodic_block(const double* row, int i, int sx, int nx) {
  constexpr int W = kLanes<V>;
  if (sx < 0 && i == 0) return rotate_in_last(load<V>(row), load<V>(row + nx - W));
  if (sx > 0 && i == nx - W) return rotate_in_first(load<V>(row + nx - W), load<V>(row));
  return load<V>(row + i + sx);
}

}  // namespace vpump::simd
