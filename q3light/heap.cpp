#include "q3light/heap.h"

#include <cstdint>
#include <cstdlib> // defines __GLIBC__

#if defined(__linux__) && defined(__GLIBC__)
#include <malloc.h>
#include <sys/mman.h>
#include <unistd.h>
#endif

namespace q3l {

void prepareHeap() {
#if defined(__linux__) && defined(__GLIBC__)
    constexpr size_t kMiB = size_t(1) << 20;
    constexpr size_t kHugePage = 2 * kMiB;
    // Blocks up to 32 MiB (glibc's largest threshold) from the heap rather than from mmap, which would
    // give each one fresh pages to fault in and unmap them on free; freed memory stays for reuse.
    mallopt(M_MMAP_THRESHOLD, int(32 * kMiB));
    mallopt(M_TRIM_THRESHOLD, int(512 * kMiB));
    mallopt(M_TOP_PAD, int(64 * kMiB));
    // One small block grows the heap by the 64 MiB pad; only address space, until it is touched.
    auto* const before = static_cast<char*>(sbrk(0));
    void* block = std::malloc(kMiB);
    if (!block) return;
    static_cast<volatile char*>(block)[0] = 0; // keeps the compiler from eliding the pair
    std::free(block);
    auto* const after = static_cast<char*>(sbrk(0));
    const uintptr_t start = (reinterpret_cast<uintptr_t>(before) + kHugePage - 1) & ~uintptr_t(kHugePage - 1);
    const uintptr_t end = reinterpret_cast<uintptr_t>(after);
    if (before == reinterpret_cast<char*>(-1) || end <= start) return;   // the heap did not grow in place
    madvise(reinterpret_cast<void*>(start), end - start, MADV_HUGEPAGE); // advice: failure is harmless
#endif
}

} // namespace q3l
