#pragma once
/// \file
/// An allocator for the large arrays that traversal reads at random (hierarchy nodes, leaf
/// packets): blocks of at least kHugePageThreshold bytes are 2 MiB aligned (POSIX
/// posix_memalign) and, on Linux, marked MADV_HUGEPAGE, so that the kernel backs them with
/// transparent huge pages (when /sys/kernel/mm/transparent_hugepage/enabled is "always" or
/// "madvise", as on Debian). With
/// 4 KiB pages a scene of 10^6 triangles (~56 MB of nodes and packets) misses the TLB on most
/// node visits; huge pages gave ~1.15x on incoherent and shadow rays there (0.98-1.29x over
/// eight paired comparisons)
/// (tests/bench/README.md). Smaller blocks come from operator new as usual.
#include <cstddef>
#include <cstdlib>  // free; posix_memalign (POSIX, via glibc)
#include <limits>
#include <new>
#include <vector>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace ararat {

inline constexpr std::size_t kHugePageSize = std::size_t(2) << 20;
inline constexpr std::size_t kHugePageThreshold = kHugePageSize;

template <class T>
struct HugePageAllocator {
    using value_type = T;

    HugePageAllocator() = default;
    template <class U>
    HugePageAllocator(const HugePageAllocator<U>&) noexcept {}

    T* allocate(std::size_t n) {
        if (n > std::numeric_limits<std::size_t>::max() / sizeof(T)) throw std::bad_array_new_length();
        const std::size_t bytes = n * sizeof(T);
        if (bytes < kHugePageThreshold) return static_cast<T*>(::operator new(bytes, std::align_val_t(alignof(T))));
        // 2 MiB alignment, exact size: the advice covers whole huge pages from the start, and
        // the tail beyond the last whole one stays on 4 KiB pages (nothing is wasted).
        void* p = nullptr;
        if (posix_memalign(&p, kHugePageSize, bytes) != 0) throw std::bad_alloc();
#if defined(MADV_HUGEPAGE)
        (void)madvise(p, bytes, MADV_HUGEPAGE);  // advice only: failure just means 4 KiB pages
#endif
        return static_cast<T*>(p);
    }

    void deallocate(T* p, std::size_t n) noexcept {
        if (n * sizeof(T) < kHugePageThreshold) ::operator delete(p, std::align_val_t(alignof(T)));
        else std::free(p);
    }

    template <class U>
    bool operator==(const HugePageAllocator<U>&) const noexcept { return true; }
};

/// A std::vector whose large buffers sit on huge pages.
template <class T>
using HugeVector = std::vector<T, HugePageAllocator<T>>;

}  // namespace ararat
