// Transparent huge pages for the large field and population allocations
// (core/grid.hpp): with 4 KiB pages, a D3Q19 sweep's 19 population streams
// miss the TLB far more often than with 2 MiB pages (out of cache, the whole
// step measured 20-30% faster with them; the IB's rows did not change:
// docs/performance.md, eleventh session). Debian's kernels give huge pages
// to anonymous memory only where it is marked so (transparent_hugepage=madvise).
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
