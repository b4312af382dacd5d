// Transparent huge pages for the large field and population allocations
// (core/grid.hpp): a D3Q19 sweep streams 19 population arrays at once, and
// with 4 KiB pages they miss the TLB far more often than with 2 MiB pages
// (docs/performance.md). Debian's kernels give huge pages to anonymous memory
// only where it is marked so (transparent_hugepage=madvise).
#include <sys/mman.h>

#include <cstddef>
#include <cstdint>

#include "core/grid.hpp"

namespace vpump {

void advise_huge_pages(void* p, std::size_t bytes) noexcept {
#ifdef MADV_HUGEPAGE
  // A hint only: where it fails (no THP in this kernel), 4 KiB pages serve.
  (void)madvise(p, bytes, MADV_HUGEPAGE);
#else
  (void)p;
  (void)bytes;
#endif
}

}  // namespace vpump
