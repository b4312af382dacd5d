#pragma once
// The two coupled IB methods, on any Structure<D> and one drive. The fluid is
// the only difference between them; the structure side is shared.
//
//  LbmCoupling<L> (docs/model.md, the LBM coupling), one step:
//    interpolate_velocity(); move_markers(); stencils; compute_forces();
//    spread_forces_and_mark_moment_nodes(); lbm_step();
//  SpectralCoupling<D> (Peskin 2002, §8, formally second order), one step:
//    interpolate_velocity(u^n, X^n); move_markers(dt/2);        // X^{n+1/2}
//    compute_forces(t + dt/2); spread_forces();                   // f^{n+1/2}
//    fluid.half_step(f);  interpolate_velocity(u^{n+1/2}, X^{n+1/2});
//    fluid.full_step(f);  move the markers by dt from X^n;        // X^{n+1}
//  Its IB meets the MAC fluid staggered (Peskin's: each velocity component
//  spread and interpolated at its own face positions) or, as a diagnostic of
//  the LBM-spectral difference, collocated as the LBM's (every component at the
//  nodes, moved to and from the faces by the fluid's half-cell shift).
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <vector>
#include <functional>

#include "core/comm.hpp"
#include "core/grid.hpp"
#include "core/slabs.hpp"
#include "geometry/structure.hpp"
#include "ib/forces.hpp"
#include "ib/interaction.hpp"
#include "lbm/fluid.hpp"
#include "lbm/units.hpp"
#include "spectral/fluid.hpp"

namespace vpump {

/// Moves the tether targets to their positions at time t (the pump).
template <int D>
using TargetUpdate = std::function<void(double t, Points<D>& target)>;

namespace detail {

/// What both couplings do on the structure side: the markers, their forces
/// at the drive's targets, the velocity interpolated to them, the step count
/// and the wall time the IB part of the steps takes.
template <int D>
class StructureSide {
 public:
  [[nodiscard]] long steps_done() const { return steps_; }
  [[nodiscard]] double ib_seconds() const { return ib_seconds_; }

 protected:
  StructureSide(Structure<D>& structure, TargetUpdate<D> drive) : s_(structure), drive_(std::move(drive)) {}

  /// The targets at time t (the pump), then the markers' forces into force_
  /// (with `needed`, one byte per marker, at least those marked).
  void compute_forces(double t, const std::uint8_t* needed = nullptr) {
    if (drive_) drive_(t, s_.target);
    forces_.compute(s_, force_, needed);
  }
  /// Runs part() and adds its wall time to the IB time.
  template <class Part>
  void timed(Part&& part) {
    const auto t0 = std::chrono::steady_clock::now();
    part();
    ib_seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  /// A restart's step count and IB time.
  void restored_counts(long steps, double ib_seconds) {
    steps_ = steps;
    ib_seconds_ = ib_seconds;
  }

  Structure<D>& s_;
  StructureForces<D> forces_{s_};
  TargetUpdate<D> drive_;
  Points<D> velocity_, force_;
  long steps_ = 0;
  double ib_seconds_ = 0.0;
};

}  // namespace detail

template <class L>
class LbmCoupling : public detail::StructureSide<L::D> {
  using Side = detail::StructureSide<L::D>;
  using Side::force_;
  using Side::s_;
  using Side::steps_;
  using Side::velocity_;

 public:
  static constexpr int D = L::D;
  /// On one process (slabs null) or on one rank's slab of the lattice
  /// (core/slabs.hpp): the structure is whole on every rank, which computes
  /// its forces itself; each rank interpolates the markers it owns, shares
  /// their velocities in marker order, and spreads onto its own nodes only.
  LbmCoupling(Structure<D>& structure, const Grid<D>& grid, const lbm::UnitConverter& units,
              lbm::CollisionParams collision, const DeltaKernel& kernel, TargetUpdate<D> drive,
              const Slabs<D>* slabs = nullptr)
      : Side(structure, std::move(drive)), units_(units), kernel_(kernel), fluid_(make_fluid(grid, slabs, [&] {
          collision.tau = units.tau();
          return collision;
        }())),
        diagnostic_nodes_(fluid_.grid().storage_size(), 0) {
    update_stencils();
  }

