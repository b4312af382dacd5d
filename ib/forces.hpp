#pragma once
// Structure forces per unit Lagrangian measure (spec/model.md §1):
//   F = c_t (Z - X) - dE/dX,   E = 1/2 c_s Int (|X_s| - 1)^2 ds + 1/2 c_b Int |X_ss - X0_ss|^2 ds.
// The bending force is -c_b X_ssss (restoring), the sign model.md §1 fixes.
// Discretely, each link carries E_l = 1/2 c_s L0 (|dX| / L0 - 1)^2 and the
// force on point k is -(1 / dA_k) dE/dX_k, so F_k dA_k sums to the exact
// gradient of the discrete energy (tested against finite differences).
#include "geometry/structure.hpp"

namespace vpump {

/// F += c_t (Z - X).
template <int D>
void add_tether_force(const Structure<D>& s, Points<D>& F);
/// F += -(1/dA) dE_stretch/dX, with tension T = c_s (|dX|/L0 - 1) along each link.
/// Two passes: every link's contributions at once (vectorised: its square
/// root and divisions were the loop's cost), then added to the points in link
/// order. The same operations as the reference, rounding for rounding.
template <int D>
void add_stretch_force(const Structure<D>& s, Points<D>& F);
/// F += -(1/dA) dE_bend/dX, E_bend = sum_bends 1/2 (c_b/ds^3) |D2 X - D2 X0|^2.
/// Two passes like add_stretch_force; the same bits as the reference.
template <int D>
void add_bend_force(const Structure<D>& s, Points<D>& F);
/// The plain loops, one link (bend) at a time: the test oracles of the two above.
template <int D>
void add_stretch_force_reference(const Structure<D>& s, Points<D>& F);
template <int D>
void add_bend_force_reference(const Structure<D>& s, Points<D>& F);
/// F = tether + stretch + bend, resized to the structure.
template <int D>
void compute_forces(const Structure<D>& s, Points<D>& F);

/// sum_k 1/2 c_t |Z_k - X_k|^2 dA_k
template <int D>
double tether_energy(const Structure<D>& s);
/// sum_links 1/2 c_s L0 (|dX| / L0 - 1)^2
template <int D>
double stretch_energy(const Structure<D>& s);
/// sum_bends 1/2 (c_b/ds^3) |X_i - 2 X_j + X_k - rest|^2
template <int D>
double bend_energy(const Structure<D>& s);

}  // namespace vpump
