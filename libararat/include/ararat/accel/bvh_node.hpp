#pragma once
/// \file
/// The wide node of the bounding-box hierarchy and the per-ray data used to test it.
///
/// A node holds the boxes of up to kBvhWidth children in structure-of-arrays layout (one row
/// per box plane: lo_x, hi_x, lo_y, hi_y, lo_z, hi_z), so that one ray is tested against all
/// children at once with short SIMD vectors (GCC/Clang vector extensions: no intrinsics
/// header, no third-party code). Kay & Kajiya (1986) plane-set selection: which row is the
/// "near" plane of an axis depends only on the sign of the ray direction on that axis, so it
/// is chosen once per ray (as in Embree's node_intersector1.h) and never per node.
#include <bit>
#include <cstdint>
#include <cstring>

#include "ararat/core/math.hpp"
#include "ararat/core/ray.hpp"

namespace ararat::accel {

/// Children per node. 4 = one SSE register of floats; measured against 8 on the reference
/// machine (tests/bench/README.md).
inline constexpr int kBvhWidth = 4;

namespace detail {
template <class T, int W>
struct SimdOf {
    typedef T type __attribute__((vector_size(sizeof(T) * W)));
};
}  // namespace detail

/// W lanes of T (a GCC/Clang vector type: element-wise arithmetic, comparisons and ?:).
template <class T, int W = kBvhWidth>
using Simd = typename detail::SimdOf<T, W>::type;

/// Child reference: an inner node index, or a leaf (bit 31) with a primitive count in bits
/// 27..30 (0 = empty slot) and the first position in Bvh's primitive-index array in bits 0..26.
using NodeRef = std::uint32_t;
inline constexpr NodeRef kLeafBit = 1u << 31;
inline constexpr std::uint32_t kMaxLeafSize = 15;
inline constexpr std::uint32_t kMaxLeafFirst = (1u << 27) - 1;
constexpr bool is_leaf(NodeRef r) { return (r & kLeafBit) != 0; }
constexpr std::uint32_t leaf_count(NodeRef r) { return (r >> 27) & 15u; }
constexpr std::uint32_t leaf_first(NodeRef r) { return r & kMaxLeafFirst; }
constexpr NodeRef make_leaf(std::uint32_t first, std::uint32_t count) {
    return kLeafBit | (count << 27) | first;
}
inline constexpr NodeRef kEmptySlot = kLeafBit;  ///< a leaf of 0 primitives with an empty box

/// Rows of BvhNode::q.
enum BoundsRow : int { kLoX = 0, kHiX, kLoY, kHiY, kLoZ, kHiZ };

/// kBvhWidth children with quantised boxes (as in Ylitie, Karras & Laine 2017, "Efficient
/// incoherent ray traversal on GPUs through compressed wide BVHs", §3.1, 8 bits per plane):
/// plane = origin[axis] + q * scale[axis], scale a power of two so that q * scale is exact and
/// the sum rounds once, and every q chosen by the builder so that the plane computed that way
/// lies outside the child's exact box (never inside: conservative whatever the rounding).
/// Unused slots have the inverted box q_lo = 255, q_hi = 0 and the reference kEmptySlot (a leaf
/// of no primitives, so a ray that still "enters" one through a degenerate scale does nothing).
/// 64 bytes in float: one cache line per node.
struct alignas(64) BvhNode {
    Real origin[3];
    Real scale[3];
    std::uint8_t q[6][kBvhWidth];
    NodeRef child[kBvhWidth];

    /// The plane of row `row` for slot s as traversal computes it.
    Real plane(int row, int s) const {
        return origin[row / 2] + Real(q[row][s]) * scale[row / 2];
    }
    /// Box of slot s as traversal sees it (contains the builder's box; empty slots: lo > hi).
    Bbox3<Real> box(int s) const {
        return {{plane(kLoX, s), plane(kLoY, s), plane(kLoZ, s)},
                {plane(kHiX, s), plane(kHiY, s), plane(kHiZ, s)}};
    }
};
#ifndef ARARAT_TRACE_DOUBLE
static_assert(sizeof(BvhNode) == 64, "one cache line per node");
#endif

/// The ray as node tests need it: origin, reciprocal direction, reciprocal direction rounded
/// up for the far planes (Ize 2013, "Robust BVH ray traversal": multiplying the far distance
/// by 1 + 2 gamma_3 makes the slab test conservative under rounding), and the near/far rows
/// for the ray's octant.
struct NodeRay {
    Simd<Real> org[3], inv[3], inv_up[3];
    int near_row[3], far_row[3];