  /// One step. With full_moments = false the fluid makes rho and u only
  /// where the next step's IB and diagnostic_nodes() read them (the rest when
  /// first asked for): for the steps after which no one reads the whole fields.
  void step(bool full_moments = true) {
    this->timed([&] {
      interpolate_velocity();
      move_markers();
      // The new positions' weights serve this step's spreading and the next
      // step's interpolation; the forces need the positions only.
      update_stencils();
      // On a slab only the markers it spreads need their forces.
      this->compute_forces(time() + units_.dt(), stencils_.relevant_mask());
      spread_forces_and_mark_moment_nodes();
    });
    lbm_step(full_moments);
    ++steps_;
  }

  [[nodiscard]] double time() const { return steps_ * units_.dt(); }
  [[nodiscard]] const lbm::Fluid<L>& fluid() const { return fluid_; }
  [[nodiscard]] const lbm::UnitConverter& units() const { return units_; }
  /// Nodes (one byte per storage node, set to 1) whose moments every step
  /// must make besides the stencils': the ones a diagnostic reads each step
  /// through velocity_where_needed() and density_where_needed().
  std::vector<std::uint8_t>& diagnostic_nodes() { return diagnostic_nodes_; }
  /// The fluid's state arrays (checkpoints); the structure is the caller's.
  StateArrays state() { return fluid_.state(); }
  /// After the state arrays and the structure were read back: the step count
  /// and the IB time reached, and the stencils of the restored positions.
  void restored(long steps, double ib_seconds) {
    fluid_.state_restored();
    this->restored_counts(steps, ib_seconds);
    update_stencils();
  }
  /// The fluid's own: restored state arrays to take in (state_restored) on a slab.
  lbm::Fluid<L>& fluid_to_restore() { return fluid_; }
  /// The diagnostics' nodes marked on the whole grid (one byte per global
  /// storage node), as diagnostic_nodes() on this rank's slab.
  void set_diagnostic_nodes(const std::vector<std::uint8_t>& global_mask) {
    const Slabs<D>* sl = fluid_.slabs();
    if (!sl) {
      diagnostic_nodes_ = global_mask;
      return;
    }
    const std::size_t n = sl->unit_size();
    std::fill(diagnostic_nodes_.begin(), diagnostic_nodes_.end(), 0);
    for (int u = 0; u < sl->owned(); ++u)
      std::copy_n(global_mask.begin() + static_cast<std::ptrdiff_t>((sl->first() + u) * n), n,
                  diagnostic_nodes_.begin() + static_cast<std::ptrdiff_t>((sl->local_first() + u) * n));
  }

