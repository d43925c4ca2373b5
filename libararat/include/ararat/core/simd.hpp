#pragma once
/// \file
/// Short SIMD vectors for the hot loops (node tests, packets of primitives): GCC/Clang vector
/// extensions, so element-wise arithmetic, comparisons and ?: compile to SSE/AVX without an
/// intrinsics header or third-party code. Arithmetic on a lane is the IEEE operation of the
/// scalar code written the same way (the project builds with -ffp-contract=off), so a packet
/// test can be bit-identical to its scalar original.
#include <cstdint>
#include <type_traits>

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

/// Lanes of v in the constant order P... (lane i of the result is v[P_i]).
template <int... P, class V>
[[gnu::always_inline]] inline V shuffle(const V& v) {
    static_assert(sizeof...(P) * sizeof(v[0]) == sizeof(V), "one index per lane");
#if defined(__clang__)
    return __builtin_shufflevector(v, v, P...);
#else
    using Index = Simd<std::conditional_t<sizeof(v[0]) == 8, std::int64_t, std::int32_t>, int(sizeof...(P))>;
    return __builtin_shuffle(v, Index{P...});
#endif
}

/// Lanes of the concatenation a, b in the constant order P... (index i < lanes picks a[i],
/// lanes + i picks b[i]).
template <int... P, class V>
[[gnu::always_inline]] inline V shuffle2(const V& a, const V& b) {
    static_assert(sizeof...(P) * sizeof(a[0]) == sizeof(V), "one index per lane");
#if defined(__clang__)
    return __builtin_shufflevector(a, b, P...);
#else
    using Index = Simd<std::conditional_t<sizeof(a[0]) == 8, std::int64_t, std::int32_t>, int(sizeof...(P))>;
    return __builtin_shuffle(a, b, Index{P...});
#endif
}

/// Lanes of v in the run-time order idx (lane i of the result is v[idx[i] mod lanes]); idx has
/// v's lane count and lane width.
template <class V, class Index>
[[gnu::always_inline]] inline V permute(const V& v, const Index& idx) {
#if defined(__clang__)
    constexpr int n = int(sizeof(V) / sizeof(v[0]));
    V r;
    for (int i = 0; i < n; ++i) r[i] = v[idx[i] & (n - 1)];
    return r;
#else
    return __builtin_shuffle(v, idx);
#endif
}

}  // namespace ararat