    explicit NodeRay(const Ray& r) {
        const RayPrecomp<Real> p(r);
        for (int i = 0; i < 3; ++i) {
            org[i] = Simd<Real>{} + r.org[i];
            inv[i] = Simd<Real>{} + p.inv_dir[i];
            inv_up[i] = Simd<Real>{} + p.inv_dir_up[i];
            near_row[i] = 2 * i + int(p.octant[i]);
            far_row[i] = 2 * i + 1 - int(p.octant[i]);
        }
    }
};

namespace detail {
/// Row of 4 quantised planes as floats (exact: q <= 255). The bytes are widened by
/// interleaving with zeros (punpcklbw, punpcklwd on SSE2) rather than by
/// __builtin_convertvector on a byte vector, which GCC 12 scalarises. Reads 16 bytes from p
/// (the row and what follows it in the node; only the first 4 are used), so p must point into
/// a BvhNode's q.
inline Simd<Real> load_row(const std::uint8_t* p) {
    typedef std::uint8_t Bytes __attribute__((vector_size(16)));
    typedef std::uint16_t Shorts __attribute__((vector_size(16)));
    typedef std::int32_t Ints __attribute__((vector_size(16)));
    Bytes b;
    std::memcpy(&b, p, sizeof b);
#if defined(__clang__)
    const Bytes w8 = __builtin_shufflevector(b, Bytes{}, 0, 16, 1, 17, 2, 18, 3, 19, 4, 20, 5, 21,
                                             6, 22, 7, 23);
    Shorts s;
    std::memcpy(&s, &w8, sizeof s);
    const Shorts w16 = __builtin_shufflevector(s, Shorts{}, 0, 8, 1, 9, 2, 10, 3, 11);
#else
    const Bytes w8 =
        __builtin_shuffle(b, Bytes{}, Bytes{0, 16, 1, 17, 2, 18, 3, 19, 4, 20, 5, 21, 6, 22, 7, 23});
    Shorts s;
    std::memcpy(&s, &w8, sizeof s);
    const Shorts w16 = __builtin_shuffle(s, Shorts{}, Shorts{0, 8, 1, 9, 2, 10, 3, 11});
#endif
    Ints i;
    std::memcpy(&i, &w16, sizeof i);  // little-endian: lane k = byte k of the row
    return __builtin_convertvector(i, Simd<Real>);
}
/// Bit i set when lane i of the comparison result m is true.
template <class M>
inline unsigned lane_mask(const M& m) {
#if defined(__SSE__) && !defined(ARARAT_TRACE_DOUBLE)
    if constexpr (sizeof(M) == 16) {
        typedef float v4sf __attribute__((vector_size(16)));
        return unsigned(__builtin_ia32_movmskps(reinterpret_cast<v4sf>(m)));
    }
#endif
    unsigned bits = 0;
    for (int i = 0; i < int(sizeof(M) / sizeof(m[0])); ++i) bits |= unsigned(m[i] & 1) << i;
    return bits;
}
}  // namespace detail

/// Slab test of the ray segment [t_min, t_max] against every child box of n. Returns the
/// mask of children entered and, in t_entry, each child's entry distance (max of t_min and
/// the near-plane distances). NaN-safe: when dir[i] == 0 and the origin lies on a box plane,
/// (plane - org) * inf is NaN; every max/min below keeps its other operand then (a
/// comparison with NaN is false), so that axis is treated as unbounded: conservative.
/// Always inlined: GCC 12 otherwise calls it and spills the traversal state around every node.
[[gnu::always_inline]] inline unsigned intersect_children(const BvhNode& n, const NodeRay& r, Real t_min, Real t_max,
                                   Simd<Real>& t_entry) {
    using V = Simd<Real>;
    V t0 = V{} + t_min, t1 = V{} + t_max;
    for (int i = 0; i < 3; ++i) {
        // the planes exactly as BvhNode::plane computes them (q * scale is exact)
        const V pn = n.origin[i] + detail::load_row(n.q[r.near_row[i]]) * n.scale[i];
        const V pf = n.origin[i] + detail::load_row(n.q[r.far_row[i]]) * n.scale[i];
        const V tn = (pn - r.org[i]) * r.inv[i];
        const V tf = (pf - r.org[i]) * r.inv_up[i];
        t0 = tn > t0 ? tn : t0;
        t1 = tf < t1 ? tf : t1;
    }
    t_entry = t0;
    const auto m = t0 <= t1;
    return detail::lane_mask(m);
}

}  // namespace ararat::accel