 private:
  static lbm::Fluid<L> make_fluid(const Grid<D>& grid, const Slabs<D>* slabs, lbm::CollisionParams collision) {
    if (slabs) return lbm::Fluid<L>(*slabs, collision);
    return lbm::Fluid<L>(grid, collision);
  }
  void update_stencils() {
    if (const Slabs<D>* sl = fluid_.slabs()) stencils_.update(kernel_, *sl, s_.position);
    else stencils_.update(kernel_, fluid_.grid(), s_.position);
  }
  void interpolate_velocity() {
    // The post-streaming Guo velocity (m + F/2)/rho of the last step.
    const Slabs<D>* sl = fluid_.slabs();
    if (!sl) {
      interpolate(stencils_, fluid_.velocity_where_needed(), velocity_);
      return;
    }
    // Each rank its own markers, then every rank all of them, in marker order.
    fluid_.share_velocity_ghosts();
    const int ranks = sl->ranks(), markers = static_cast<int>(s_.size());
    owned_.resize(ranks);
    for (auto& list : owned_) list.clear();
    for (int k = 0; k < markers; ++k) owned_[stencils_.owner(k)].push_back(k);
    const std::vector<int>& mine = owned_[sl->rank()];
    send_.resize(D * mine.size());
    interpolate_markers(stencils_, fluid_.velocity_where_needed(), mine, send_.data());
    std::vector<int> counts(ranks);
    for (int r = 0; r < ranks; ++r) counts[r] = D * static_cast<int>(owned_[r].size());
    received_.resize(D * static_cast<std::size_t>(markers));
    comm::allgatherv(send_.data(), counts, received_.data());
    velocity_.resize(D, markers);
    std::size_t at = 0;
    for (int r = 0; r < ranks; ++r)
      for (int k : owned_[r])
        for (int d = 0; d < D; ++d) velocity_(d, k) = received_[at++];
  }
  /// U in physical units, and X += dt U: one pass, on all threads for a
  /// large structure (the same products and sums as the two Eigen lines
  /// `U *= scale; X += dt * U` make, value by value).
  void move_markers() {
    const double scale = units_.velocity_to_physical(1.0), dt = units_.dt();
    double* const u = velocity_.data();
    double* const x = s_.position.data();
    const long n = static_cast<long>(velocity_.size());
#pragma omp parallel for schedule(static) if (static_cast<std::size_t>(s_.size()) >= kParallelMarkers)
    for (long i = 0; i < n; ++i) {
      u[i] = u[i] * scale;
      x[i] = x[i] + dt * u[i];
    }
  }
  /// The forces spread onto the fluid's force field, and in the same pass the
  /// nodes whose moments this step must make when it does not make them
  /// everywhere: the diagnostics' and the stencils' (which this spreading
  /// writes and the next step's interpolation reads).
  void spread_forces_and_mark_moment_nodes() {
    auto& f = fluid_.force();  // zero: cleared on the last step's stencils, never set elsewhere
    const double scale = units_.force_density_to_lattice(1.0);
    double* const fk = force_.data();
    const long n = static_cast<long>(force_.size());
#pragma omp parallel for schedule(static) if (static_cast<std::size_t>(s_.size()) >= kParallelMarkers)
    for (long i = 0; i < n; ++i) fk[i] = fk[i] * scale;
    moment_nodes_ = diagnostic_nodes_;
    spread_and_mark(stencils_, force_, s_.measure, f, moment_nodes_.data());
    if (const Slabs<D>* sl = fluid_.slabs()) clear_ghost_force(*sl, f);
  }
  /// What the spreading put into a slab's ghost units (at the nodes it
  /// marked): parts of the neighbours' sums, which they make whole
  /// themselves. Zeroed, so that the force is zero wherever no step reads it.
  void clear_ghost_force(const Slabs<D>& sl, VectorField<D>& f) const {
    const std::size_t n = sl.unit_size(), ghost = sl.ghost() * n;
    for (const std::size_t from : {std::size_t{0}, sl.local_end() * n})
      for (std::size_t i = from; i < from + ghost; ++i)
        if (moment_nodes_[i])
          for (int d = 0; d < D; ++d) f.component(d)[i] = 0.0;
  }
  // The moments everywhere, or only where the next step's interpolation and
  // the diagnostics read them; the force, nonzero on the stencils only, is
  // cleared there. The fluid makes the rest when asked.
  void lbm_step(bool full_moments) {
    constexpr auto clear = lbm::Fluid<L>::ForceAfter::clear;
    if (full_moments) fluid_.step(clear);
    else fluid_.step(clear, moment_nodes_);
  }

  lbm::UnitConverter units_;
  DeltaKernel kernel_;
  lbm::Fluid<L> fluid_;
  Stencils<D> stencils_;
  std::vector<std::uint8_t> diagnostic_nodes_;  // the diagnostics' nodes (diagnostic_nodes())
  std::vector<std::uint8_t> moment_nodes_;      // the nodes whose moments this step makes: those and the stencils'
  std::vector<std::vector<int>> owned_;         // on a slab: each rank's markers, in marker order
  std::vector<double> send_, received_;         // on a slab: the velocities of this rank's markers, and all
};

template <int D>
class SpectralCoupling : public detail::StructureSide<D> {
  using Side = detail::StructureSide<D>;
  using Side::force_;
  using Side::s_;
  using Side::steps_;
  using Side::velocity_;

