#pragma once
// Structure forces per unit Lagrangian measure (spec/model.md §1):
//   F = c_t (Z - X) - dE/dX,   E = 1/2 c_s Int (|X_s| - 1)^2 ds + 1/2 c_b Int |X_ss - X0_ss|^2 ds.
// The bending force is -c_b X_ssss (restoring), the sign model.md §1 fixes.
// Discretely, each link carries E_l = 1/2 c_s L0 (|dX| / L0 - 1)^2 and the
// force on point k is -(1 / dA_k) dE/dX_k, so F_k dA_k sums to the exact
// gradient of the discrete energy (tested against finite differences).
#include <vector>

#include "geometry/structure.hpp"

namespace vpump {

/// F += c_t (Z - X).
template <int D>
void add_tether_force(const Structure<D>& s, Points<D>& F);
/// F += -(1/dA) dE_stretch/dX, with tension T = c_s (|dX|/L0 - 1) along each link.
template <int D>
void add_stretch_force(const Structure<D>& s, Points<D>& F);
/// F += -(1/dA) dE_bend/dX, E_bend = sum_bends 1/2 (c_b/ds^3) |D2 X - D2 X0|^2.
template <int D>
void add_bend_force(const Structure<D>& s, Points<D>& F);
/// F = tether + stretch + bend, resized to the structure. The plain loops,
/// one link (bend) at a time: the oracle of StructureForces.
template <int D>
void compute_forces(const Structure<D>& s, Points<D>& F);

/// compute_forces' F, bit for bit, made for the steps: in parallel (for
/// structures of at least kParallelMarkers points), with the square roots
/// and divisions (the plain loops' cost) one link (bend) per SIMD lane.
/// Each thread owns a contiguous range of points and makes their forces
/// alone: the tether force, then the links that touch its points in link
/// order, then the bends in bend order, as the plain loops add them, so that
/// every point's sum rounds as before. A link or bend whose points two
/// threads own is computed by both, the same way. The links and bends that
/// touch each thread's points are listed once per thread count: the
/// structure's links and bends must not change after construction (checked
/// by their counts).
template <int D>
class StructureForces {
 public:
  explicit StructureForces(const Structure<D>& s);
  void compute(const Structure<D>& s, Points<D>& F);

 private:
  /// Links (bends) [begin, end).
  struct Run {
    std::size_t begin = 0, end = 0;
  };
  /// A thread's share: its points [p0, p1) and runs of links and bends that
  /// hold, in order, every one touching them (and a few that do not, where
  /// that joins two runs).
  struct Share {
    int p0 = 0, p1 = 0;
    std::vector<Run> links, bends;
  };
  const std::vector<Share>& shares(const Structure<D>& s, int threads);
  int points_ = 0;
  std::size_t links_ = 0, bends_ = 0;
  std::vector<std::vector<Share>> shares_;  // [threads]: one share per thread, made on first use
};

extern template class StructureForces<2>;
extern template class StructureForces<3>;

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
