#include "skelpipe/util/process_memory.h"

#include <cstdint>
#include <cstdlib>

#include <malloc.h>
#include <sys/mman.h>

namespace skelpipe {

// Memory tuning for a short process that allocates and frees tens of megabytes (the 1.4M-key
// stress clip decodes to 50 MB of doubles). By default glibc mmaps each block over 128 KiB
// (adaptively up to 32 MiB) and unmaps it on free, so every sampler's buffers page-fault afresh;
// on this project's VMs a 4 KiB page fault costs ~12 us, which made faults more than half of a
// `resample` run. Instead every block comes from the heap, which is never trimmed (freed memory is
// reused, not faulted in again), and the next 256 MiB of heap are advised for transparent huge
// pages, where one fault maps 2 MiB (with /sys/kernel/mm/transparent_hugepage/enabled `madvise` or
// `always`; with `never` the advice is ignored and only the reuse remains). Nothing is committed:
// the reservation is address space until touched.
void tune_memory_for_short_runs() {
#if !defined(__SANITIZE_ADDRESS__)  // AddressSanitizer brings its own allocator
  constexpr std::size_t kHugePage = std::size_t{2} << 20;
  constexpr std::size_t kReserve = std::size_t{256} << 20;
  mallopt(M_MMAP_MAX, 0);                        // no mmapped blocks: the heap serves all sizes
  mallopt(M_TRIM_THRESHOLD, static_cast<int>(kReserve * 4));  // never hand the top back
  mallopt(M_TOP_PAD, 32 << 20);                  // past the reservation, grow in 32 MiB steps
  // The reservation: a block that becomes the heap's top chunk again once freed, later blocks
  // being carved from it. Without the memory for it (strict overcommit), there is just no advice.
  if (void* block = std::malloc(kReserve)) {
    const auto at = reinterpret_cast<std::uintptr_t>(block);
    const std::uintptr_t begin = (at + kHugePage - 1) & ~(kHugePage - 1);
    const std::uintptr_t end = (at + kReserve) & ~(kHugePage - 1);
    if (end > begin) madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
    std::free(block);
  }
#endif
}

}  // namespace skelpipe
