// The operating-system side of accel/huge_pages.hpp: 2 MiB-aligned blocks (POSIX
// posix_memalign) advised MADV_HUGEPAGE on Linux, so that the kernel backs them with
// transparent huge pages.
#include "ararat/accel/huge_pages.hpp"

#include <cstdlib>  // posix_memalign (POSIX, declared by glibc's <stdlib.h>), free
#include <new>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace ararat {

void* allocate_huge_pages(std::size_t bytes) {
    // 2 MiB alignment, exact size: the advice covers whole huge pages from the start, and the
    // tail beyond the last whole one stays on 4 KiB pages (nothing is wasted).
    void* p = nullptr;
    if (posix_memalign(&p, kHugePageSize, bytes) != 0) throw std::bad_alloc();
#if defined(MADV_HUGEPAGE)
    (void)madvise(p, bytes, MADV_HUGEPAGE);  // advice only: failure just means 4 KiB pages
#endif
    return p;
}

void free_huge_pages(void* p, std::size_t) noexcept { std::free(p); }

}  // namespace ararat
