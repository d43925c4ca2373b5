#pragma once
/// \file
/// The bounding-box hierarchy: binned-SAH build over boxes, kBvhWidth-wide nodes, and ordered
/// (Kay & Kajiya 1986) closest-hit and any-hit traversal. The hierarchy never sees geometry:
/// the caller passes one box per primitive and, at trace time, a leaf callable that tests a
/// primitive by its index in that box span.
#include <algorithm>
#include <bit>
#ifdef ARARAT_BVH_STATS
#include <atomic>
#endif
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <span>
#include <stdexcept>
#include <utility>
#include <vector>

#include "ararat/accel/bvh_builder.hpp"
#include "ararat/accel/bvh_node.hpp"
#include "ararat/accel/executor.hpp"
#include "ararat/accel/huge_pages.hpp"
#include "ararat/core/bbox.hpp"
#include "ararat/core/ray.hpp"

namespace ararat::accel {

#ifdef ARARAT_BVH_STATS
/// Traversal counters, compiled in only with -DARARAT_BVH_STATS (a diagnostic build for
/// tests/bench/README.md: `ararat bench` then prints visits per ray; atomics, so slow).
struct BvhStats {
    std::atomic<std::uint64_t> nodes{0}, leaves{0}, prims{0};
};
inline BvhStats& bvh_stats() {
    static BvhStats s;
    return s;
}
#endif

/// Where the leaves' payloads live, for prefetching: payload number k (see
/// Bvh::renumber_leaves) starts at base + k * stride. Default: unknown (no leaf prefetch).
struct LeafMemory {
    const void* base = nullptr;
    std::size_t stride = 0;
};

class Bvh {
public:
    /// Deepest wide-node path the builder can produce (binary depth <= 48 SAH levels + 27
    /// median levels + at most 6 levels separating kinds in ranges of <= 15), which sizes the
    /// fixed traversal stack.
    static constexpr int kMaxDepth = 88;
    static constexpr int kStackSize = (kBvhWidth - 1) * kMaxDepth + 1;

    Bvh() = default;

    /// Builds the hierarchy over boxes[i], i < 2^27. Boxes that are empty or not finite are
    /// left out (their primitives are never reported). Deterministic: the same boxes and
    /// options give the same tree for any executor. Throws std::bad_alloc only.
    /// kinds (empty, or one per box): every leaf holds boxes of one kind, and a box whose kind
    /// has detail::kSingleKind set is a leaf of its own (for callers that store each leaf of
    /// some kinds as one packet; SceneGeometry's prototypes of mixed primitive types).
    /// Throws std::invalid_argument if kinds is neither empty nor of boxes' size.
    template <class Exec = SerialExecutor>
        requires Executor<Exec>
    static Bvh build(std::span<const Bbox3<Real>> boxes, const BvhBuildOptions& options = {},
                     const Exec& exec = {}, std::span<const std::uint8_t> kinds = {});

    /// Closest hit. Calls leaf(prim_index, ray) for primitives whose boxes the ray segment
    /// [ray.t_min, ray.t_max] enters, nearest entry first, until no unvisited box starts
    /// before ray.t_max. leaf must return true iff it found a hit with t < ray.t_max, and
    /// then set ray.t_max = t (the caller remembers which primitive that was). Returns
    /// whether any leaf call returned true. No allocation, no exceptions. A negative t_min
    /// is searched from 0 (the leaves are given a copy of the ray with t_min = 0).
    template <class Leaf>
    bool intersect(Ray& ray, Leaf&& leaf) const {
        auto l = [&](std::uint32_t first, std::uint32_t count, Ray& r) -> bool {
            bool found = false;
            for (std::uint32_t i = 0; i < count; ++i) found |= leaf(prim_index_[first + i], r);
            return found;
        };
        return traverse<true>(ray, l);
    }

