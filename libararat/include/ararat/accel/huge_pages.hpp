#pragma once
/// \file
/// An allocator for the large arrays that traversal reads at random (hierarchy nodes, leaf
/// packets): blocks of at least kHugePageThreshold bytes are 2 MiB aligned and, on Linux,
/// advised for transparent huge pages (MADV_HUGEPAGE; effective when
/// /sys/kernel/mm/transparent_hugepage/enabled is "always" or "madvise", as on Debian), so
/// that traversing a large scene (10^6 triangles: ~56 MB of nodes and packets) does not miss
/// the TLB on most node visits (tests/bench/README.md has the measurements). Smaller blocks come
/// from operator new as usual.
///
/// The header is std-only: the operating-system calls sit behind allocate_huge_pages and
/// free_huge_pages, defined in libararat/src/platform/huge_pages.cpp (target ararat_platform,
/// which ararat::core links). The types are in namespace ararat because scene/ stores its leaf
/// packets in them too.
#include <cstddef>
#include <limits>
#include <new>
#include <vector>

namespace ararat {

inline constexpr std::size_t kHugePageSize = std::size_t(2) << 20;
inline constexpr std::size_t kHugePageThreshold = kHugePageSize;

/// bytes (>= kHugePageThreshold) aligned to kHugePageSize, advised for huge pages where the
/// system has them (the advice may be ignored: then the block is on ordinary pages). Throws
/// std::bad_alloc.
void* allocate_huge_pages(std::size_t bytes);
/// Frees a block of allocate_huge_pages(bytes).
void free_huge_pages(void* p, std::size_t bytes) noexcept;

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
        return static_cast<T*>(allocate_huge_pages(bytes));
    }

    void deallocate(T* p, std::size_t n) noexcept {
        const std::size_t bytes = n * sizeof(T);
        if (bytes < kHugePageThreshold) ::operator delete(p, std::align_val_t(alignof(T)));
        else free_huge_pages(p, bytes);
    }

    template <class U>
    bool operator==(const HugePageAllocator<U>&) const noexcept { return true; }
};

/// A std::vector whose large buffers sit on huge pages.
template <class T>
using HugeVector = std::vector<T, HugePageAllocator<T>>;

}  // namespace ararat
