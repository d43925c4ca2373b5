#pragma once
/// \file
/// Binned SAH construction of a binary hierarchy over boxes (Wald 2007, "On fast construction
/// of SAH-based bounding volume hierarchies"), then collapse to kBvhWidth-wide nodes (the
/// largest-area child is opened first, as Embree's BVH4 builders do). The builder sees boxes
/// and centres only (madmann91/bvh v2 style); Bvh::build is the public entry point.
#include <algorithm>
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include "ararat/accel/bvh_node.hpp"
#include "ararat/accel/executor.hpp"
#include "ararat/core/bbox.hpp"
#include "ararat/core/math.hpp"

namespace ararat::accel {

/// Build parameters (aggregate; every field has a default).
struct BvhBuildOptions {
    /// Largest number of primitives per leaf (1..15). With 1, every primitive's own box sits
    /// in a wide node, so the primitives of a leaf are visited in the order the ray enters
    /// their boxes (Kay-Kajiya ordering down to the primitive). 0 = automatic: SceneGeometry
    /// picks per prototype (packets of triangles or discs where it holds only one of them;
    /// Bvh::build itself treats 0 as 1).
    std::uint32_t max_leaf_size = 0;
    /// SAH bins per axis, all three axes tried (2..64).
    std::uint32_t bin_count = 16;
    /// SAH costs of visiting a node and of testing one primitive (relative).
    float traversal_cost = 1.0f;
    float intersection_cost = 1.0f;
    /// Primitives tested together by one packet test (1..max_leaf_size): the SAH charges a
    /// leaf of n primitives ceil(n / leaf_block) intersections (Embree's block cost for its
    /// 4-wide triangle leaves), so leaves fill up to whole packets.
    std::uint32_t leaf_block = 1;
    /// Subtrees with more primitives than this are built as parallel tasks.
    std::uint32_t parallel_threshold = 4096;
    /// Below this binary depth (clamped to 48) splits become object medians, which bounds the
    /// depth (and so the fixed traversal stack) whatever the input.
    std::uint32_t max_depth = 48;
};

namespace detail {

/// Kinds of boxes (Bvh::build's optional kinds): a leaf holds boxes of one kind only, and
/// boxes of a kind with this bit set get a leaf each.
inline constexpr std::uint8_t kSingleKind = 0x80;

/// A primitive reference during the build: its box, its index in the input span, its kind.
struct BuildRef {
    Vec3<Real> lo;
    std::uint32_t index;
    Vec3<Real> hi;
    std::uint32_t kind;
    Vec3<Real> centre2() const { return lo + hi; }  ///< twice the centre (saves a multiply)
};

struct BinaryNode {
    Bbox3<Real> box;
    std::uint32_t a = 0, b = 0;  ///< inner: left, right; leaf: first, count
    bool leaf = false;
};

/// Binary node indices are derived from the primitive ranges, so parallel tasks need no
/// shared allocator: the subtree over n primitives rooted at node k occupies [k, k + 2n - 1);
/// its left child (n_l primitives) is k + 1 and its right child k + 2 n_l.
template <class Exec>
class BinaryBuilder {
public:
    BinaryBuilder(std::vector<BuildRef>& refs, std::vector<BinaryNode>& nodes,
                  const BvhBuildOptions& o, const Exec& exec)
        : refs_(refs), nodes_(nodes), opt_(o), exec_(exec) {
        opt_.max_leaf_size = std::clamp<std::uint32_t>(opt_.max_leaf_size, 1, kMaxLeafSize);
        opt_.bin_count = std::clamp<std::uint32_t>(opt_.bin_count, 2, kMaxBins);
        opt_.leaf_block = std::clamp<std::uint32_t>(opt_.leaf_block, 1, opt_.max_leaf_size);
        opt_.max_depth = std::min<std::uint32_t>(opt_.max_depth, 48);
    }

