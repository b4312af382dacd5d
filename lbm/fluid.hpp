#pragma once
// The lattice-Boltzmann fluid on a periodic grid, in lattice units.
//
// Populations are stored structure-of-arrays, Q arrays of the grid's storage
// size. One step is collide_stream() (collide at each node with the Guo force,
// push to the neighbours) followed by update_macroscopic(), which computes
// rho and the Guo velocity u = (sum f c + F/2) / rho from the post-streaming
// populations: the velocity the IB interpolates next (spec/model.md §5).
#include <array>
#include <string>
#include <vector>

#include "core/grid.hpp"
#include "core/state.hpp"
#include "lbm/collision.hpp"
#include "lbm/lattice.hpp"

namespace vpump::lbm {

enum class CollisionKind { bgk, trt, regularized };
CollisionKind collision_from_name(const std::string& name, const std::string& key = "lbm.collision");
std::string collision_name(CollisionKind kind);

struct CollisionParams {
  CollisionKind kind = CollisionKind::regularized;
  double tau = 1.0;
  double trt_magic = 3.0 / 16.0;
};

/// Whether the kernels were compiled with fused multiply-adds (VPUMP_NATIVE on
/// an FMA CPU): then the fast and the plain kernel agree to rounding, not bitwise.
bool compiled_with_fma();

template <class L>
class Fluid {
 public:
  static_assert(Lattice<L>);
  static constexpr int D = L::D;
  static constexpr int Q = L::Q;

  Fluid(const Grid<D>& grid, CollisionParams collision);

  /// Populations at equilibrium with density rho and velocity u (lattice units);
  /// the force field is zeroed and the macroscopic fields set.
  void initialize(const ScalarField<D>& rho, const VectorField<D>& u);
  void initialize_at_rest();

  /// Body force density in lattice units; the caller resets and fills it before each step.
  VectorField<D>& force() { return force_; }
  [[nodiscard]] const VectorField<D>& force() const { return force_; }

  /// The fast kernel (lbm/node.hpp): compile-time lattice sums, kLanes nodes per operation.
  void collide_stream();
  /// The plain kernel, one node at a time through collision.hpp: the test oracle.
  /// Both give the same bits, up to the sign of zeros.
  void collide_stream_reference();
  void update_macroscopic();
  void step() {
    collide_stream();
    update_macroscopic();
  }

  [[nodiscard]] const ScalarField<D>& density() const { return rho_; }
  [[nodiscard]] const VectorField<D>& velocity() const { return u_; }
  [[nodiscard]] const Grid<D>& grid() const { return grid_; }
  [[nodiscard]] const CollisionParams& collision() const { return collision_; }
  /// sum of rho over the nodes (lattice units), summed in a fixed order.
  [[nodiscard]] double total_mass() const;
  /// max |u| over the nodes (lattice units).
  [[nodiscard]] double max_speed() const;
  /// What the next step reads: the populations, and the density and Guo
  /// velocity of the last step (the IB interpolates that velocity first).
  /// The force field is refilled before every step and is not state.
  StateArrays state() {
    return {{"populations", f_.data(), f_.size()},
            {"density", rho_.component(0), rho_.size_in_doubles()},
            {"velocity", u_.component(0), u_.size_in_doubles()}};
  }

 private:
  template <class C>
  void collide_stream_with(const C& collision);
  template <class C>
  void collide_stream_reference_with(const C& collision);
  /// The Q population arrays of f_ (the kernels' source) and f_next_ (their destination).
  void population_pointers(std::array<const double*, Q>& src, std::array<double*, Q>& dst);
  /// Storage index of x = 0 in the destination row of each population, for source row (j, k).
  [[nodiscard]] std::array<std::size_t, Q> destination_rows(int j, int k) const;

  Grid<D> grid_;
  CollisionParams collision_;
  // Q populations in one allocation each, population q at q * stride_.
  std::size_t stride_ = 0;
  std::vector<double> f_, f_next_;
  VectorField<D> force_;
  ScalarField<D> rho_;
  VectorField<D> u_;
};

extern template class Fluid<D2Q9>;
extern template class Fluid<D3Q19>;

}  // namespace vpump::lbm