    /// Any hit: calls leaf(prim_index, ray) (ray is const) until one returns true; returns
    /// whether one did.
    template <class Leaf>
    bool occluded(const Ray& ray, Leaf&& leaf) const {
        Ray r = ray;
        auto l = [&](std::uint32_t first, std::uint32_t count, Ray& rr) -> bool {
            for (std::uint32_t i = 0; i < count; ++i)
                if (leaf(prim_index_[first + i], std::as_const(rr))) return true;
            return false;
        };
        return traverse<false>(r, l);
    }

    /// Closest hit, one call per leaf: leaf(first, count, ray) tests the items
    /// primitive_indices()[first .. first + count) (count <= max_leaf_size), with the same
    /// contract as intersect's per-primitive callable (true iff a hit lowered ray.t_max).
    /// For packet tests of a leaf's primitives. With leaf_memory (after renumber_leaves: where
    /// payload `first` lives), entered leaves' payloads are prefetched as nodes are.
    template <class Leaf>
    bool intersect_leaves(Ray& ray, Leaf&& leaf, const LeafMemory& leaf_memory = {}) const {
        return traverse<true>(ray, leaf, leaf_memory);
    }
    /// Any hit, one call per leaf: leaf(first, count, ray) returns whether one of the leaf's
    /// items blocks the segment (it must not change ray).
    template <class Leaf>
    bool occluded_leaves(const Ray& ray, Leaf&& leaf, const LeafMemory& leaf_memory = {}) const {
        Ray r = ray;
        return traverse<false>(r, leaf, leaf_memory);
    }

    /// Union of the boxes of the primitives in the hierarchy (empty if none).
    Bbox3<Real> bounds() const { return bounds_; }
    /// Number of primitives referenced (boxes that were not empty or non-finite).
    std::size_t primitive_count() const { return prim_count_; }
    std::size_t node_count() const { return nodes_.size(); }
    /// Number of wide nodes on the longest root-to-leaf path.
    int depth() const { return depth_; }
    bool empty() const { return nodes_.empty(); }
    /// Heap bytes held (nodes + primitive indices).
    std::size_t memory_bytes() const {
        return nodes_.capacity() * sizeof(BvhNode) + prim_index_.capacity() * sizeof(std::uint32_t);
    }
    /// Read-only view of the nodes (root = 0) and of the leaf primitive indices, for tests
    /// and statistics.
    std::span<const BvhNode> nodes() const { return nodes_; }
    std::span<const std::uint32_t> primitive_indices() const { return prim_index_; }

    /// Gives every leaf a payload number: leaf refs become (f(first, count), count), where
    /// [first, first + count) were the leaf's positions in primitive_indices(), visited in
    /// node order; then drops the index array. For callers that store each leaf's primitives
    /// as one packet: afterwards the per-primitive queries are meaningless and the *_leaves
    /// queries pass the payload number as `first`. f must return at most kMaxLeafFirst.
    template <class F>
    void renumber_leaves(F&& f) {
        for (BvhNode& n : nodes_)
            for (NodeRef& c : n.child)
                if (is_leaf(c) && leaf_count(c) != 0) c = make_leaf(f(leaf_first(c), leaf_count(c)), leaf_count(c));
        prim_index_ = {};
    }

    /// As renumber_leaves, but f(first, count) returns the whole new leaf reference
    /// (make_leaf(payload, code) with 1 <= code <= 15: what the code means, e.g. which kind of
    /// packet, is the caller's; the *_leaves queries pass it as `count`).
    template <class F>
    void relabel_leaves(F&& f) {
        for (BvhNode& n : nodes_)
            for (NodeRef& c : n.child)
                if (is_leaf(c) && leaf_count(c) != 0) c = f(leaf_first(c), leaf_count(c));
        prim_index_ = {};
    }

    /// Renames every primitive index p in the leaves to new_index[p] (e.g. after the caller
    /// reordered its primitives into leaf order for locality). new_index covers the input span.
    void remap_primitives(std::span<const std::uint32_t> new_index) {
        for (auto& p : prim_index_) p = new_index[p];
    }

private:
    template <bool Closest, class Leaf>
    bool traverse(Ray& ray, Leaf& leaf, const LeafMemory& leaf_memory = {}) const;

