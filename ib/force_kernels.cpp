// The stretching and bending forces in two passes (see forces.hpp): first
// the loads by point index, one link (bend) at a time, into scratch in link
// order; every link's contributions, one link per SIMD lane; then their sums at the points, in link (bend) order, as the reference adds them.
//
// Bit for bit the reference's arithmetic. This file is compiled without
// contraction into fused multiply-adds (CMakeLists.txt), and the one place
// where the compiler fused the reference's expressions (forces.cpp, -O3
// -march=native) is written here as std::fma: the bend's X_i - 2 X_j and, in
// 3D, the z term of |dX|^2. The test ForceKernels.* holds both to the same bits.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include "ib/forces.hpp"

namespace vpump {

namespace {
/// Links (bends) per chunk: the scratch of one chunk stays in the L1 cache
/// (15 doubles per link in 3D: 30 KB).
constexpr std::size_t kChunk = 256;

/// Per-thread scratch, grown once: a step allocates nothing after the first.
std::vector<double>& scratch(std::size_t n) {
  thread_local std::vector<double> buffer;
  if (buffer.size() < n) buffer.resize(n);
  return buffer;
}
}  // namespace

template <int D>
void add_stretch_force(const Structure<D>& s, Points<D>& F) {
  const Link* links = s.links.data();
  const double* X = s.position.data();
  const double* dA = s.measure.data();
  double* f = F.data();
  // Per link of a chunk, in link order: dX (D values), dA_i, dA_j, then
  // pull / dA_i and pull / dA_j (D values each) and |dX| (0: no force).
  constexpr std::size_t c = kChunk;
  std::vector<double>& buf = scratch((4 * D + 3) * c);
  double* const dx = buf.data();
  double* const ai = dx + D * c;
  double* const aj = ai + c;
  double* const pi = aj + c;
  double* const pj = pi + D * c;
  double* const len_of = pj + D * c;
  for (std::size_t first = 0; first < s.links.size(); first += c) {
    const std::size_t n = std::min(c, s.links.size() - first);
    const Link* chunk = links + first;
    // The loads by point index, one link at a time (the compiler's gathers are
    // off on this CPU family, and the arithmetic below then does not vectorise).
    for (std::size_t l = 0; l < n; ++l) {
      const std::ptrdiff_t i = chunk[l].i, j = chunk[l].j;
      for (int d = 0; d < D; ++d) dx[d * c + l] = X[D * j + d] - X[D * i + d];
      ai[l] = dA[i];
      aj[l] = dA[j];
    }
#pragma omp simd
    for (std::size_t l = 0; l < n; ++l) {
      double sq = dx[l] * dx[l] + dx[c + l] * dx[c + l];
      if constexpr (D == 3) sq = std::fma(dx[2 * c + l], dx[2 * c + l], sq);
      const double len = std::sqrt(sq);
      // A zero length adds nothing (the reference skips the link); 1 keeps the lane finite.
      const double safe = len == 0.0 ? 1.0 : len;
      const double tension = (safe / chunk[l].rest - 1.0) * chunk[l].stiffness;
      const double per_length = tension / safe;
      for (int d = 0; d < D; ++d) {
        const double pull = per_length * dx[d * c + l];
        pi[d * c + l] = pull / ai[l];
        pj[d * c + l] = pull / aj[l];
      }
      len_of[l] = len;
    }
    for (std::size_t l = 0; l < n; ++l) {
      if (len_of[l] == 0.0) continue;
      const std::ptrdiff_t i = chunk[l].i, j = chunk[l].j;
      for (int d = 0; d < D; ++d) f[D * i + d] += pi[d * c + l];
      for (int d = 0; d < D; ++d) f[D * j + d] -= pj[d * c + l];
    }
  }
}

template <int D>
void add_bend_force(const Structure<D>& s, Points<D>& F) {
  const Bend* bends = s.bends.data();
  const double* X = s.position.data();
  const double* rest = s.bend_rest.data();
  const double* dA = s.measure.data();
  double* f = F.data();
  // Per bend of a chunk, in bend order: the second-difference excess (D
  // values), dA_i, dA_j, dA_k, then g / dA_i, 2 g / dA_j, g / dA_k (D values each).
  constexpr std::size_t c = kChunk;
  std::vector<double>& buf = scratch((4 * D + 3) * c);
  double* const ex = buf.data();
  double* const ai = ex + D * c;
  double* const aj = ai + c;
  double* const ak = aj + c;
  double* const gi = ak + c;
  double* const gj = gi + D * c;
  double* const gk = gj + D * c;
  for (std::size_t first = 0; first < s.bends.size(); first += c) {
    const std::size_t n = std::min(c, s.bends.size() - first);
    const Bend* chunk = bends + first;
    for (std::size_t b = 0; b < n; ++b) {
      const std::ptrdiff_t i = chunk[b].i, j = chunk[b].j, k = chunk[b].k;
      const double* r = rest + D * (first + b);
      for (int d = 0; d < D; ++d) ex[d * c + b] = std::fma(-2.0, X[D * j + d], X[D * i + d]) + X[D * k + d] - r[d];
      ai[b] = dA[i];
      aj[b] = dA[j];
      ak[b] = dA[k];
    }
#pragma omp simd
    for (std::size_t b = 0; b < n; ++b) {
      for (int d = 0; d < D; ++d) {
        const double g = ex[d * c + b] * chunk[b].stiffness;
        gi[d * c + b] = g / ai[b];
        gj[d * c + b] = (g + g) / aj[b];
        gk[d * c + b] = g / ak[b];
      }
    }
    for (std::size_t b = 0; b < n; ++b) {
      const std::ptrdiff_t i = chunk[b].i, j = chunk[b].j, k = chunk[b].k;
      for (int d = 0; d < D; ++d) f[D * i + d] -= gi[d * c + b];
      for (int d = 0; d < D; ++d) f[D * j + d] += gj[d * c + b];
      for (int d = 0; d < D; ++d) f[D * k + d] -= gk[d * c + b];
    }
  }
}

template void add_stretch_force<2>(const Structure<2>&, Points<2>&);
template void add_stretch_force<3>(const Structure<3>&, Points<3>&);
template void add_bend_force<2>(const Structure<2>&, Points<2>&);
template void add_bend_force<3>(const Structure<3>&, Points<3>&);

}  // namespace vpump
