#pragma once
// Lattice stencils as constexpr tables with exact-fraction weights.
// Each carries D, Q, c, w, opp and cs2; tests check the moments.
#include <array>
#include <concepts>

namespace vpump::lbm {

struct D2Q9 {
  static constexpr int D = 2;
  static constexpr int Q = 9;
  static constexpr double cs2 = 1.0 / 3.0;
  // Rest, 4 axes, 4 diagonals; c[q][2] is 0 (kept 3 wide so 2D and 3D share code).
  static constexpr std::array<std::array<int, 3>, Q> c{{
      {0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {-1, 0, 0}, {0, -1, 0}, {1, 1, 0}, {-1, 1, 0}, {-1, -1, 0}, {1, -1, 0}}};
  static constexpr std::array<double, Q> w{4.0 / 9.0,  1.0 / 9.0,  1.0 / 9.0,  1.0 / 9.0, 1.0 / 9.0,
                                           1.0 / 36.0, 1.0 / 36.0, 1.0 / 36.0, 1.0 / 36.0};
  static constexpr std::array<int, Q> opp{0, 3, 4, 1, 2, 7, 8, 5, 6};
};

struct D3Q19 {
  static constexpr int D = 3;
  static constexpr int Q = 19;
  static constexpr double cs2 = 1.0 / 3.0;
  static constexpr std::array<std::array<int, 3>, Q> c{{{0, 0, 0},
                                                        {1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1},
                                                        {1, 1, 0}, {-1, -1, 0}, {1, -1, 0}, {-1, 1, 0},
                                                        {1, 0, 1}, {-1, 0, -1}, {1, 0, -1}, {-1, 0, 1},
                                                        {0, 1, 1}, {0, -1, -1}, {0, 1, -1}, {0, -1, 1}}};
  static constexpr std::array<double, Q> w{1.0 / 3.0,
                                           1.0 / 18.0, 1.0 / 18.0, 1.0 / 18.0, 1.0 / 18.0, 1.0 / 18.0, 1.0 / 18.0,
                                           1.0 / 36.0, 1.0 / 36.0, 1.0 / 36.0, 1.0 / 36.0, 1.0 / 36.0, 1.0 / 36.0,
                                           1.0 / 36.0, 1.0 / 36.0, 1.0 / 36.0, 1.0 / 36.0, 1.0 / 36.0, 1.0 / 36.0};
  static constexpr std::array<int, Q> opp{0, 2, 1, 4, 3, 6, 5, 8, 7, 10, 9, 12, 11, 14, 13, 16, 15, 18, 17};
};

/// The velocities as doubles, so kernels multiply without int conversions.
template <class L>
inline constexpr auto cr = [] {
  std::array<std::array<double, 3>, L::Q> out{};
  for (int q = 0; q < L::Q; ++q)
    for (int a = 0; a < 3; ++a) out[q][a] = L::c[q][a];
  return out;
}();

template <class L>
concept Lattice = requires {
  { L::D } -> std::convertible_to<int>;
  { L::Q } -> std::convertible_to<int>;
  L::c;
  L::w;
  L::opp;
  { L::cs2 } -> std::convertible_to<double>;
};

}  // namespace vpump::lbm
