// StructureForces (see forces.hpp): compute_forces' arithmetic, rounding for
// rounding, in parallel and vectorised.
//
// This file is compiled without contraction into fused multiply-adds
// (CMakeLists.txt), and the places where the compiler fused the plain loops'
// expressions (forces.cpp, -O3 -march=native) are written here as std::fma:
// in 3D the z term of |dX|^2, and the bend's X_i - 2 X_j (exact either way).
// The tests ForceKernels.* hold the two to the same bits.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <fmt/format.h>
#include <omp.h>
#include <stdexcept>

#include "ib/forces.hpp"
#include "ib/interaction.hpp"

namespace vpump {

namespace {
/// Links (bends) per chunk: the chunk's inputs and terms stay in the L1 cache.
constexpr std::size_t kChunk = 256;
}  // namespace

template <int D>
StructureForces<D>::StructureForces(const Structure<D>& s)
    : points_(s.size()), links_(s.links.size()), bends_(s.bends.size()) {
  auto check = [&](int point) {
    if (point < 0 || point >= points_)
      throw std::invalid_argument(
          fmt::format("StructureForces: point {} of a link or bend is not in the structure", point));
  };
  for (const Link& l : s.links) {
    check(l.i);
    check(l.j);
  }
  for (const Bend& b : s.bends) {
    check(b.i);
    check(b.j);
    check(b.k);
  }
}

template <int D>
auto StructureForces<D>::shares(const Structure<D>& s, int threads) -> const std::vector<Share>& {
  if (shares_.size() <= static_cast<std::size_t>(threads)) shares_.resize(static_cast<std::size_t>(threads) + 1);
  std::vector<Share>& out = shares_[static_cast<std::size_t>(threads)];
  if (!out.empty()) return out;
  out.resize(static_cast<std::size_t>(threads));
  for (int t = 0; t < threads; ++t) {
    Share& sh = out[static_cast<std::size_t>(t)];
    sh.p0 = static_cast<int>(static_cast<long long>(points_) * t / threads);
    sh.p1 = static_cast<int>(static_cast<long long>(points_) * (t + 1) / threads);
    auto mine = [&](int point) { return point >= sh.p0 && point < sh.p1; };
    auto add = [](std::vector<Run>& runs, std::size_t at) {
      if (!runs.empty() && at - runs.back().end <= kChunk / 4) runs.back().end = at + 1;
      else runs.push_back({at, at + 1});
    };
    for (std::size_t l = 0; l < links_; ++l)
      if (mine(s.links[l].i) || mine(s.links[l].j)) add(sh.links, l);
    for (std::size_t b = 0; b < bends_; ++b)
      if (mine(s.bends[b].i) || mine(s.bends[b].j) || mine(s.bends[b].k)) add(sh.bends, b);
  }
  return out;
}

template <int D>
void StructureForces<D>::compute(const Structure<D>& s, Points<D>& F) {
  if (s.size() != points_ || s.links.size() != links_ || s.bends.size() != bends_)
    throw std::logic_error("StructureForces: the structure's points, links or bends changed after construction");
  const Link* links = s.links.data();
  const Bend* bends = s.bends.data();
  const double* X = s.position.data();
  const double* Z = s.target.data();
  const double* tether = s.tether.data();
  const double* rest = s.bend_rest.data();
  const double* dA = s.measure.data();
  F.resize(D, points_);
  double* const f = F.data();
  const bool parallel = static_cast<std::size_t>(points_) >= kParallelMarkers && omp_get_max_threads() > 1;
  const int threads = parallel ? omp_get_max_threads() : 1;
  const std::vector<Share>& all = shares(s, threads);
#pragma omp parallel num_threads(threads) if (parallel)
  {
    // A team smaller than asked for (nested, or limited): its first thread does all.
    const int t = omp_get_thread_num();
    const bool whole = omp_get_num_threads() != threads;
    if (!whole || t == 0) {
      const Share& sh = whole ? shares(s, 1)[0] : all[static_cast<std::size_t>(t)];
      const int p0 = sh.p0, p1 = sh.p1;
      auto mine = [&](std::ptrdiff_t point) { return point >= p0 && point < p1; };
      for (int k = p0; k < p1; ++k)
        for (int d = 0; d < D; ++d) f[D * k + d] = 0.0 + (Z[D * k + d] - X[D * k + d]) * tether[k];

      // Per link (bend) of a chunk: dX (the bend's excess), dA_i, dA_j (dA_k), then its terms.
      double in[(D + 3) * kChunk], term[3 * D * kChunk];
      double* const dx = in;
      double* const ai = in + D * kChunk;
      double* const aj = ai + kChunk;
      double* const ak = aj + kChunk;
      for (const Run& run : sh.links) {
        for (std::size_t l0 = run.begin; l0 < run.end; l0 += kChunk) {
          const std::size_t n = std::min(kChunk, run.end - l0);
          const Link* chunk = links + l0;
          // The loads by point index, one link at a time (the compiler's gathers
          // are off on this CPU family, and then the arithmetic would not vectorise).
          for (std::size_t l = 0; l < n; ++l) {
            const std::ptrdiff_t i = chunk[l].i, j = chunk[l].j;
            for (int d = 0; d < D; ++d) dx[d * kChunk + l] = X[D * j + d] - X[D * i + d];
            ai[l] = dA[i];
            aj[l] = dA[j];
          }
#pragma omp simd
          for (std::size_t l = 0; l < n; ++l) {
            double sq = dx[l] * dx[l] + dx[kChunk + l] * dx[kChunk + l];
            if constexpr (D == 3) sq = std::fma(dx[2 * kChunk + l], dx[2 * kChunk + l], sq);
            const double len = std::sqrt(sq);
            const double safe = len == 0.0 ? 1.0 : len;  // keeps a skipped lane finite
            const double tension = (safe / chunk[l].rest - 1.0) * chunk[l].stiffness;
            const double per_length = tension / safe;
            for (int d = 0; d < D; ++d) {
              const double pull = per_length * dx[d * kChunk + l];
              term[d * kChunk + l] = pull / ai[l];
              term[(D + d) * kChunk + l] = pull / aj[l];
            }
            in[l] = len;  // dx's first row is read no more
          }
          for (std::size_t l = 0; l < n; ++l) {
            if (in[l] == 0.0) continue;  // a zero length: the plain loop skips the link
            const std::ptrdiff_t i = chunk[l].i, j = chunk[l].j;
            if (mine(i))
              for (int d = 0; d < D; ++d) f[D * i + d] += term[d * kChunk + l];
            if (mine(j))
              for (int d = 0; d < D; ++d) f[D * j + d] -= term[(D + d) * kChunk + l];
          }
        }
      }
      for (const Run& run : sh.bends) {
        for (std::size_t b0 = run.begin; b0 < run.end; b0 += kChunk) {
          const std::size_t n = std::min(kChunk, run.end - b0);
          const Bend* chunk = bends + b0;
          for (std::size_t b = 0; b < n; ++b) {
            const std::ptrdiff_t i = chunk[b].i, j = chunk[b].j, k = chunk[b].k;
            const double* r = rest + D * (b0 + b);
            for (int d = 0; d < D; ++d)
              dx[d * kChunk + b] = std::fma(-2.0, X[D * j + d], X[D * i + d]) + X[D * k + d] - r[d];
            ai[b] = dA[i];
            aj[b] = dA[j];
            ak[b] = dA[k];
          }
#pragma omp simd
          for (std::size_t b = 0; b < n; ++b) {
            for (int d = 0; d < D; ++d) {
              const double g = dx[d * kChunk + b] * chunk[b].stiffness;
              term[d * kChunk + b] = g / ai[b];
              term[(D + d) * kChunk + b] = (g + g) / aj[b];
              term[(2 * D + d) * kChunk + b] = g / ak[b];
            }
          }
          for (std::size_t b = 0; b < n; ++b) {
            const std::ptrdiff_t i = chunk[b].i, j = chunk[b].j, k = chunk[b].k;
            if (mine(i))
              for (int d = 0; d < D; ++d) f[D * i + d] -= term[d * kChunk + b];
            if (mine(j))
              for (int d = 0; d < D; ++d) f[D * j + d] += term[(D + d) * kChunk + b];
            if (mine(k))
              for (int d = 0; d < D; ++d) f[D * k + d] -= term[(2 * D + d) * kChunk + b];
          }
        }
      }
    }
  }
}

template class StructureForces<2>;
template class StructureForces<3>;

}  // namespace vpump
