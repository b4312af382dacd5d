#pragma once
// The two coupled IB methods, on any Structure<D> and one drive. The fluid is
// the only difference between them; the structure code is shared.
//
//  LbmCoupling<L> (spec/model.md §5), one step:
//    interpolate_velocity(); move_markers(); compute_forces(); spread_forces(); lbm_step();
//  SpectralCoupling<D> (Peskin 2002, §8, formally second order), one step:
//    interpolate_velocity(u^n, X^n); move_markers(dt/2);        // X^{n+1/2}
//    compute_forces(t + dt/2); spread_forces();                   // f^{n+1/2}
//    fluid.half_step(f);  interpolate_velocity(u^{n+1/2}, X^{n+1/2});
//    fluid.full_step(f);  move the markers by dt from X^n;        // X^{n+1}
#include <chrono>
#include <functional>

#include <omp.h>

#include "core/grid.hpp"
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
using Clock = std::chrono::steady_clock;
inline double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

/// Runs a() and b(), which must not touch the same data, side by side on two
/// threads if `parallel`, else one after the other. For the structures whose
/// IB loops are serial (below kParallelMarkers markers): with a second thread
/// the new positions' stencils and the forces at them are made at once.
/// a() runs on the calling thread, so that what it writes (the stencils, read
/// by the spreading and interpolation that follow there) stays in its cache.
/// Nothing depends on the choice but the time.
template <class A, class B>
void concurrently(bool parallel, A&& a, B&& b) {
  if (!parallel) {
    a();
    b();
    return;
  }
#pragma omp parallel num_threads(2)
  {
    if (omp_get_thread_num() == 0) a();
    else b();
  }
}

/// Whether a step's IB makes the stencils and the forces side by side
/// (concurrently): chosen by timing both ways in turns, since which is faster
/// depends on the machine, and on a shared one it changes during a run (on
/// the project's 2-core VM, tank2d's step was 17% faster with the overlap in
/// one hour and 8% slower in the next: the hand-off of the positions and
/// forces between the cores costs more or less). The results are the same
/// either way; only the time differs.
class OverlapTuner {
 public:
  /// Each tuning round times blocks of `block` steps, the two ways alternately,
  /// `blocks` blocks each; a round starts every `period` steps.
  static constexpr long block = 32, blocks = 4, period = 16384;

  /// Sets whether the overlap is possible at all (a second thread, a
  /// structure below kParallelMarkers).
  void enable(bool possible) { possible_ = possible; }
  /// The way to run this step.
  [[nodiscard]] bool overlap() const {
    if (!possible_) return false;
    const long in_round = step_ % period;
    if (in_round < 2 * block * blocks) return (in_round / block) % 2 == 1;  // tuning: alternate
    return choice_;
  }
  /// Records the IB time of the step just run the way overlap() said.
  void record(double seconds) {
    if (possible_) {
      const long in_round = step_ % period;
      if (in_round < 2 * block * blocks) {
        total_[(in_round / block) % 2] += seconds;
        if (in_round == 2 * block * blocks - 1) {
          choice_ = total_[1] < total_[0];
          total_[0] = total_[1] = 0.0;
        }
      }
    }
    ++step_;
  }

 private:
  bool possible_ = false, choice_ = false;
  long step_ = 0;
  double total_[2] = {0.0, 0.0};
};

template <int D>
bool overlap_possible(const Structure<D>& s) {
  return omp_get_max_threads() > 1 && static_cast<std::size_t>(s.size()) < kParallelMarkers;
}
}  // namespace detail

template <class L>
class LbmCoupling {
 public:
  static constexpr int D = L::D;
  LbmCoupling(Structure<D>& structure, const Grid<D>& grid, const lbm::UnitConverter& units,
              lbm::CollisionParams collision, const DeltaKernel& kernel, TargetUpdate<D> drive)
      : s_(structure), units_(units), kernel_(kernel), drive_(std::move(drive)), fluid_(grid, [&] {
          collision.tau = units.tau();
          return collision;
        }()),
        always_needed_(grid.storage_size(), 0) {
    stencils_.update(kernel_, grid, s_.position);
  }

  /// One step. With full_moments = false the fluid makes rho and u only
  /// where the next step's IB and always_needed() read them (the rest when
  /// first asked for): for the steps after which no one reads the whole fields.
  void step(bool full_moments = true) {
    const auto t0 = detail::Clock::now();
    interpolate_velocity();
    move_markers();
    // The new positions' weights serve this step's spreading and the next
    // step's interpolation; the forces need the positions only.
    tuner_.enable(detail::overlap_possible(s_));
    detail::concurrently(
        tuner_.overlap(), [&] { stencils_.update(kernel_, fluid_.grid(), s_.position); }, [&] { compute_forces(); });
    spread_forces();
    const double ib = detail::since(t0);
    tuner_.record(ib);
    ib_seconds_ += ib;
    lbm_step(full_moments);
    ++steps_;
  }

  [[nodiscard]] double time() const { return steps_ * units_.dt(); }
  [[nodiscard]] long steps_done() const { return steps_; }
  [[nodiscard]] double ib_seconds() const { return ib_seconds_; }
  [[nodiscard]] const lbm::Fluid<L>& fluid() const { return fluid_; }
  [[nodiscard]] const lbm::UnitConverter& units() const { return units_; }
  /// Nodes (one byte per storage node, set to 1) whose moments every step
  /// must make besides the stencils': the ones a diagnostic reads each step
  /// through velocity_where_needed() and density_where_needed().
  std::vector<std::uint8_t>& always_needed() { return always_needed_; }
  /// The fluid's state arrays (checkpoints); the structure is the caller's.
  StateArrays state() { return fluid_.state(); }
  /// After the state arrays and the structure were read back: the step count
  /// and the IB time reached, and the stencils of the restored positions.
  void restored(long steps, double ib_seconds) {
    fluid_.state_restored();
    steps_ = steps;
    ib_seconds_ = ib_seconds;
    stencils_.update(kernel_, fluid_.grid(), s_.position);
  }

