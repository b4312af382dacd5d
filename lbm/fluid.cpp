// Lattice-Boltzmann fluid: the in-place AA kernel, the plain two-grid push
// kernel it is tested against, and the macroscopic sweep. Each memory
// location is written by exactly one node, so the OpenMP loops give the same
// bits whatever the thread count.
#include "lbm/fluid.hpp"

#include <omp.h>

#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <type_traits>

#include "core/error.hpp"
#include "lbm/node.hpp"

namespace vpump::lbm {

CollisionKind collision_from_name(const std::string& name, const std::string& key) {
  if (name == "bgk") return CollisionKind::bgk;
  if (name == "trt") return CollisionKind::trt;
  if (name == "regularized") return CollisionKind::regularized;
  throw InputError(key + " = '" + name + "' is unknown; accepted: bgk, trt, regularized");
}

std::string collision_name(CollisionKind kind) {
  switch (kind) {
    case CollisionKind::bgk: return "bgk";
    case CollisionKind::trt: return "trt";
    case CollisionKind::regularized: return "regularized";
  }
  return "?";
}

Precision precision_from_name(const std::string& name, const std::string& key) {
  if (name == "double") return Precision::double_;
  if (name == "single") return Precision::single;
  throw InputError(key + " = '" + name + "' is unknown; accepted: double, single");
}

std::string precision_name(Precision precision) { return precision == Precision::single ? "single" : "double"; }

bool compiled_with_fma() {
#ifdef __FMA__
  return true;
#else
  return false;
#endif
}

template <class L>
Fluid<L>::Fluid(const Grid<D>& grid, CollisionParams collision)
    : grid_(grid),
      collision_(collision),
      stride_(padded_stride(grid.storage_size())),
      force_(grid),
      rho_(grid, 1.0),
      u_(grid) {
  if (collision_.precision == Precision::single) f32_.assign(Q * stride_, 0.0f);
  else f_.assign(Q * stride_, 0.0);
  initialize_at_rest();
}

template <class L>
template <class Body>
void Fluid<L>::with_storage(Body&& body) {
  if (collision_.precision == Precision::single) body.template operator()<float>();
  else body.template operator()<double>();
}

template <class L>
template <class S>
S* Fluid<L>::populations() {
  if constexpr (std::is_same_v<S, float>) return f32_.data();
  else return f_.data();
}

template <class L>
template <class S>
const S* Fluid<L>::populations() const {
  if constexpr (std::is_same_v<S, float>) return f32_.data();
  else return f_.data();
}

namespace {
/// Population q of a block (T = double or a vector) stored as S at p: f_q
/// itself (double storage), or f_q - w_q rounded to float (single storage,
/// widened back exactly: g + w_q in double has room for every bit of both).
template <class L, int q, class T, class S>
inline __attribute__((always_inline)) T load_population(const S* p) {
  T v = node::load_as<T>(p);
  if constexpr (std::is_same_v<S, float>) v += L::w[q];
  return v;
}
template <class L, int q, class T, class S>
inline __attribute__((always_inline)) void store_population(S* p, const T& v) {
  if constexpr (std::is_same_v<S, float>) node::store_as(p, T(v - L::w[q]));
  else node::store_as(p, v);
}
}  // namespace

template <class L>
void Fluid<L>::widen_into_double() {
  if (f_.size() != f32_.size()) f_.assign(f32_.size(), 0.0);  // the padding stays 0
  const std::size_t n = grid_.storage_size();
  for (int q = 0; q < Q; ++q) {
    const std::size_t o = q * stride_;
    for (std::size_t i = 0; i < n; ++i) f_[o + i] = static_cast<double>(f32_[o + i]) + L::w[q];
  }
}

template <class L>
void Fluid<L>::narrow_from_double() {
  const std::size_t n = grid_.storage_size();
  for (int q = 0; q < Q; ++q) {
    const std::size_t o = q * stride_;
    for (std::size_t i = 0; i < n; ++i) f32_[o + i] = static_cast<float>(f_[o + i] - L::w[q]);
  }
}

template <class L>
StateArrays Fluid<L>::state() {
  complete_macroscopic();
  normalize_layout();
  if (collision_.precision == Precision::single) widen_into_double();
  return {{"populations", f_.data(), f_.size()},
          {"density", rho_.component(0), rho_.size_in_doubles()},
          {"velocity", u_.component(0), u_.size_in_doubles()}};
}

template <class L>
void Fluid<L>::state_restored() {
  swapped_ = false;
  partial_ = false;
  if (collision_.precision == Precision::single) narrow_from_double();
}

template <class L>
void Fluid<L>::initialize_at_rest() {
  ScalarField<D> rho(grid_, 1.0);
  VectorField<D> u(grid_, 0.0);
  initialize(rho, u);
}

namespace {
template <int D>
struct Extent {
  int nx, ny, nz;
  explicit Extent(const Grid<D>& g) : nx(g.cells[0]), ny(g.cells[1]), nz(D == 3 ? g.cells[D - 1] : 1) {}
};

/// Whether walk_row takes a row of nx nodes in whole Wide-node blocks only
/// (the rows whose shifted populations load_rotated and aligned_odd_row read).
template <int Wide>
constexpr bool whole_block_row(int nx) {
  return nx % Wide == 0 && nx >= 2 * Wide;
}

/// Walks a row of nx nodes as the fast sweeps do, calling
/// body.operator()<T>(i) for the block of nodes that starts at i, with T =
/// double or a vector of doubles. Rows of whole Wide-node vectors (the
/// models' and the benchmarks' grids) go in Wide-node blocks only; they start
/// on a 64-byte line (core/grid.hpp), so every block is one line per array.
/// Their first and last blocks reach across the periodic edge where the
/// sweep reads or writes x +- 1: such callers read them with load_rotated
/// (the odd sweep's rows of whole blocks go through aligned_odd_row). Other
/// rows: node 0 alone (its neighbours wrap in x), blocks of Wide and then of
/// 4 interior nodes as vectors, the rest alone. Every node gets the same
/// arithmetic whichever block holds it.
template <int Wide, class Body>
inline __attribute__((always_inline)) void walk_row(int nx, Body&& body) {
  using Vec = node::VecW<Wide>;
  if (whole_block_row<Wide>(nx)) {
    for (int i = 0; i < nx; i += Wide) body.template operator()<Vec>(i);
    return;
  }
  body.template operator()<double>(0);
  int i = 1;
  if constexpr (Wide > 4)
    for (; i + Wide <= nx - 1; i += Wide) body.template operator()<Vec>(i);
  for (; i + 4 <= nx - 1; i += 4) body.template operator()<node::VecW<4>>(i);
  for (; i < nx; ++i) body.template operator()<double>(i);
}
}  // namespace

template <class L>
void Fluid<L>::initialize(const ScalarField<D>& rho, const VectorField<D>& u) {
  force_.fill(0.0);
  const Extent<D> e(grid_);
  for (int k = 0; k < e.nz; ++k)
    for (int j = 0; j < e.ny; ++j)
      for (int i = 0; i < e.nx; ++i) {
        const std::size_t idx = grid_.index(i, j, k);
        std::array<double, 3> v{};
        for (int d = 0; d < D; ++d) v[d] = u.component(d)[idx];
        std::array<double, Q> feq;
        equilibrium<L>(rho.component(0)[idx], v, feq);
        with_storage([&]<class S>() {
          S* f = populations<S>();
          node::unroll<Q>([&](auto q) { store_population<L, q>(f + q * stride_ + idx, feq[q]); });
        });
      }
  swapped_ = false;
  update_macroscopic();
}

template <class L>
void Fluid<L>::population_pointers(std::array<const double*, Q>& src, std::array<double*, Q>& dst) {
  for (int q = 0; q < Q; ++q) {
    src[q] = f_.data() + q * stride_;
    dst[q] = f_next_.data() + q * stride_;
  }
}

template <class L>
auto Fluid<L>::destination_rows(int j, int k) const -> std::array<std::size_t, Q> {
  std::array<std::size_t, Q> dest_row{};
  for (int q = 0; q < Q; ++q) {
    const int jj = grid_.wrap(j + L::c[q][1], 1);
    const int kk = D == 3 ? grid_.wrap(k + L::c[q][2], D - 1) : 0;
    dest_row[q] = grid_.index(0, jj, kk);
  }
  return dest_row;
}

template <class L>
template <class C>
void Fluid<L>::collide_stream_reference_with(const C& collision) {
  const Extent<D> e(grid_);
  const int rows = e.ny * e.nz;
  std::array<const double*, D> force{};
  for (int d = 0; d < D; ++d) force[d] = force_.component(d);
  std::array<const double*, Q> src{};
  std::array<double*, Q> dst{};
  population_pointers(src, dst);
#pragma omp parallel for schedule(static)
  for (int row = 0; row < rows; ++row) {
    const int j = row % e.ny, k = row / e.ny;
    // x is contiguous, so only the first and last node of a row wrap in x.
    const std::array<std::size_t, Q> dest_row = destination_rows(j, k);
    const std::size_t base = grid_.index(0, j, k);
    // One node: gather its populations, collide, push them to the neighbours.
    auto node = [&](int i, bool edge) __attribute__((always_inline)) {
      const std::size_t idx = base + i;
      std::array<double, Q> f;
      NodeMoments m;
      double rho = 0.0;
      std::array<double, 3> mom{};
      _Pragma("GCC unroll 19") for (int q = 0; q < Q; ++q) {
        f[q] = src[q][idx];
        rho += f[q];
        for (int d = 0; d < D; ++d) mom[d] += cr<L>[q][d] * f[q];
      }
      m.rho = rho;
      for (int d = 0; d < D; ++d) {
        m.F[d] = force[d][idx];
        m.u[d] = (mom[d] + 0.5 * m.F[d]) / rho;
      }
      collision.template apply<L>(f, m);
      _Pragma("GCC unroll 19") for (int q = 0; q < Q; ++q) {
        const int ii = edge ? grid_.wrap(i + L::c[q][0], 0) : i + L::c[q][0];
        dst[q][dest_row[q] + ii] = f[q];
      }
    };
    node(0, true);
    // The interior of the row: contiguous loads and stores, vectorised across nodes.
#pragma omp simd
    for (int i = 1; i < e.nx - 1; ++i) node(i, false);
    if (e.nx > 1) node(e.nx - 1, true);
  }
  std::swap(f_, f_next_);
}

template <class L>
void Fluid<L>::collide_stream_reference() {
  partial_ = false;  // as in collide_stream()
  normalize_layout();
  const bool single = collision_.precision == Precision::single;
  if (single) widen_into_double();
  if (f_next_.size() != f_.size()) f_next_.assign(f_.size(), 0.0);
  switch (collision_.kind) {
    case CollisionKind::bgk: collide_stream_reference_with(BGK{collision_.tau}); break;
    case CollisionKind::trt: collide_stream_reference_with(TRT{collision_.tau, collision_.trt_magic}); break;
    case CollisionKind::regularized: collide_stream_reference_with(Regularized{collision_.tau}); break;
  }
  if (single) narrow_from_double();
}

/// x index of the block at i shifted by dx: wrapped for one node (the row's
/// ends), plain for a vector block (interior; see load_rotated).
template <class T, int D>
inline __attribute__((always_inline)) int x_at(const Grid<D>& grid, int i, int dx) {
  if constexpr (std::is_same_v<T, double>) return grid.wrap(i + dx, 0);
  else return i + dx;
}

/// Population q of the vector block at i of a row of whole blocks, read dx
/// nodes along x in `row` (its x = 0): a shifted load as two aligned loads
/// rotated into one (core/simd.hpp), instead of one load across two lines.
/// before, after: the blocks next to i (across the periodic edge at the
/// row's ends).
template <class L, int q, class T, class S>
inline __attribute__((always_inline)) T load_rotated_from(const S* row, int i, int dx, int before, int after) {
  if (dx < 0) return node::rotate_in_last(load_population<L, q, T>(row + i), load_population<L, q, T>(row + before));
  if (dx > 0) return node::rotate_in_first(load_population<L, q, T>(row + i), load_population<L, q, T>(row + after));
  return load_population<L, q, T>(row + i);
}

/// The same for a block anywhere in the row.
template <class L, int q, class T, class S>
inline __attribute__((always_inline)) T load_rotated(const Grid<L::D>& grid, const S* row, int i, int dx) {
  constexpr int W = node::kLanes<T>;
  const int nx = grid.cells[0];
  return load_rotated_from<L, q, T>(row, i, dx, i == 0 ? nx - W : i - W, i == nx - W ? 0 : i + W);
}

/// The start of both sweeps for the block of nodes at i (T = double or a
/// vector): its post-streaming populations, read from in[q] shifted by dx(q)
/// in x, its force, and their moments.
template <class L, class T, bool rotated = false, bool first = false, bool last = false, class In, class Dx>
inline __attribute__((always_inline)) void load_block(const Grid<L::D>& grid, const In& in, Dx dx,
                                                      const std::array<double*, 3>& force, std::size_t base, int i,
                                                      std::array<T, L::Q>& fq, node::Moments<T>& m) {
  node::unroll<L::Q>([&](auto q) {
    // The odd sweep's blocks know whether they are the row's first or last.
    constexpr int W = node::kLanes<T>;
    if constexpr (rotated)
      fq[q] = load_rotated_from<L, q, T>(in[q], i, dx(q), first ? grid.cells[0] - W : i - W, last ? 0 : i + W);
    else fq[q] = load_population<L, q, T>(in[q] + x_at<T>(grid, i, dx(q)));
  });
  std::array<T, 3> F{};
  for (int d = 0; d < L::D; ++d) __builtin_memcpy(&F[d], force[d] + base + i, sizeof(T));
  node::moments<L>(fq, F, m);
}

// The AA pattern (Bailey et al. 2009): one population array, updated in place.
// An even step collides each node and writes its post-collision population q
// back to the node's own slot opp(q); an odd step gathers the populations that
// stream into x (slot opp(q) of x - c_q), collides, and writes population q to
// slot q of x + c_q, which leaves the natural layout again. Every memory
// location is read and written by one node only, so the sweep is in place,
// race-free and independent of the node order and thread count. The values
// are the push kernel's: the same populations enter the same node code.
//
// flatten: every lattice sum of lbm/node.hpp is inlined, so the compile-time
// zeros fold away (an out-of-line lambda per sum would keep them as calls).
template <class L>
template <bool odd, class S, class C>
inline __attribute__((always_inline)) void Fluid<L>::aa_row(const C& collision, int row) {
  const Extent<D> e(grid_);
  const int j = row % e.ny, k = row / e.ny;
  const std::size_t base = grid_.index(0, j, k);
  std::array<double*, 3> force{};
  for (int d = 0; d < D; ++d) force[d] = force_.component(d);
  S* f = populations<S>();
  // Storage index of x = 0 of the row each population is read from and written to.
  std::array<S*, Q> in{}, out{};
  if constexpr (odd) {
    const std::array<std::size_t, Q> dest_row = destination_rows(j, k);
    for (int q = 0; q < Q; ++q) {
      in[q] = f + L::opp[q] * stride_ + dest_row[L::opp[q]];
      out[q] = f + q * stride_ + dest_row[q];
    }
  } else {
    for (int q = 0; q < Q; ++q) {
      in[q] = f + q * stride_ + base;
      out[q] = f + L::opp[q] * stride_ + base;
    }
  }
  // x offset of the read and of the write of population q.
  constexpr auto dx_in = [](int q) { return odd ? -L::c[q][0] : 0; };
  constexpr auto dx_out = [](int q) { return odd ? L::c[q][0] : 0; };
  constexpr int W = node::kWideLanes<L>;
  if constexpr (odd) {
    if (whole_block_row<W>(e.nx)) {
      aligned_odd_row(collision, in, out, force, base);
      return;
    }
  }
  walk_row<W>(e.nx, [&]<class T>(int i) __attribute__((always_inline)) {
    std::array<T, Q> fq;
    node::Moments<T> m;
    load_block<L, T>(grid_, in, dx_in, force, base, i, fq, m);
    collision.template apply<L>(fq, m);
    node::unroll<Q>([&](auto q) { store_population<L, q>(out[q] + x_at<T>(grid_, i, dx_out(q)), fq[q]); });
  });
}

// The odd sweep of a row of whole blocks, with aligned stores. Node x writes
// population q to x + c_qx, so a block's populations with c_qx = +-1 land one
// node off the block, and each such store would straddle two lines. Here
// each is kept until the neighbouring block is done and the aligned block of
// destinations is stored from the two (rotated, core/simd.hpp): c_qx = +1
// fills [i, i + W) from the block before's last lane and this block's first
// W - 1, c_qx = -1 fills [i - W, i) from the block before's last W - 1 and this
// block's first lane. The row's ends take what is left: the one lane that
// wraps across the periodic edge alone, and the other W - 1 of the first (c =
// +1) or the last block (c = -1) together. Every destination is written once,
// after its owner node (the only one that reads it, in the AA pattern) has
// read it, so the values are walk_row's, bit for bit. The loads one node off
// go the same way (load_rotated): two aligned loads, the block's and its
// neighbour's, rotated into one; out of cache the neighbour's load also
// fetches the next line early (D3Q19 256x128x128 sweep 22% faster). The
// row's first and last blocks are made apart, so that the interior's loop has
// no tests (thirteenth session: with the node code's shorter critical path,
// D2Q9's odd sweep in cache 12-18% faster than with them). Stores across two
// lines instead of the rotated ones were tried (docs/performance.md): the
// next block's aligned loads then overlap them, and D2Q9's odd sweep in cache
// ran at half the speed.
template <class L>
template <class S, class C>
inline __attribute__((always_inline)) void Fluid<L>::aligned_odd_row(const C& collision, const std::array<S*, Q>& in,
                                                                     const std::array<S*, Q>& out,
                                                                     const std::array<double*, 3>& force,
                                                                     std::size_t base) {
  constexpr int W = node::kWideLanes<L>;
  using T = node::VecW<W>;
  const int nx = grid_.cells[0];
  constexpr auto dx_in = [](int q) { return -L::c[q][0]; };
  std::array<T, Q> prev{};
  auto store_lanes = [&]<int q>(S* p, const T& v, int from, int count) __attribute__((always_inline)) {
    S lanes[W];
    store_population<L, q>(lanes, v);
    for (int l = 0; l < count; ++l) p[l] = lanes[from + l];
  };
  auto block = [&]<bool first, bool last>(int i) __attribute__((always_inline)) {
    std::array<T, Q> fq;
    node::Moments<T> m;
    load_block<L, T, true, first, last>(grid_, in, dx_in, force, base, i, fq, m);
    collision.template apply<L>(fq, m);
    node::unroll<Q>([&](auto q) __attribute__((always_inline)) {
      constexpr int c = L::c[q][0];
      S* o = out[q];
      if constexpr (c == 0) {
        store_population<L, q>(o + i, fq[q]);
      } else if constexpr (c == 1) {
        if constexpr (first) store_lanes.template operator()<q>(o + 1, fq[q], 0, W - 1);
        else store_population<L, q>(o + i, node::rotate_in_last(fq[q], prev[q]));
        if constexpr (last) store_lanes.template operator()<q>(o, fq[q], W - 1, 1);
      } else {
        if constexpr (first) store_lanes.template operator()<q>(o + nx - 1, fq[q], 0, 1);
        else store_population<L, q>(o + i - W, node::rotate_in_first(prev[q], fq[q]));
        if constexpr (last) store_lanes.template operator()<q>(o + nx - W, fq[q], 1, W - 1);
      }
      if constexpr (c != 0 && !last) prev[q] = fq[q];
    });
  };
  if (nx == W) {
    block.template operator()<true, true>(0);
    return;
  }
  block.template operator()<true, false>(0);
  for (int i = W; i < nx - W; i += W) block.template operator()<false, false>(i);
  block.template operator()<false, true>(nx - W);
}

template <class L>
template <bool odd, class S, class C>
__attribute__((flatten)) void Fluid<L>::aa_step_with(const C& collision) {
  const Extent<D> e(grid_);
  const int rows = e.ny * e.nz;
#pragma omp parallel for schedule(static)
  for (int row = 0; row < rows; ++row) aa_row<odd, S>(collision, row);
  swapped_ = !odd;
}

// The sweep and the macroscopic sweep fused, with a lag: the moments of a
// row need the populations streamed into it, which its neighbour rows write
// (y +- 1, and z +- 1 in 3D). Each thread sweeps its own slab of units (rows
// of x in 2D, planes of (x, y) in 3D) in order, and computes the moments of
// unit u - 1 as soon as unit u is done, while units u - 2 .. u are still in
// cache. The first and the last unit of a slab also need a neighbour slab's
// unit; they wait for the barrier. Every value is a function of the finished
// sweep only, so the result is update_macroscopic()'s, bit for bit, whatever
// the thread count.
template <class L>
template <bool odd, bool clear_force, class S, class C>
__attribute__((flatten)) void Fluid<L>::fused_step_with(const C& collision, const std::uint8_t* needed) {
  const Extent<D> e(grid_);
  const int units = D == 2 ? e.ny : e.nz;
  const int rows_per_unit = D == 2 ? 1 : e.ny;
  // After an even sweep the layout is swapped, after an odd one natural.
  auto sweep = [&](int unit) __attribute__((always_inline)) {
    for (int r = 0; r < rows_per_unit; ++r) aa_row<odd, S>(collision, unit * rows_per_unit + r);
  };
  auto moments = [&](int unit) __attribute__((always_inline)) {
    for (int r = 0; r < rows_per_unit; ++r) macroscopic_row<!odd, clear_force, false, S>(unit * rows_per_unit + r, needed);
  };
  // Contiguous slabs per thread, sized by each thread's speed in the last
  // steps (core/balance.hpp): the values do not depend on the split.
  balance_.prepare(omp_get_max_threads());
#pragma omp parallel
  {
    const int threads = omp_get_num_threads(), t = omp_get_thread_num();
    const auto start = LoadBalance::Clock::now();
    const auto [first, last] = balance_.range(t, threads, units);
    const int lo = static_cast<int>(first), hi = static_cast<int>(last);
    for (int unit = lo; unit < hi; ++unit) {
      sweep(unit);
      if (unit - 1 > lo) moments(unit - 1);
    }
    balance_.record(t, threads, hi - lo, LoadBalance::seconds_since(start));
#pragma omp barrier
    if (hi > lo) moments(lo);
    if (hi - 1 > lo) moments(hi - 1);
  }
  balance_.update();
  swapped_ = !odd;
}

template <class L>
template <class S, class C>
void Fluid<L>::step_with(const C& collision, ForceAfter after, const std::uint8_t* needed) {
  const bool clear = after == ForceAfter::clear;
  if (swapped_)
    clear ? fused_step_with<true, true, S>(collision, needed) : fused_step_with<true, false, S>(collision, needed);
  else clear ? fused_step_with<false, true, S>(collision, needed) : fused_step_with<false, false, S>(collision, needed);
}

template <class L>
void Fluid<L>::step_where(ForceAfter after, const std::uint8_t* needed) {
  with_storage([&]<class S>() {
    switch (collision_.kind) {
      case CollisionKind::bgk: step_with<S>(node::BGK{collision_.tau}, after, needed); break;
      case CollisionKind::trt: step_with<S>(node::TRT{collision_.tau, collision_.trt_magic}, after, needed); break;
      case CollisionKind::regularized: step_with<S>(node::Regularized{collision_.tau}, after, needed); break;
    }
  });
}

template <class L>
void Fluid<L>::step(ForceAfter after) {
  step_where(after, nullptr);
  partial_ = false;
}

template <class L>
void Fluid<L>::step(ForceAfter after, const std::vector<std::uint8_t>& needed) {
  if (needed.size() != grid_.storage_size())
    throw std::invalid_argument("Fluid::step: the needed-node flags must have one byte per storage node");
  step_where(after, needed.data());
  need_ = needed;
  partial_ = true;
}

template <class L>
void Fluid<L>::complete_macroscopic() const {
  if (!partial_) return;
  // A cache fill: complete_from writes rho_ and u_ only, which are mutable.
  Fluid& self = const_cast<Fluid&>(*this);
  const bool single = collision_.precision == Precision::single;
  if (swapped_) single ? self.complete_from<true, float>() : self.complete_from<true, double>();
  else single ? self.complete_from<false, float>() : self.complete_from<false, double>();
  partial_ = false;
}

template <class L>
template <bool swapped, class S>
__attribute__((flatten)) void Fluid<L>::complete_from() {
  const Extent<D> e(grid_);
  const int rows = e.ny * e.nz;
#pragma omp parallel for schedule(static)
  for (int row = 0; row < rows; ++row) macroscopic_row<swapped, false, true, S>(row, need_.data());
}

template <class L>
template <class S, class C>
void Fluid<L>::collide_stream_with(const C& collision) {
  if (swapped_) aa_step_with<true, S>(collision);
  else aa_step_with<false, S>(collision);
}

template <class L>
void Fluid<L>::normalize_layout() {
  if (!swapped_) return;
  with_storage([&]<class S>() { normalize_layout_of<S>(); });
  swapped_ = false;
}

template <class L>
template <class S>
void Fluid<L>::normalize_layout_of() {
  // Stream the stored post-collision populations: natural f_q(x) is the
  // swapped layout's slot opp(q) at x - c_q, and the reverse, so one swap per
  // pair of opposite populations does it in place.
  const Extent<D> e(grid_);
  const int rows = e.ny * e.nz;
  S* f = populations<S>();
#pragma omp parallel for schedule(static)
  for (int row = 0; row < rows; ++row) {
    const int j = row % e.ny, k = row / e.ny;
    const std::size_t base = grid_.index(0, j, k);
    const std::array<std::size_t, Q> dest_row = destination_rows(j, k);
    for (int q = 1; q < Q; ++q) {
      const int o = L::opp[q];
      if (o < q) continue;
      S* a = f + q * stride_ + base;
      S* b = f + o * stride_ + dest_row[o];  // the row of x - c_q
      for (int i = 0; i < e.nx; ++i) std::swap(a[i], b[grid_.wrap(i - L::c[q][0], 0)]);
    }
  }
}

template <class L>
void Fluid<L>::collide_stream() {
  partial_ = false;  // the moments are the last step's, stale as after any sweep alone
  with_storage([&]<class S>() {
    switch (collision_.kind) {
      case CollisionKind::bgk: collide_stream_with<S>(node::BGK{collision_.tau}); break;
      case CollisionKind::trt: collide_stream_with<S>(node::TRT{collision_.tau, collision_.trt_magic}); break;
      case CollisionKind::regularized: collide_stream_with<S>(node::Regularized{collision_.tau}); break;
    }
  });
}

template <class L>
void Fluid<L>::update_macroscopic(ForceAfter after) {
  partial_ = false;
  const bool clear = after == ForceAfter::clear;
  with_storage([&]<class S>() {
    if (swapped_) clear ? macroscopic_from<true, true, S>() : macroscopic_from<true, false, S>();
    else clear ? macroscopic_from<false, true, S>() : macroscopic_from<false, false, S>();
  });
}

namespace {
/// Whether any (all) of the n bytes at p is set, n = 1, 4 or 8 (a block of the sweep).
template <int n>
inline __attribute__((always_inline)) bool any_set(const std::uint8_t* p) {
  if constexpr (n == 1) {
    return *p != 0;
  } else {
    using Word = std::conditional_t<n == 8, std::uint64_t, std::uint32_t>;
    static_assert(n == sizeof(Word));
    Word w;
    __builtin_memcpy(&w, p, n);
    return w != 0;
  }
}
template <int n>
inline __attribute__((always_inline)) bool all_set(const std::uint8_t* p) {
  bool all = true;
  for (int l = 0; l < n; ++l) all = all && p[l] != 0;
  return all;
}
/// Lane l of a block (the value itself for one double).
template <class T>
inline __attribute__((always_inline)) double lane(const T& v, int l) {
  if constexpr (node::kLanes<T> == 1) return v;
  else return v[l];
}
}  // namespace

// rho and the Guo velocity from the post-streaming populations, read where
// the layout keeps them: slot q of x (natural), or slot opp(q) of x - c_q
// (after an even AA step). The sums are the plain ones minus the products
// with zero, in the same order, so the values are the same to the bit; and
// the same whether a node is done in a vector block or alone (the lanes are
// independent, and the kernels are compiled without contraction).
template <class L>
template <bool swapped, bool clear_force, bool rest, class S>
inline __attribute__((always_inline)) void Fluid<L>::macroscopic_row(int row, const std::uint8_t* needed) {
  static_assert(!(rest && clear_force), "completing the moments leaves the force alone");
  const Extent<D> e(grid_);
  const int j = row % e.ny, k = row / e.ny;
  const std::size_t base = grid_.index(0, j, k);
  const S* f = populations<S>();
  std::array<double*, 3> force{};
  std::array<double*, 3> u{};
  for (int d = 0; d < D; ++d) {
    force[d] = force_.component(d);
    u[d] = u_.component(d);
  }
  double* rho_out = rho_.component(0);
  std::array<const S*, Q> in{};
  if constexpr (swapped) {
    const std::array<std::size_t, Q> dest_row = destination_rows(j, k);
    for (int q = 0; q < Q; ++q) in[q] = f + L::opp[q] * stride_ + dest_row[L::opp[q]];
  } else {
    for (int q = 0; q < Q; ++q) in[q] = f + q * stride_ + base;
  }
  constexpr auto dx = [](int q) { return swapped ? -L::c[q][0] : 0; };
  if (!rest && needed) {
    // A row without a needed node is skipped whole. In 3D (rows of a few
    // 4-node blocks) a row with one is made whole too: a branch per block
    // mispredicted often enough to cost what it saved.
    bool any = false;
    for (int i = 0; i < e.nx && !any; ++i) any = needed[base + i] != 0;
    if (!any) return;
    if (D == 3) needed = nullptr;
  }
  // Rows of whole blocks read their shifted populations as aligned loads
  // rotated into one (load_rotated), as the odd sweep does.
  const bool whole_blocks = whole_block_row<node::kWideLanes<L>>(e.nx);
  walk_row<node::kWideLanes<L>>(e.nx, [&]<class T>(int i) __attribute__((always_inline)) {
    constexpr int lanes = node::kLanes<T>;
    auto load = [&]<int q>() __attribute__((always_inline)) {
      if constexpr (lanes > 1) {
        if (whole_blocks) return load_rotated<L, q, T>(grid_, in[q], i, dx(q));
      }
      return load_population<L, q, T>(in[q] + x_at<T>(grid_, i, dx(q)));
    };
    const std::uint8_t* need = needed ? needed + base + i : nullptr;
    std::array<T, Q> fq;
    node::Moments<T> m;
    if constexpr (rest) {
      // The nodes a step left out: their force was zero in that step.
      if (all_set<lanes>(need)) return;
      node::unroll<Q>([&](auto q) { fq[q] = load.template operator()<q>(); });
      node::moments<L>(fq, std::array<T, 3>{}, m);
      if (any_set<lanes>(need)) {  // a block of both kinds: the left-out lanes only
        for (int l = 0; l < lanes; ++l)
          if (!need[l]) {
            rho_out[base + i + l] = lane(m.rho, l);
            for (int d = 0; d < D; ++d) u[d][base + i + l] = lane(m.u[d], l);
          }
        return;
      }
    } else {
      if (need && !any_set<lanes>(need)) return;
      node::unroll<Q>([&](auto q) { fq[q] = load.template operator()<q>(); });
      std::array<T, 3> F{};
      for (int d = 0; d < D; ++d) __builtin_memcpy(&F[d], force[d] + base + i, sizeof(T));
      node::moments<L>(fq, F, m);
    }
    __builtin_memcpy(rho_out + base + i, &m.rho, sizeof(T));
    for (int d = 0; d < D; ++d) __builtin_memcpy(u[d] + base + i, &m.u[d], sizeof(T));
    if constexpr (clear_force) {
      const T zero{};
      for (int d = 0; d < D; ++d) __builtin_memcpy(force[d] + base + i, &zero, sizeof(T));
    }
  });
}

template <class L>
template <bool swapped, bool clear_force, class S>
__attribute__((flatten)) void Fluid<L>::macroscopic_from() {
  const Extent<D> e(grid_);
  const int rows = e.ny * e.nz;
#pragma omp parallel for schedule(static)
  for (int row = 0; row < rows; ++row) macroscopic_row<swapped, clear_force, false, S>(row, nullptr);
}

template <class L>
double Fluid<L>::total_mass() const {
  complete_macroscopic();
  // Row sums in parallel, then a serial sum of the rows: a fixed order.
  const Extent<D> e(grid_);
  const int rows = e.ny * e.nz;
  std::vector<double> row_sum(rows, 0.0);
  const double* rho = rho_.component(0);
#pragma omp parallel for schedule(static)
  for (int row = 0; row < rows; ++row) {
    const int j = row % e.ny, k = row / e.ny;
    double s = 0.0;
    for (int i = 0; i < e.nx; ++i) s += rho[grid_.index(i, j, k)];
    row_sum[row] = s;
  }
  double total = 0.0;
  for (double s : row_sum) total += s;
  return total;
}

template <class L>
double Fluid<L>::max_speed() const {
  complete_macroscopic();
  const Extent<D> e(grid_);
  const int rows = e.ny * e.nz;
  double vmax = 0.0;
#pragma omp parallel for schedule(static) reduction(max : vmax)
  for (int row = 0; row < rows; ++row) {
    const int j = row % e.ny, k = row / e.ny;
    for (int i = 0; i < e.nx; ++i) {
      const std::size_t idx = grid_.index(i, j, k);
      double s2 = 0.0;
      for (int d = 0; d < D; ++d) s2 += u_.component(d)[idx] * u_.component(d)[idx];
      // NaN compares false; report it as infinite so guards see it.
      vmax = std::isfinite(s2) ? std::max(vmax, s2) : INFINITY;
    }
  }
  return std::sqrt(vmax);
}

template class Fluid<D2Q9>;
template class Fluid<D3Q19>;

}  // namespace vpump::lbm