 public:
  SpectralCoupling(Structure<D>& structure, const Grid<D>& grid, double rho, double nu, double dt,
                   const DeltaKernel& kernel, TargetUpdate<D> drive, bool collocated = false)
      : Side(structure, std::move(drive)), kernel_(kernel), fluid_(grid, rho, nu, dt), force_field_(grid),
        collocated_(collocated) {
    if (collocated_) at_nodes_ = VectorField<D>(grid);
    update_stencils();
  }

  void step() {
    const double dt = fluid_.dt();
    this->timed([&] {
      interpolate_velocity(fluid_.velocity());
      keep_and_move(0.5 * dt);
      update_stencils();
      this->compute_forces(time() + 0.5 * dt);
      spread_forces();
    });
    const VectorField<D>& u_half = fluid_.half_step(force_field_);
    this->timed([&] { interpolate_velocity(u_half); });
    fluid_.full_step(force_field_);
    this->timed([&] {
      move_from_start(dt);
      update_stencils();
    });
    ++steps_;
  }

  [[nodiscard]] double time() const { return steps_ * fluid_.dt(); }
  spectral::Fluid<D>& fluid() { return fluid_; }
  [[nodiscard]] const spectral::Fluid<D>& fluid() const { return fluid_; }
  StateArrays state() { return fluid_.state(); }
  /// As LbmCoupling::restored.
  void restored(long steps, double ib_seconds) {
    this->restored_counts(steps, ib_seconds);
    fluid_.state_restored();
    update_stencils();
  }
  [[nodiscard]] bool collocated() const { return collocated_; }

 private:
  void update_stencils() {
    if (collocated_) node_stencils_.update(kernel_, fluid_.grid(), s_.position);
    else stencils_.update(kernel_, fluid_.grid(), s_.position);
  }
  void interpolate_velocity(const VectorField<D>& u) {
    if (!collocated_) {
      interpolate(stencils_, u, velocity_);
      return;
    }
    fluid_.shift_half_cell(u, at_nodes_, false);
    interpolate(node_stencils_, at_nodes_, velocity_);
  }
  /// start_ = X, then X += dt U, in one pass on all threads for a large
  /// structure (value by value as the Eigen lines `start_ = X; X += dt * U`).
  void keep_and_move(double dt) {
    start_.resize(D, s_.size());
    const double* const u = velocity_.data();
    double* const x = s_.position.data();
    double* const x0 = start_.data();
    const long n = static_cast<long>(velocity_.size());
#pragma omp parallel for schedule(static) if (static_cast<std::size_t>(s_.size()) >= kParallelMarkers)
    for (long i = 0; i < n; ++i) {
      x0[i] = x[i];
      x[i] = x[i] + dt * u[i];
    }
  }
  /// X = start_ + dt U (as `X = start_ + dt * U`), on all threads for a large structure.
  void move_from_start(double dt) {
    const double* const u = velocity_.data();
    const double* const x0 = start_.data();
    double* const x = s_.position.data();
    const long n = static_cast<long>(velocity_.size());
#pragma omp parallel for schedule(static) if (static_cast<std::size_t>(s_.size()) >= kParallelMarkers)
    for (long i = 0; i < n; ++i) x[i] = x0[i] + dt * u[i];
  }
  void spread_forces() {
    VectorField<D>& target = collocated_ ? at_nodes_ : force_field_;
    // Cleared on all threads (the whole allocation, pads included).
    double* const f = target.component(0);
    const long n = static_cast<long>(target.size_in_doubles());
#pragma omp parallel for schedule(static) if (n >= 65536)
    for (long i = 0; i < n; ++i) f[i] = 0.0;
    if (!collocated_) {
      spread(stencils_, force_, s_.measure, force_field_);
      return;
    }
    spread(node_stencils_, force_, s_.measure, at_nodes_);
    fluid_.shift_half_cell(at_nodes_, force_field_, true);
  }

  DeltaKernel kernel_;
  spectral::Fluid<D> fluid_;
  VectorField<D> force_field_;
  MacStencils<D> stencils_;
  Points<D> start_;
  bool collocated_;
  Stencils<D> node_stencils_;  // collocated: the markers' node stencils
  VectorField<D> at_nodes_;    // collocated: the force, then the velocity, at the nodes (scratch)
};

}  // namespace vpump