    int collapse(const std::vector<detail::BinaryNode>& bin, std::uint32_t b, int depth);
    /// Slot `slot` of node: box (exactly) and ref.
    void set_slot(std::uint32_t node, int slot, const Bbox3<Real>& box, NodeRef ref) {
        BvhNode& n = nodes_[node];
        for (int a = 0; a < 3; ++a) {
            n.b[2 * a][slot] = box.lo[a];
            n.b[2 * a + 1][slot] = box.hi[a];
        }
        n.child[slot] = ref;
    }
    /// Starts loading the cache lines of child r: an inner node's four, or for a leaf the four
    /// lines from the start of its payload at leaf_base + first * leaf_stride (which cover a
    /// 160-byte triangle packet wherever it starts). A leaf without known payload memory gets
    /// leaf_base = the root node and stride 0 (in cache). (GCC compiles the select as a branch,
    /// which follows the traversal's own is_leaf test; an arithmetic select is not faster.) Done
    /// for every child entered, the nearest too, which the next iteration tests at once: its
    /// lines are then requested together, the child-reference line included, instead of that
    /// line after the slab test. What the node and leaf prefetches gain at 10^4-10^6 triangles
    /// is in tests/bench/README.md.
    [[gnu::always_inline]] static void prefetch_child(NodeRef r, const BvhNode* nodes, const char* leaf_base,
                                                      std::size_t leaf_stride) {
        // Integer addresses, no pointer arithmetic: the unselected one, and the lines past the
        // end of the last packet, need not be inside any array (a prefetch never faults).
        const std::uintptr_t node = std::uintptr_t(nodes) + std::uintptr_t(r) * sizeof(BvhNode);
        const std::uintptr_t leaf = std::uintptr_t(leaf_base) + std::uintptr_t(leaf_first(r)) * leaf_stride;
        const std::uintptr_t a = is_leaf(r) ? leaf : node;
        for (std::size_t k = 0; k < sizeof(BvhNode); k += 64) __builtin_prefetch(reinterpret_cast<const void*>(a + k));
    }
    std::uint32_t new_node() {
        BvhNode n;
        std::memset(static_cast<void*>(&n), 0, sizeof n);  // padding too: trees compare bytewise
        for (int s = 0; s < kBvhWidth; ++s) {
            for (int r = 0; r < 6; r += 2) {
                n.b[r][s] = kInf<Real>;  // inverted (empty) box
                n.b[r + 1][s] = -kInf<Real>;
            }
            n.child[s] = kEmptySlot;
        }
        nodes_.push_back(n);
        return std::uint32_t(nodes_.size() - 1);
    }

