#pragma once
/// \file
/// Short SIMD vectors for the hot loops (node tests, packets of primitives): GCC/Clang vector
/// extensions, so element-wise arithmetic, comparisons and ?: compile to SSE/AVX without an
/// intrinsics header or third-party code. Arithmetic on a lane is the IEEE operation of the
/// scalar code written the same way (the project builds with -ffp-contract=off), so a packet
/// test can be bit-identical to its scalar original.
#include <cstdint>

namespace ararat {

namespace detail {
template <class T, int W>
struct SimdOf {
    typedef T type __attribute__((vector_size(sizeof(T) * W)));
};
}  // namespace detail

/// W lanes of T.
template <class T, int W>
using Simd = typename detail::SimdOf<T, W>::type;

/// Bit i set when lane i of the comparison result m (all-ones or zero lanes) is true.
template <class M>
inline unsigned lane_mask(const M& m) {
#if defined(__SSE__)
    if constexpr (sizeof(M) == 16 && sizeof(m[0]) == 4) {
        typedef float v4sf __attribute__((vector_size(16)));
        return unsigned(__builtin_ia32_movmskps(reinterpret_cast<v4sf>(m)));
    }
#endif
#if defined(__AVX__)
    if constexpr (sizeof(M) == 32 && sizeof(m[0]) == 4) {
        typedef float v8sf __attribute__((vector_size(32)));
        return unsigned(__builtin_ia32_movmskps256(reinterpret_cast<v8sf>(m)));
    }
    if constexpr (sizeof(M) == 32 && sizeof(m[0]) == 8) {
        typedef double v4df __attribute__((vector_size(32)));
        return unsigned(__builtin_ia32_movmskpd256(reinterpret_cast<v4df>(m)));
    }
#endif
    unsigned bits = 0;
    for (int i = 0; i < int(sizeof(M) / sizeof(m[0])); ++i) bits |= unsigned(m[i] & 1) << i;
    return bits;
}

}  // namespace ararat