    void build(std::uint32_t node, std::uint32_t begin, std::uint32_t end, const Bbox3<Real>& box,
               const Bbox3<Real>& cbox, std::uint32_t depth) {
        BinaryNode& nd = nodes_[node];
        nd.box = box;
        const std::uint32_t n = end - begin;
        // Step 1: choose a split (binned SAH, or an object median when the depth budget is
        // spent or all centres coincide); or make a leaf when that is cheaper.
        Split s;
        if (n > 1) s = depth < opt_.max_depth ? find_sah_split(begin, end, box, cbox) : Split{};
        std::uint32_t mid = 0;  // a split by kind, if a leaf is wanted but not allowed
        if (n <= opt_.max_leaf_size &&
            (n == 1 || !s.valid || s.cost >= opt_.intersection_cost * blocks(n))) {
            if (n == 1 || (mid = kind_split(begin, end)) == begin) {
                nd.leaf = true;
                nd.a = begin;
                nd.b = n;
                return;
            }
            if (mid == end) mid = 0;  // one single kind: split in space below
        }
        // Step 2: partition the references; compute child boxes.
        Bbox3<Real> lbox, rbox, lcbox, rcbox;
        if (mid != 0) {
            bounds_of(begin, mid, lbox, lcbox);
            bounds_of(mid, end, rbox, rcbox);
        } else if (s.valid) {
            const auto it = std::partition(refs_.begin() + begin, refs_.begin() + end,
                                           [&](const BuildRef& r) { return bin_of(r, s) < s.bin; });
            mid = std::uint32_t(it - refs_.begin());
            lbox = s.lbox; rbox = s.rbox; lcbox = s.lcbox; rcbox = s.rcbox;
        } else {
            mid = median_split(begin, end, cbox);
            bounds_of(begin, mid, lbox, lcbox);
            bounds_of(mid, end, rbox, rcbox);
        }
        const std::uint32_t left = node + 1, right = node + 2 * (mid - begin);
        nd.leaf = false;
        nd.a = left;
        nd.b = right;
        // Step 3: recurse, in parallel above the threshold.
        if (n > opt_.parallel_threshold) {
            exec_.parallel_invoke([&] { build(left, begin, mid, lbox, lcbox, depth + 1); },
                                  [&] { build(right, mid, end, rbox, rcbox, depth + 1); });
        } else {
            build(left, begin, mid, lbox, lcbox, depth + 1);
            build(right, mid, end, rbox, rcbox, depth + 1);
        }
    }

private:
    static constexpr std::uint32_t kMaxBins = 64;

    /// For a range that may become a leaf (n <= max_leaf_size): begin if it may (one kind, not
    /// a single kind unless n == 1); end if it holds several boxes of one single kind (to be
    /// split in space); otherwise the references are partitioned, the first's kind first, and
    /// the partition point is returned. (Ranges are short: <= 15 references.)
    std::uint32_t kind_split(std::uint32_t begin, std::uint32_t end) {
        const std::uint32_t k = refs_[begin].kind;
        bool mixed = false;
        for (std::uint32_t i = begin + 1; i < end; ++i) mixed |= refs_[i].kind != k;
        if (!mixed) return (k & kSingleKind) != 0 && end - begin > 1 ? end : begin;
        const auto it = std::partition(refs_.begin() + begin, refs_.begin() + end,
                                       [&](const BuildRef& r) { return r.kind == k; });
        return std::uint32_t(it - refs_.begin());
    }

    /// Packet tests needed for n primitives.
    float blocks(std::uint32_t n) const { return float((n + opt_.leaf_block - 1) / opt_.leaf_block); }

    struct Split {
        bool valid = false;
        int axis = 0;
        std::uint32_t bin = 0;
        Real cmin = 0, scale = 0;
        float cost = kInf<float>;
        Bbox3<Real> lbox, rbox, lcbox, rcbox;
    };

    std::uint32_t bin_of(const BuildRef& r, const Split& s) const {
        const Real c = r.centre2()[std::size_t(s.axis)];
        const auto k = std::int64_t((c - s.cmin) * s.scale);
        return std::uint32_t(std::clamp<std::int64_t>(k, 0, opt_.bin_count - 1));
    }

