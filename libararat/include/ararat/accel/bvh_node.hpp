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
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "ararat/core/math.hpp"
#include "ararat/core/ray.hpp"
#include "ararat/core/simd.hpp"

namespace ararat::accel {

/// Children per node. 8 = one AVX register of floats (SSE-only builds split it in two), as in
/// Embree's choice of BVH8 on AVX machines; with packet leaves 8 is faster than 4 up to 10^5
/// triangles and as fast at 10^6 (tests/bench/README.md).
inline constexpr int kBvhWidth = 8;

/// kBvhWidth lanes of T (see ararat/core/simd.hpp).
template <class T, int W = kBvhWidth>
using Simd = ararat::Simd<T, W>;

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

/// Rows of BvhNode::b.
enum BoundsRow : int { kLoX = 0, kHiX, kLoY, kHiY, kLoZ, kHiZ };

/// kBvhWidth children with their boxes in float, one row per box plane (the builder's boxes
/// exactly: no rounding, so nothing can be lost). Unused slots have the inverted box
/// lo = +inf, hi = -inf (no ray enters it) and the reference kEmptySlot. (6 x 8 + 8) x 4 =
/// 224 bytes, padded to four cache lines. Float rather than quantised 8-bit planes (after
/// Ylitie et al. 2017): once leaves hold packets of four triangles the nodes are few, and a
/// float node has no dequantisation in the latency chain of each visit, so it is the faster
/// at 10^4..10^6 triangles (tests/bench/README.md).
struct alignas(64) BvhNode {
    Real b[6][kBvhWidth];
    NodeRef child[kBvhWidth];

    /// Box of slot s as traversal sees it (empty slots: lo > hi).
    Bbox3<Real> box(int s) const {
        return {{b[kLoX][s], b[kLoY][s], b[kLoZ][s]}, {b[kHiX][s], b[kHiY][s], b[kHiZ][s]}};
    }
};

static_assert(sizeof(BvhNode) % 64 == 0 && sizeof(BvhNode) < 6 * kBvhWidth * sizeof(Real) + kBvhWidth * 4 + 64,
              "nodes fill whole cache lines");

/// The ray as node tests need it: origin, reciprocal direction, reciprocal direction rounded
/// up for the far planes (Ize 2013, "Robust BVH ray traversal": multiplying the far distance
/// by 1 + 2 gamma_3 makes the slab test conservative under rounding), and the near/far rows
/// for the ray's octant.
///
/// The distances are reduced with integer max/min on their bit patterns (as Embree does): for
/// floats >= +0 the integer order is the float order, and integer max/min take one cycle where
/// float ones take four, on the serial path from one node to the next. That is exact because
/// - t_min >= +0 (the traversal raises a negative t_min to 0): a negative near distance, and
///   negative floats compare wrongly among themselves as integers, always loses to t_min, and
///   with an entry t0 >= +0 any negative far distance makes a miss, as it should;
/// - a NaN never wins. (plane - org) * inf is NaN when dir[i] == +-0 and the origin is on the
///   plane; that axis must then not bound the segment (the origin is on the slab's boundary,
///   so inside it). x86 produces the NaN with the sign bit set, a negative integer, which loses
///   every integer max: right for the near planes. The far distances are computed as
///   -((org - plane) * inv_up), the same float for every other value (negation and the
///   rounding of a difference are sign-symmetric), whose NaN is positive, above +inf as an
///   integer, and so loses every integer min. (Where the default NaN is positive, the two
///   negations swap places: kNanSignBit.)
#if defined(__x86_64__) || defined(__i386__)
inline constexpr bool kNanSignBit = true;   ///< 0 * inf gives the "indefinite" NaN 0xFFC00000
#else
inline constexpr bool kNanSignBit = false;  ///< e.g. AArch64: the default NaN is 0x7FC00000
#endif

struct NodeRay {
    Simd<Real> org[3], inv[3], inv_up[3];
    Simd<std::int32_t> t_min;
    /// Byte offsets of the near and far rows within a node (row * sizeof row).
    std::size_t near_off[3], far_off[3];

    [[gnu::always_inline]] explicit NodeRay(const Ray& r) {
        const RayPrecomp<Real> p(r);
        constexpr std::size_t row = sizeof(Real) * kBvhWidth;
        for (int i = 0; i < 3; ++i) {
            org[i] = Simd<Real>{} + r.org[i];
            inv[i] = Simd<Real>{} + p.inv_dir[i];
            inv_up[i] = Simd<Real>{} + p.inv_dir_up[i];
            near_off[i] = std::size_t(2 * i + int(p.octant[i])) * row;
            far_off[i] = std::size_t(2 * i + 1 - int(p.octant[i])) * row;
        }
        const Real t0 = r.t_min > Real(0) ? r.t_min : Real(0);  // +0 for -0, 0 and below
        t_min = Simd<std::int32_t>{} + std::bit_cast<std::int32_t>(t0);
    }
};

/// Slab test of the ray segment [max(r.t_min, 0), t_max] (t_max's bit pattern, t_max >= +0, in
/// every lane) against every child box of n. Returns the mask of children entered and, in t_entry,
/// the bit pattern of each child's entry distance (max of t_min and the near-plane distances;
/// a float >= +0, so its bits order as the floats do).
/// See NodeRay for why the integer reductions are exact and NaN-safe.
/// Always inlined: GCC 12 otherwise calls it and spills the traversal state around every node.
[[gnu::always_inline]] inline unsigned intersect_children(const BvhNode& n, const NodeRay& r,
                                                           const Simd<std::int32_t>& t_max,
                                                           Simd<std::int32_t>& t_entry) {
    using V = Simd<Real>;
    using I = Simd<std::int32_t>;
    static_assert(offsetof(BvhNode, b) == 0, "rows at the start of the node");
    const auto* base = reinterpret_cast<const unsigned char*>(&n);
    I tn[3], tf[3];
    for (int i = 0; i < 3; ++i) {
        V pn, pf;
        std::memcpy(&pn, base + r.near_off[i], sizeof pn);
        std::memcpy(&pf, base + r.far_off[i], sizeof pf);
        if constexpr (kNanSignBit) {
            tn[i] = reinterpret_cast<I>((pn - r.org[i]) * r.inv[i]);
            tf[i] = reinterpret_cast<I>(-((r.org[i] - pf) * r.inv_up[i]));
        } else {
            tn[i] = reinterpret_cast<I>(-((r.org[i] - pn) * r.inv[i]));
            tf[i] = reinterpret_cast<I>((pf - r.org[i]) * r.inv_up[i]);
        }
    }
    // Balanced reductions: two dependent steps each.
    const I n01 = tn[0] > tn[1] ? tn[0] : tn[1], n2 = tn[2] > r.t_min ? tn[2] : r.t_min;
    const I f01 = tf[0] < tf[1] ? tf[0] : tf[1], f2 = tf[2] < t_max ? tf[2] : t_max;
    const I t0 = n01 > n2 ? n01 : n2, t1 = f01 < f2 ? f01 : f2;
    t_entry = t0;
    return lane_mask(t0 <= t1);
}

}  // namespace ararat::accel