 private:
  void interpolate_velocity() {
    // The post-streaming Guo velocity (m + F/2)/rho of the last step.
    interpolate(stencils_, fluid_.velocity_where_needed(), velocity_);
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
  void compute_forces() {
    if (drive_) drive_(time() + units_.dt(), s_.target);
    forces_.compute(s_, force_);
  }
  void spread_forces() {
    auto& f = fluid_.force();  // zero: cleared on the last step's stencils, never set elsewhere
    const double scale = units_.force_density_to_lattice(1.0);
    double* const fk = force_.data();
    const long n = static_cast<long>(force_.size());
#pragma omp parallel for schedule(static) if (static_cast<std::size_t>(s_.size()) >= kParallelMarkers)
    for (long i = 0; i < n; ++i) fk[i] = fk[i] * scale;
    // The moments the next step makes: the always-needed ones and those at
    // the stencils' nodes, which this spreading writes and the next step's
    // interpolation reads.
    needed_ = always_needed_;
    mark_stencil_nodes(stencils_, needed_.data());
    spread(stencils_, force_, s_.measure, f);
  }
  // The moments everywhere, or only where the next step's interpolation and
  // the diagnostics read them; the force, nonzero on the stencils only, is
  // cleared there. The fluid makes the rest when asked.
  void lbm_step(bool full_moments) {
    constexpr auto clear = lbm::Fluid<L>::ForceAfter::clear;
    if (full_moments) fluid_.step(clear);
    else fluid_.step(clear, needed_);
  }

  Structure<D>& s_;
  StructureForces<D> forces_{s_};
  lbm::UnitConverter units_;
  DeltaKernel kernel_;
  TargetUpdate<D> drive_;
  lbm::Fluid<L> fluid_;
  Stencils<D> stencils_;
  std::vector<std::uint8_t> always_needed_, needed_;
  Points<D> velocity_, force_;
  detail::OverlapTuner tuner_;
  long steps_ = 0;
  double ib_seconds_ = 0.0;
};

template <int D>
class SpectralCoupling {
 public:
  SpectralCoupling(Structure<D>& structure, const Grid<D>& grid, double rho, double nu, double dt,
                   const DeltaKernel& kernel, TargetUpdate<D> drive)
      : s_(structure), kernel_(kernel), drive_(std::move(drive)), fluid_(grid, rho, nu, dt), force_field_(grid) {
    stencils_.update(kernel_, grid, s_.position);
  }

  void step() {
    const double dt = fluid_.dt();
    const auto t0 = detail::Clock::now();
    interpolate_velocity(fluid_.velocity());
    keep_and_move(0.5 * dt);
    const double t_half = time() + 0.5 * dt;
    tuner_.enable(detail::overlap_possible(s_));
    detail::concurrently(
        tuner_.overlap(), [&] { stencils_.update(kernel_, fluid_.grid(), s_.position); },
        [&] { compute_forces(t_half); });
    spread_forces();
    const double ib = detail::since(t0);
    tuner_.record(ib);
    ib_seconds_ += ib;
    const VectorField<D>& u_half = fluid_.half_step(force_field_);
    const auto t1 = detail::Clock::now();
    interpolate_velocity(u_half);
    ib_seconds_ += detail::since(t1);
    fluid_.full_step(force_field_);
    const auto t2 = detail::Clock::now();
    move_from_start(dt);
    stencils_.update(kernel_, fluid_.grid(), s_.position);
    ib_seconds_ += detail::since(t2);
    ++steps_;
  }

  [[nodiscard]] double time() const { return steps_ * fluid_.dt(); }
  [[nodiscard]] long steps_done() const { return steps_; }
  [[nodiscard]] double ib_seconds() const { return ib_seconds_; }
  spectral::Fluid<D>& fluid() { return fluid_; }
  [[nodiscard]] const spectral::Fluid<D>& fluid() const { return fluid_; }
  StateArrays state() { return fluid_.state(); }
  /// As LbmCoupling::restored.
  void restored(long steps, double ib_seconds) {
    steps_ = steps;
    ib_seconds_ = ib_seconds;
    fluid_.state_restored();
    stencils_.update(kernel_, fluid_.grid(), s_.position);
  }

 private:
  void interpolate_velocity(const VectorField<D>& u) { interpolate(stencils_, u, velocity_); }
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
  void compute_forces(double t) {
    if (drive_) drive_(t, s_.target);
    forces_.compute(s_, force_);
  }
  void spread_forces() {
    // Cleared on all threads (the whole allocation, pads included: 6 MB for loop3d).
    double* const f = force_field_.component(0);
    const long n = static_cast<long>(force_field_.size_in_doubles());
#pragma omp parallel for schedule(static) if (n >= 65536)
    for (long i = 0; i < n; ++i) f[i] = 0.0;
    spread(stencils_, force_, s_.measure, force_field_);
  }

  Structure<D>& s_;
  StructureForces<D> forces_{s_};
  DeltaKernel kernel_;
  TargetUpdate<D> drive_;
  spectral::Fluid<D> fluid_;
  VectorField<D> force_field_;
  MacStencils<D> stencils_;
  Points<D> velocity_, force_, start_;
  detail::OverlapTuner tuner_;
  long steps_ = 0;
  double ib_seconds_ = 0.0;
};

}  // namespace vpump