    Split find_sah_split(std::uint32_t begin, std::uint32_t end, const Bbox3<Real>& box,
                         const Bbox3<Real>& cbox) const {
        struct Bin {
            Bbox3<Real> box, cbox;
            std::uint32_t count = 0;
        };
        const std::uint32_t nb = opt_.bin_count;
        Bin bins[3][kMaxBins];
        Real scale[3];
        for (int a = 0; a < 3; ++a) {
            const Real ext = cbox.hi[std::size_t(a)] - cbox.lo[std::size_t(a)];
            scale[a] = ext > Real(0) ? Real(nb) * (Real(1) - Real(4) * kMachineEps<Real>) / ext : Real(0);
            if (!(scale[a] < kInf<Real>)) scale[a] = Real(0);  // denormal extent: not splittable
        }
        // Bin every centre on all three axes in one pass.
        for (std::uint32_t i = begin; i < end; ++i) {
            const BuildRef& r = refs_[i];
            const Vec3<Real> c = r.centre2();
            const Bbox3<Real> rb{r.lo, r.hi};
            for (int a = 0; a < 3; ++a) {
                const auto k = std::clamp<std::int64_t>(
                    std::int64_t((c[std::size_t(a)] - cbox.lo[std::size_t(a)]) * scale[a]), 0, nb - 1);
                Bin& b = bins[a][k];
                b.box.extend(rb);
                b.cbox.extend(c);
                ++b.count;
            }
        }
        // Sweep: cost of each plane between bins k-1 and k (Wald 2007, eq. 2), relative to the
        // parent's area, for the two children plus one traversal step.
        Split best;
        const float inv_area = 1.0f / float(std::max(box.half_area(), std::numeric_limits<Real>::min()));
        for (int a = 0; a < 3; ++a) {
            if (scale[a] == Real(0)) continue;
            float right_cost[kMaxBins];
            Bbox3<Real> acc;
            std::uint32_t cnt = 0;
            for (std::uint32_t k = nb - 1; k > 0; --k) {
                acc.extend(bins[a][k].box);
                cnt += bins[a][k].count;
                right_cost[k] = float(acc.half_area()) * blocks(cnt);
            }
            acc = {};
            cnt = 0;
            for (std::uint32_t k = 1; k < nb; ++k) {
                acc.extend(bins[a][k - 1].box);
                cnt += bins[a][k - 1].count;
                if (cnt == 0 || cnt == end - begin) continue;
                const float cost = opt_.traversal_cost + opt_.intersection_cost * inv_area *
                                                             (float(acc.half_area()) * blocks(cnt) + right_cost[k]);
                if (cost < best.cost) {
                    best.valid = true;
                    best.cost = cost;
                    best.axis = a;
                    best.bin = k;
                }
            }
        }
        if (!best.valid) return best;
        best.cmin = cbox.lo[std::size_t(best.axis)];
        best.scale = scale[best.axis];
        for (std::uint32_t k = 0; k < nb; ++k) {
            const Bin& b = bins[best.axis][k];
            if (k < best.bin) { best.lbox.extend(b.box); best.lcbox.extend(b.cbox); }
            else { best.rbox.extend(b.box); best.rcbox.extend(b.cbox); }
        }
        return best;
    }

    std::uint32_t median_split(std::uint32_t begin, std::uint32_t end, const Bbox3<Real>& cbox) {
        const std::uint32_t mid = begin + (end - begin) / 2;
        const int axis = max_dimension(cbox.diagonal());
        std::nth_element(refs_.begin() + begin, refs_.begin() + mid, refs_.begin() + end,
                         [&](const BuildRef& x, const BuildRef& y) {
                             const Real cx = x.centre2()[std::size_t(axis)], cy = y.centre2()[std::size_t(axis)];
                             return cx < cy || (cx == cy && x.index < y.index);
                         });
        return mid;
    }

    void bounds_of(std::uint32_t begin, std::uint32_t end, Bbox3<Real>& box, Bbox3<Real>& cbox) const {
        box = {};
        cbox = {};
        for (std::uint32_t i = begin; i < end; ++i) {
            box.extend(Bbox3<Real>{refs_[i].lo, refs_[i].hi});
            cbox.extend(refs_[i].centre2());
        }
    }

    std::vector<BuildRef>& refs_;
    std::vector<BinaryNode>& nodes_;
    BvhBuildOptions opt_;
    const Exec& exec_;
};

}  // namespace detail
}  // namespace ararat::accel