    HugeVector<BvhNode> nodes_;  ///< large trees on huge pages (accel/huge_pages.hpp)
    std::vector<std::uint32_t> prim_index_;
    std::size_t prim_count_ = 0;  ///< kept when renumber_leaves drops prim_index_
    Bbox3<Real> bounds_;
    int depth_ = 0;
};

// ---------------------------------------------------------------------------------------------

template <class Exec>
    requires Executor<Exec>
Bvh Bvh::build(std::span<const Bbox3<Real>> boxes, const BvhBuildOptions& options, const Exec& exec,
               std::span<const std::uint8_t> kinds) {
    if (!kinds.empty() && kinds.size() != boxes.size())
        throw std::invalid_argument("Bvh::build: kinds must be empty or one per box");
    Bvh out;
    // Step 1: references to the valid boxes, with the scene box and the centre box.
    std::vector<detail::BuildRef> refs;
    refs.reserve(boxes.size());
    Bbox3<Real> box, cbox;
    for (std::size_t i = 0; i < boxes.size() && i <= kMaxLeafFirst; ++i) {
        const Bbox3<Real>& b = boxes[i];
        if (b.empty() || !is_finite(b.lo) || !is_finite(b.hi)) continue;
        refs.push_back({b.lo, std::uint32_t(i), b.hi, kinds.empty() ? 0u : std::uint32_t(kinds[i])});
        box.extend(b);
        cbox.extend(b.lo + b.hi);
    }
    out.bounds_ = box;
    out.prim_count_ = refs.size();
    if (refs.empty()) return out;
    // Step 2: binary SAH tree (2n - 1 node slots; leaves hold ranges of refs).
    std::vector<detail::BinaryNode> bin(2 * refs.size() - 1);
    detail::BinaryBuilder<Exec> builder(refs, bin, options, exec);
    builder.build(0, 0, std::uint32_t(refs.size()), box, cbox, 0);
    // Step 3: leaf order of primitives, and collapse into wide nodes (root = node 0).
    out.prim_index_.resize(refs.size());
    exec.parallel_for(refs.size(), [&](std::size_t b, std::size_t e) {
        for (std::size_t i = b; i < e; ++i) out.prim_index_[i] = refs[i].index;
    });
    out.nodes_.reserve(refs.size() / (kBvhWidth - 1) + 1);
    if (bin[0].leaf) {
        const std::uint32_t root = out.new_node();
        out.set_slot(root, 0, bin[0].box, make_leaf(bin[0].a, bin[0].b));
        out.depth_ = 1;
    } else {
        out.depth_ = out.collapse(bin, 0, 1);
    }
    out.nodes_.shrink_to_fit();
    return out;
}

/// Wide node from binary node b (inner): open the largest-area inner child until kBvhWidth
/// children are gathered, then recurse (pre-order, so a node's first subtree follows it in
/// memory). Returns the depth of the deepest wide node below (inclusive).
inline int Bvh::collapse(const std::vector<detail::BinaryNode>& bin, std::uint32_t b, int depth) {
    const std::uint32_t node = new_node();
    std::uint32_t kids[kBvhWidth] = {bin[b].a, bin[b].b};
    int k = 2;
    while (k < kBvhWidth) {
        int best = -1;
        Real best_area = -1;
        for (int i = 0; i < k; ++i) {
            const auto& c = bin[kids[i]];
            if (!c.leaf && c.box.half_area() > best_area) { best = i; best_area = c.box.half_area(); }
        }
        if (best < 0) break;
        const auto& c = bin[kids[best]];
        kids[best] = c.a;
        kids[k++] = c.b;
    }
    int deepest = depth;
    for (int i = 0; i < k; ++i) {
        const auto& c = bin[kids[i]];
        if (c.leaf) {
            set_slot(node, i, c.box, make_leaf(c.a, c.b));
        } else {
            const auto child = std::uint32_t(nodes_.size());
            deepest = std::max(deepest, collapse(bin, kids[i], depth + 1));
            set_slot(node, i, c.box, child);
        }
    }
    return deepest;
}

/// Ordered traversal (Kay & Kajiya 1986 as in Embree's node_intersector1.h): test all children
/// of a node at once; go to the nearest entered child, push the others farthest-first with
/// their entry distances; on pop, skip entries that start beyond the closest hit so far.
/// Leaves appear among the children, so primitive boxes are ordered the same way. Any-hit
/// queries order nothing: any hit ends them, and nearest-first ordering costs shadow rays more
/// than it saves (tests/bench/README.md).
template <bool Closest, class Leaf>
bool Bvh::traverse(Ray& ray, Leaf& leaf, const LeafMemory& leaf_memory) const {
    if (nodes_.empty()) return false;
    // A NaN origin or direction would pass every slab test (comparisons with NaN are false).
    if (!is_finite(ray.org) || ray.dir.x != ray.dir.x || ray.dir.y != ray.dir.y || ray.dir.z != ray.dir.z)
        return false;
    if (!(ray.t_min <= ray.t_max)) return false;  // empty or NaN segment
    if (ray.t_min < Real(0)) [[unlikely]] {  // the node test needs t_min >= 0 (NodeRay)
        Ray r = ray;
        r.t_min = Real(0);
        const bool h = traverse<Closest>(r, leaf, leaf_memory);
        ray.t_max = r.t_max;
        return h;
    }
    // Stack entries are one 64-bit word: the entry distance's bits (a float >= +0, which
    // orders as the float does) above the node reference; one store per push and one load per
    // pop, and the sort moves whole words (a {ref, float} pair is written as two 4-byte stores
    // and moved as 8 bytes, which the store buffer cannot forward; not slower, and simpler).
    using Entry = std::uint64_t;
    auto entry = [](NodeRef r, std::int32_t dist_bits) __attribute__((always_inline)) {
        return (Entry(std::uint32_t(dist_bits)) << 32) | r;
    };
    auto dist_of = [](Entry e) __attribute__((always_inline)) { return std::int32_t(e >> 32); };
    // kStackSize covers the deepest path (sp <= 7 (depth - 1) when a node is tested); the sort
    // writes all kBvhWidth lanes from sp, so kBvhWidth more (at least 7 are needed) for margin.
    Entry stack[kStackSize + kBvhWidth];
    int sp = 0;
    const NodeRay nr(ray);
    // Conservative culling distance: the closest hit's t padded by 16 ulps, so that a box
    // whose computed entry rounds just past a primitive's computed t is still opened.
    constexpr Real kPad = Real(1) + Real(32) * kMachineEps<Real>;
    std::int32_t t_cull_bits = std::bit_cast<std::int32_t>(ray.t_max * kPad);
    Simd<std::int32_t> t_cull_v = Simd<std::int32_t>{} + t_cull_bits;
    const BvhNode* const nodes = nodes_.data();
    // Without leaf memory a leaf "prefetches" the root, which is in cache.
    const char* const leaf_base = leaf_memory.base ? static_cast<const char*>(leaf_memory.base)
                                                   : reinterpret_cast<const char*>(nodes);
    const std::size_t leaf_stride = leaf_memory.base ? leaf_memory.stride : 0;
    auto prefetch_node = [&](NodeRef r) __attribute__((always_inline)) {
        prefetch_child(r, nodes, leaf_base, leaf_stride);
    };
    bool hit = false;
    NodeRef ref = 0;
    for (;;) {
        if (!is_leaf(ref)) {
#ifdef ARARAT_BVH_STATS
            bvh_stats().nodes.fetch_add(1, std::memory_order_relaxed);
#endif
            Simd<std::int32_t> t_entry;
            const BvhNode& n = nodes[ref];
            unsigned mask = intersect_children(n, nr, t_cull_v, t_entry);
            if (mask != 0) {
                const int first = std::countr_zero(mask);
                mask &= mask - 1;
                if (mask == 0) {  // one child: no stack traffic
                    ref = n.child[first];
                    prefetch_node(ref);
                    continue;
                }
                const int second = std::countr_zero(mask);
                mask &= mask - 1;
                if (mask == 0) {  // two children: push the farther, go to the nearer
                    NodeRef near = n.child[first], far = n.child[second];
                    std::int32_t d_far = t_entry[second];
                    if constexpr (Closest) {
                        if (t_entry[second] < t_entry[first]) {
                            std::swap(near, far);
                            d_far = t_entry[first];
                        }
                    }
                    prefetch_node(far);
                    prefetch_node(near);
                    stack[sp++] = entry(far, d_far);
                    ref = near;
                    continue;
                }
                const unsigned entered = mask | (1u << first) | (1u << second);
                if constexpr (Closest) {
                    // Three or more: sort in registers. Keys are the entry distances' bits with
                    // the slot in the low 3 bits (unique; a truncated distance only opens a box
                    // sooner), lanes not entered INT_MIN; a 19-comparator network (depth 6)
                    // sorts them decreasing, and all eight entries are written at the stack top
                    // (those past the entered count are overwritten later): farthest at the
                    // bottom, the nearest, the next node, just above the new top.
                    static_assert(kBvhWidth == 8, "the network and the 3 slot bits are for 8 children");
                    using I = Simd<std::int32_t>;
                    const I lane = {0, 1, 2, 3, 4, 5, 6, 7};
                    const I lane_bit = {1, 2, 4, 8, 16, 32, 64, 128};
                    const I in = (lane_bit & std::int32_t(entered)) != 0;
                    I k = in ? ((t_entry & ~7) | lane) : I{} + std::numeric_limits<std::int32_t>::min();
                    // Compare-exchange of lanes i < j paired by the permutation: i takes the max.
                    auto layer = [&](const I p, const I take_max) __attribute__((always_inline)) {
                        k = take_max ? (k > p ? k : p) : (k > p ? p : k);
                    };
                    layer(shuffle<2, 3, 0, 1, 6, 7, 4, 5>(k), I{-1, -1, 0, 0, -1, -1, 0, 0});
                    layer(shuffle<4, 5, 6, 7, 0, 1, 2, 3>(k), I{-1, -1, -1, -1, 0, 0, 0, 0});
                    layer(shuffle<1, 0, 3, 2, 5, 4, 7, 6>(k), I{-1, 0, -1, 0, -1, 0, -1, 0});
                    layer(shuffle<0, 1, 4, 5, 2, 3, 6, 7>(k), I{0, 0, -1, -1, 0, 0, 0, 0});
                    layer(shuffle<0, 4, 2, 6, 1, 5, 3, 7>(k), I{0, -1, 0, -1, 0, 0, 0, 0});
                    layer(shuffle<0, 2, 1, 4, 3, 6, 5, 7>(k), I{0, -1, 0, -1, 0, -1, 0, 0});
                    using U = Simd<std::uint32_t>;
                    U children;
                    std::memcpy(&children, n.child, sizeof children);
                    const U refs = permute(children, U(k & 7));
                    const U dist = U(k & ~7);
                    // Entries are (dist << 32 | ref): in memory ref, dist, ref, dist, ...
                    const U e_lo = shuffle2<0, 8, 1, 9, 2, 10, 3, 11>(refs, dist);
                    const U e_hi = shuffle2<4, 12, 5, 13, 6, 14, 7, 15>(refs, dist);
                    static_assert(std::endian::native == std::endian::little, "entry layout");
                    std::memcpy(stack + sp, &e_lo, sizeof e_lo);
                    std::memcpy(stack + sp + 4, &e_hi, sizeof e_hi);
                    for (unsigned m = entered; m != 0; m &= m - 1) prefetch_node(n.child[std::countr_zero(m)]);
                    sp += std::popcount(entered) - 1;
                    ref = NodeRef(stack[sp]);
                    continue;
                } else {
                    // Any hit: push them all in slot order and go to the last.
                    for (unsigned m = entered; m != 0; m &= m - 1) {
                        const int i = std::countr_zero(m);
                        prefetch_node(n.child[i]);
                        stack[sp++] = entry(n.child[i], t_entry[i]);
                    }
                }
                ref = NodeRef(stack[--sp]);
                continue;
            }
        } else {
            const std::uint32_t count = leaf_count(ref);
#ifdef ARARAT_BVH_STATS
            bvh_stats().leaves.fetch_add(1, std::memory_order_relaxed);
            bvh_stats().prims.fetch_add(count, std::memory_order_relaxed);
#endif
            if (count != 0 && leaf(leaf_first(ref), count, ray)) {
                if constexpr (!Closest) return true;
                hit = true;
                t_cull_bits = std::bit_cast<std::int32_t>(ray.t_max * kPad);
                t_cull_v = Simd<std::int32_t>{} + t_cull_bits;
            }
        }
        // Pop the next candidate that may still hold a closer hit.
        for (;;) {
            if (sp == 0) return hit;
            const Entry e = stack[--sp];
            if (!Closest || dist_of(e) <= t_cull_bits) {
                ref = NodeRef(e);
                break;
            }
        }
    }
}

}  // namespace ararat::accel
