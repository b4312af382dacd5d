#pragma once
// The Eulerian grid and its fields, shared by both fluids and the IB.
//
// Nodes sit at x_i = origin + i h, i = 0..cells-1, periodic in every direction.
// Storage is structure-of-arrays with an optional halo of `halo` layers on each
// side, so MPI domain decomposition can add ghost layers without changing the
// indexing seen by kernels; today halo = 0 and periodicity is by wrapping.
// Storage goes through `HostSpace` so a device memory space can replace it.
#include <algorithm>
#include <array>
#include <cstddef>
#include <new>
#include <vector>

namespace vpump {

template <int D>
struct Grid {
  static_assert(D == 2 || D == 3, "vpump grids are 2D or 3D");
  static constexpr int dim = D;
  std::array<int, D> cells{};
  double h = 1.0;
  int halo = 0;

  [[nodiscard]] std::array<int, D> padded() const {
    std::array<int, D> p{};
    for (int d = 0; d < D; ++d) p[d] = cells[d] + 2 * halo;
    return p;
  }
  [[nodiscard]] std::size_t size() const {  // interior nodes
    std::size_t n = 1;
    for (int d = 0; d < D; ++d) n *= static_cast<std::size_t>(cells[d]);
    return n;
  }
  [[nodiscard]] std::size_t storage_size() const {
    std::size_t n = 1;
    for (int c : padded()) n *= static_cast<std::size_t>(c);
    return n;
  }
  [[nodiscard]] std::array<double, D> length() const {
    std::array<double, D> l{};
    for (int d = 0; d < D; ++d) l[d] = cells[d] * h;
    return l;
  }
  /// Storage index of interior node (i, j[, k]); x is the fastest index.
  [[nodiscard]] std::size_t index(int i, int j, int k = 0) const {
    const auto p = padded();
    std::size_t idx = static_cast<std::size_t>(i + halo) + static_cast<std::size_t>(p[0]) * static_cast<std::size_t>(j + halo);
    if constexpr (D == 3) idx += static_cast<std::size_t>(p[0]) * static_cast<std::size_t>(p[1]) * static_cast<std::size_t>(k + halo);
    return idx;
  }
  /// Periodic wrap of an integer node coordinate along direction d.
  [[nodiscard]] int wrap(int i, int d) const {
    const int n = cells[d];
    if (i < 0) i += n;  // the common case: a few cells past an edge
    else if (i >= n) i -= n;
    if (i < 0 || i >= n) {  // far outside: fall back to the modulo
      i %= n;
      if (i < 0) i += n;
    }
    return i;
  }
};

/// madvise(MADV_HUGEPAGE) on [p, p + bytes) (a hint: where the kernel gives
/// no huge pages, nothing changes but the speed).
void advise_huge_pages(void* p, std::size_t bytes) noexcept;

/// Alignment in bytes of every field and population allocation: one cache
/// line, and one AVX-512 vector. With rows whose length is a multiple of the
/// kernels' vector width, every row starts on it, so the kernels' vector
/// loads and stores never straddle two cache lines.
inline constexpr std::size_t kFieldAlignment = 64;

/// Allocations of at least this many bytes are made of whole 2 MiB pages
/// and offered to the kernel as transparent huge pages.
inline constexpr std::size_t kHugePage = std::size_t{2} << 20;

/// std::allocator with kFieldAlignment (C++17 aligned new); a large
/// allocation starts on a 2 MiB boundary, spans whole 2 MiB pages, and is
/// marked MADV_HUGEPAGE before it is first touched.
template <class T>
struct AlignedAllocator {
  using value_type = T;
  AlignedAllocator() = default;
  template <class U>
  explicit AlignedAllocator(const AlignedAllocator<U>&) noexcept {}
  T* allocate(std::size_t n) {
    const std::size_t bytes = n * sizeof(T);
    if (bytes < kHugePage) return static_cast<T*>(::operator new(bytes, std::align_val_t{kFieldAlignment}));
    const std::size_t rounded = (bytes + kHugePage - 1) / kHugePage * kHugePage;
    void* p = ::operator new(rounded, std::align_val_t{kHugePage});
    advise_huge_pages(p, rounded);
    return static_cast<T*>(p);
  }
  void deallocate(T* p, std::size_t n) noexcept {
    if (n * sizeof(T) < kHugePage) ::operator delete(p, std::align_val_t{kFieldAlignment});
    else ::operator delete(p, std::align_val_t{kHugePage});
  }
  template <class U>
  bool operator==(const AlignedAllocator<U>&) const noexcept {
    return true;
  }
};

/// Memory space of a field. Only the host exists now; a device space would
/// provide the same allocate/copy interface.
struct HostSpace {
  template <class T>
  using buffer = std::vector<T, AlignedAllocator<T>>;
};

/// Distance in elements between consecutive arrays (components, populations)
/// that live in one allocation: the storage size rounded up to whole 64-byte
/// lines of doubles (so every array starts aligned as its allocation), plus a
/// pad of five lines, so that arrays of power-of-two size do not all map to
/// the same cache sets.
inline std::size_t padded_stride(std::size_t storage, std::size_t pad = 40) {
  constexpr std::size_t line = kFieldAlignment / sizeof(double);
  return (storage + line - 1) / line * line + pad;
}

/// A field with C components per node, stored component by component in one
/// allocation, each component at its own cache-set offset.
template <int D, int C, class Space = HostSpace>
class Field {
 public:
  static constexpr int components = C;
  Field() = default;
  explicit Field(const Grid<D>& grid, double value = 0.0)
      : grid_(grid), stride_(padded_stride(grid.storage_size())), data_(C * stride_, value) {}
  [[nodiscard]] const Grid<D>& grid() const { return grid_; }
  double* component(int c) { return data_.data() + c * stride_; }
  [[nodiscard]] const double* component(int c) const { return data_.data() + c * stride_; }
  void fill(double value) { std::fill(data_.begin(), data_.end(), value); }
  /// The whole allocation, pads included (for checkpoints).
  [[nodiscard]] std::size_t size_in_doubles() const { return data_.size(); }

 private:
  Grid<D> grid_{};
  std::size_t stride_ = 0;
  typename Space::template buffer<double> data_;
};

template <int D>
using VectorField = Field<D, D>;
template <int D>
using ScalarField = Field<D, 1>;

}  // namespace vpump
