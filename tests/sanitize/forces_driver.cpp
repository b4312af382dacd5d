// A light sanitizer check of the structure forces and the loop diagnostics,
// for when the whole `asan` preset is too slow to build (lbm/fluid.cpp with its sweep headers under
// ASan: docs/validation.md). Built and run by scripts/sanitize-forces:
// StructureForces (the tube path and the general one) against compute_forces,
// bit for bit, at 1-3 threads; a zero-length link in the tube; the loop volume
// at 1-3 threads; the spreading in runs (collocated with marks, and MAC)
// against the markers one at a time on the models' own structures and grids,
// bit for bit, at 1-3 threads. Exit status: the number of failed comparisons.
#include <omp.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <random>
#include <vector>

#include "geometry/loop3d.hpp"
#include "geometry/tank2d.hpp"
#include "ib/forces.hpp"
#include "ib/interaction.hpp"

using namespace vpump;

namespace {
template <int D>
bool same(const Points<D>& a, const Points<D>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), sizeof(double) * a.size()) == 0;
}

template <int D>
int check(Structure<D> s, const char* name) {
  std::mt19937 rng(5);
  std::normal_distribution<double> normal(0.0, 1.0);
  for (int k = 0; k < s.size(); ++k)
    for (int d = 0; d < D; ++d) s.position(d, k) += 0.01 * normal(rng);
  Points<D> reference;
  compute_forces(s, reference);
  StructureForces<D> forces(s);
  int bad = 0;
  for (int threads : {1, 2, 3}) {
    omp_set_num_threads(threads);
    Points<D> F;
    forces.compute(s, F);
    forces.compute(s, F);
    bad += !same(F, reference);
  }
  std::printf("%s (%s): %d of 3 thread counts differ from the plain loops\n", name,
              forces.tube() ? "a tube mesh" : "not a tube mesh", bad);
  return bad;
}
template <int D>
bool same_fields(const VectorField<D>& a, const VectorField<D>& b) {
  return std::memcmp(a.component(0), b.component(0), sizeof(double) * a.size_in_doubles()) == 0;
}

/// The spreading in runs against the markers one at a time in the same
/// coloured order, on a structure moved off its rest state.
template <int D>
int check_spread(Structure<D> s, const Grid<D>& grid, const char* name) {
  std::mt19937 rng(9);
  std::normal_distribution<double> normal(0.0, 1.0);
  Points<D> F(D, s.size());
  for (int k = 0; k < s.size(); ++k)
    for (int d = 0; d < D; ++d) {
      s.position(d, k) += 0.1 * grid.h * normal(rng);
      F(d, k) = normal(rng);
    }
  const DeltaKernel kernel = make_kernel(KernelKind::cosine4);
  const Stencils<D> st(kernel, grid, s.position);
  MacStencils<D> mac;
  mac.update(kernel, grid, s.position);
  const double inv_hd = 1.0 / std::pow(grid.h, D);
  VectorField<D> ref(grid), mac_ref(grid);
  std::vector<std::uint8_t> ref_mark(grid.storage_size(), 0);
  const auto fr = components(ref);
  omp_set_num_threads(1);
  for_each_marker_coloured(st, [&](std::size_t k) { spread_marker<D>(st, F, s.measure, inv_hd, fr, k); });
  for (std::size_t k = 0; k < st.size(); ++k) st.for_each_node(k, [&](std::size_t i, double) { ref_mark[i] = 1; });
  for (int a = 0; a < D; ++a)
    for_each_marker_coloured(mac.component[a], [&](std::size_t k) {
      const double amount = F(a, k) * s.measure(k) * inv_hd;
      mac.component[a].for_each_node(k, [&](std::size_t idx, double w) { mac_ref.component(a)[idx] += w * amount; });
    });
  int bad = 0;
  for (int threads : {1, 2, 3}) {
    omp_set_num_threads(threads);
    VectorField<D> f(grid), mac_f(grid);
    std::vector<std::uint8_t> mark(grid.storage_size(), 0);
    mark_stencil_nodes(st, mark.data());
    spread(st, F, s.measure, f);
    spread(mac, F, s.measure, mac_f);
    bad += !same_fields(f, ref) || mark != ref_mark || !same_fields(mac_f, mac_ref);
  }
  std::printf("%s spreading in runs: %d of 3 thread counts differ from one marker at a time\n", name, bad);
  return bad;
}
}  // namespace

int main() {
  int bad = 0;
  const Loop3D loop = build_loop3d(Loop3DParams{});
  bad += check(loop.structure, "loop3d 32x128x64");
  Loop3DParams coarse;
  coarse.cells = {16, 64, 32};
  bad += check(build_loop3d(coarse).structure, "loop3d 16x64x32");
  bad += check(build_tank2d(Tank2DParams{}).structure, "tank2d");
  Structure<3> zero = loop.structure;  // a zero-length link: the tube path falls back
  zero.position.col(100) = zero.position.col(101);
  zero.target = zero.position;
  bad += check(zero, "loop3d, a zero-length link");
  double volume[3];
  for (int threads = 1; threads <= 3; ++threads) {
    omp_set_num_threads(threads);
    volume[threads - 1] = loop.volume(loop.structure.position);
  }
  const bool volume_same = volume[0] == volume[1] && volume[0] == volume[2];
  std::printf("loop volume at 1-3 threads: %s\n", volume_same ? "the same bits" : "DIFFERENT");
  bad += !volume_same;
  bad += check_spread(loop.structure, loop.grid, "loop3d");
  const Tank2D tank = build_tank2d(Tank2DParams{});
  bad += check_spread(tank.structure, tank.grid, "tank2d");
  return bad;
}
