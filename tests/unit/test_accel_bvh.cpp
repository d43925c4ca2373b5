// Bvh (accel/bvh.hpp) against brute force, on its own small primitives (the hierarchy only sees
// boxes): closest hits identical (same primitive, same t), any-hit consistent with closest hit,
// for random rays and the hard cases (axis-parallel, zero direction components, origins on box
// faces and inside boxes), degenerate inputs (identical boxes, flat boxes, one box, none).
#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>

#include <algorithm>
#include <stdexcept>
#include <cmath>
#include <cstring>
#include <span>
#include <vector>

#include "test_accel_util.hpp"
#include "ararat/accel/bvh.hpp"
#include "catch.hpp"

using namespace ararat;
using namespace ararat::accel_test;

namespace {

/// Test primitive set: spheres and discs (the geometry headers' real primitives).
struct Prims {
    std::vector<Sphere> spheres;
    std::vector<Disc> discs;
    std::size_t size() const { return spheres.size() + discs.size(); }
    std::vector<Bbox3<Real>> boxes() const {
        std::vector<Bbox3<Real>> b;
        for (const auto& s : spheres) b.push_back(s.bounds());
        for (const auto& d : discs) b.push_back(d.bounds());
        return b;
    }
    bool hit(std::uint32_t i, const Ray& r, PrimHit& h) const {
        return i < spheres.size() ? spheres[i].intersect(r, h) : discs[i - spheres.size()].intersect(r, h);
    }
};

Prims random_prims(std::size_t n_spheres, std::size_t n_discs, std::uint64_t seed, double extent,
                   bool axis_aligned_discs = false) {
    RngStream rng(seed, 0, 0, 0);
    Prims p;
    for (std::size_t i = 0; i < n_spheres; ++i) {
        const Vec3r c(Real(rng.next_double() * extent), Real(rng.next_double() * extent),
                      Real(rng.next_double() * extent));
        p.spheres.push_back(Sphere{c, Real(0.01 + 0.05 * rng.next_double() * extent), 0});
    }
    for (std::size_t i = 0; i < n_discs; ++i) {
        const Vec3r c(Real(rng.next_double() * extent), Real(rng.next_double() * extent),
                      Real(rng.next_double() * extent));
        Vec3r nrm = axis_aligned_discs ? Vec3r(0, 0, 1) : Vec3r(random_unit(rng));
        p.discs.push_back(Disc::make(c, nrm, Real(0.005 + 0.04 * rng.next_double() * extent)));
    }
    return p;
}

/// Compare Bvh traversal with brute force for rays; returns the number of mismatches.
struct Compare {
    std::size_t rays = 0, hits = 0, mismatches = 0, any_mismatches = 0;
};

Compare compare(const Prims& p, const accel::Bvh& bvh, const std::vector<Ray>& rays) {
    Compare c;
    for (const Ray& r0 : rays) {
        // brute force
        Ray rb = r0;
        std::uint32_t best = kNoHit;
        for (std::uint32_t i = 0; i < p.size(); ++i) {
            PrimHit h;
            if (p.hit(i, rb, h)) { rb.t_max = h.t; best = i; }
        }
        Ray rt = r0;
        std::uint32_t got = kNoHit;
        const bool any = bvh.intersect(rt, [&](std::uint32_t i, Ray& r) {
            PrimHit h;
            if (!p.hit(i, r, h)) return false;
            r.t_max = h.t;
            got = i;
            return true;
        });
        ++c.rays;
        if (best != kNoHit) ++c.hits;
        // Same t exactly; same primitive unless two primitives tie at exactly that t.
        bool same = (best == kNoHit) == (got == kNoHit) && any == (got != kNoHit);
        if (same && best != kNoHit) {
            same = rt.t_max == rb.t_max;
            if (same && got != best) {
                PrimHit h1, h2;
                Ray q = r0;
                same = p.hit(got, q, h1) && p.hit(best, q, h2) && h1.t == h2.t;
            }
        }
        if (!same) {
            if (c.mismatches < 5)
                UNSCOPED_INFO("mismatch: org " << r0.org.x << ' ' << r0.org.y << ' ' << r0.org.z << " dir "
                                               << r0.dir.x << ' ' << r0.dir.y << ' ' << r0.dir.z << " brute "
                                               << best << " t " << rb.t_max << " bvh " << got << " t "
                                               << rt.t_max);
            ++c.mismatches;
        }
        const bool occ = bvh.occluded(r0, [&](std::uint32_t i, const Ray& r) {
            PrimHit h;
            return p.hit(i, r, h);
        });
        if (occ != (best != kNoHit)) ++c.any_mismatches;
        // Segment shorter than the closest hit: nothing may be reported.
        if (best != kNoHit) {
            Ray rs = r0;
            rs.t_max = rb.t_max;  // hits must have t < t_max
            if (bvh.occluded(rs, [&](std::uint32_t i, const Ray& r) {
                    PrimHit h;
                    return p.hit(i, r, h);
                }))
                ++c.any_mismatches;
        }
    }
    return c;
}

}  // namespace

TEST_CASE("bvh: closest and any hit equal brute force on random spheres and discs", "[accel]") {
    const Prims p = random_prims(800, 1500, 7, 10.0);
    const auto boxes = p.boxes();
    const accel::Bvh bvh = accel::Bvh::build(boxes);
    REQUIRE(bvh.primitive_count() == p.size());
    const auto rays = hard_rays(boxes, bounds_of(boxes), 100000, 11);
    const Compare c = compare(p, bvh, rays);
    INFO("rays " << c.rays << " hits " << c.hits);
    CHECK(c.hits > c.rays / 10);        // the test sees many hits
    CHECK(c.hits < c.rays * 95 / 100);  // and many misses
    CHECK(c.mismatches == 0);
    CHECK(c.any_mismatches == 0);
}

TEST_CASE("bvh: leaves of several primitives, few bins", "[accel]") {
    const Prims p = random_prims(500, 1500, 8, 5.0);
    const auto boxes = p.boxes();
    accel::BvhBuildOptions o;
    o.max_leaf_size = 4;
    o.bin_count = 4;
    const accel::Bvh bvh = accel::Bvh::build(boxes, o);
    std::size_t in_leaves = 0;
    for (const auto& n : bvh.nodes())
        for (auto ref : n.child)
            if (accel::is_leaf(ref)) {
                CHECK(accel::leaf_count(ref) <= 4);
                in_leaves += accel::leaf_count(ref);
            }
    CHECK(in_leaves == p.size());
    const Compare c = compare(p, bvh, hard_rays(boxes, bounds_of(boxes), 20000, 12));
    CHECK(c.mismatches == 0);
    CHECK(c.any_mismatches == 0);
}

TEST_CASE("bvh: kinds keep leaves homogeneous and single kinds alone", "[accel]") {
    // Spheres and discs with kinds 0, 1 and a single kind spread over them (so that most
    // SAH leaves would mix them); every leaf must hold one kind, single kinds one box each,
    // every box exactly once, and hits must still equal brute force.
    const Prims p = random_prims(900, 2100, 21, 5.0);
    const auto boxes = p.boxes();
    std::vector<std::uint8_t> kinds(boxes.size());
    for (std::size_t i = 0; i < kinds.size(); ++i)
        kinds[i] = i % 7 == 3 ? accel::detail::kSingleKind : std::uint8_t((i * 2654435761u >> 7) & 1u);
    accel::BvhBuildOptions o;
    o.max_leaf_size = 4;
    o.leaf_block = 4;
    const accel::Bvh bvh = accel::Bvh::build(boxes, o, accel::SerialExecutor{}, kinds);
    std::vector<int> seen(boxes.size(), 0);
    std::size_t leaves = 0, multi = 0, mixed = 0, lonely = 0;
    for (const auto& n : bvh.nodes())
        for (auto ref : n.child) {
            if (!accel::is_leaf(ref) || accel::leaf_count(ref) == 0) continue;
            ++leaves;
            const auto first = accel::leaf_first(ref), count = accel::leaf_count(ref);
            multi += count > 1;
            const std::uint8_t k = kinds[bvh.primitive_indices()[first]];
            for (std::uint32_t j = 0; j < count; ++j) {
                const std::uint32_t item = bvh.primitive_indices()[first + j];
                ++seen[item];
                mixed += kinds[item] != k;
            }
            lonely += (k & accel::detail::kSingleKind) != 0 && count != 1;
        }
    CHECK(leaves > 0);
    CHECK(multi > 100);  // packets still form
    CHECK(mixed == 0);
    CHECK(lonely == 0);
    CHECK(std::count(seen.begin(), seen.end(), 1) == std::ptrdiff_t(boxes.size()));
    CHECK(bvh.depth() <= accel::Bvh::kMaxDepth);
    const Compare c = compare(p, bvh, hard_rays(boxes, bounds_of(boxes), 20000, 13));
    CHECK(c.mismatches == 0);
    CHECK(c.any_mismatches == 0);
    // Same tree for the parallel executor (determinism), and a wrong-sized kinds span throws.
    const accel::Bvh par = accel::Bvh::build(boxes, o, TbbExecutor{}, kinds);
    CHECK(par.node_count() == bvh.node_count());
    CHECK(std::equal(par.primitive_indices().begin(), par.primitive_indices().end(),
                     bvh.primitive_indices().begin(), bvh.primitive_indices().end()));
    // One kind everywhere builds exactly the tree of no kinds (single-kind scenes unchanged).
    const std::vector<std::uint8_t> zeros(boxes.size(), 0);
    const accel::Bvh plain = accel::Bvh::build(boxes, o), zero = accel::Bvh::build(boxes, o, accel::SerialExecutor{}, zeros);
    REQUIRE(plain.node_count() == zero.node_count());
    CHECK(std::memcmp(plain.nodes().data(), zero.nodes().data(), plain.node_count() * sizeof(accel::BvhNode)) == 0);
    CHECK(std::equal(plain.primitive_indices().begin(), plain.primitive_indices().end(),
                     zero.primitive_indices().begin(), zero.primitive_indices().end()));
    const std::vector<std::uint8_t> short_kinds(boxes.size() - 1, 0);
    CHECK_THROWS_AS(accel::Bvh::build(boxes, o, accel::SerialExecutor{}, short_kinds), std::invalid_argument);
}

namespace {
/// Union of the primitive boxes below ref; CHECKs on the way that every slot box (as
/// traversal reads it) contains the exact boxes below it.
Bbox3<Real> check_subtree(const accel::Bvh& bvh, std::span<const Bbox3<Real>> boxes,
                          accel::NodeRef ref, std::size_t& bad) {
    Bbox3<Real> u;
    if (accel::is_leaf(ref)) {
        for (std::uint32_t i = 0; i < accel::leaf_count(ref); ++i)
            u.extend(boxes[bvh.primitive_indices()[accel::leaf_first(ref) + i]]);
        return u;
    }
    const accel::BvhNode& n = bvh.nodes()[ref];
    for (int s = 0; s < accel::kBvhWidth; ++s) {
        if (n.child[s] == accel::kEmptySlot) continue;
        const Bbox3<Real> below = check_subtree(bvh, boxes, n.child[s], bad);
        const Bbox3<Real> q = n.box(s);
        for (int a = 0; a < 3; ++a)
            if (!(q.lo[a] <= below.lo[a] && q.hi[a] >= below.hi[a])) ++bad;
        u.extend(below);
    }
    return u;
}
}  // namespace

TEST_CASE("bvh: slot boxes contain every box below them", "[accel]") {
    for (double extent : {1e-3, 5.0, 4e5}) {  // millimetre to UTM-sized coordinates
        Prims p = random_prims(3000, 3000, 31, extent);
        if (extent > 1e5)  // far from the origin, small primitives: any rounding would matter
            for (auto& d : p.discs) d.radius = Real(1e-2);
        const auto boxes = p.boxes();
        accel::BvhBuildOptions o;
        o.max_leaf_size = 2;
        const accel::Bvh bvh = accel::Bvh::build(boxes, o);
        std::size_t bad = 0;
        check_subtree(bvh, boxes, 0, bad);
        INFO("extent " << extent);
        CHECK(bad == 0);
        CHECK(sizeof(accel::BvhNode) % 64 == 0);  // whole cache lines
    }
}

TEST_CASE("bvh: flat axis-aligned boxes and rays in their planes", "[accel]") {
    // Horizontal discs: boxes of zero thickness in z; rays along x/y at exactly a disc's z.
    Prims p = random_prims(0, 2000, 9, 4.0, true);
    // put many discs on a few shared heights so rays can run exactly in their plane
    for (std::size_t i = 0; i < p.discs.size(); ++i) p.discs[i].centre.z = Real(0.5 * double(i % 4));
    const auto boxes = p.boxes();
    const accel::Bvh bvh = accel::Bvh::build(boxes);
    auto rays = hard_rays(boxes, bounds_of(boxes), 20000, 13);
    RngStream rng(99, 0, 0, 0);
    for (int i = 0; i < 5000; ++i) {
        Ray r;
        r.org = Vec3r(Real(rng.next_double() * 4), Real(rng.next_double() * 4), Real(0.5 * (i % 4)));
        const int k = i % 6;
        // in-plane (misses by the disc's convention), or vertical through the plane
        r.dir = k < 2 ? Vec3r(k ? Real(1) : Real(-1), 0, 0)
              : k < 4 ? Vec3r(0, k == 2 ? Real(1) : Real(-1), 0)
                      : Vec3r(0, 0, k == 4 ? Real(1) : Real(-1));
        r.org.z += k >= 4 ? (k == 4 ? Real(-1) : Real(1)) : Real(0);
        rays.push_back(r);
    }
    const Compare c = compare(p, bvh, rays);
    CHECK(c.hits > 1000);
    CHECK(c.mismatches == 0);
    CHECK(c.any_mismatches == 0);
}

TEST_CASE("bvh: identical boxes, a single box, no boxes, invalid boxes", "[accel]") {
    Prims p;
    for (int i = 0; i < 3000; ++i) p.spheres.push_back(Sphere{Vec3r(1, 2, 3), Real(0.5), 0});
    auto boxes = p.boxes();
    const accel::Bvh bvh = accel::Bvh::build(boxes);
    CHECK(bvh.depth() <= accel::Bvh::kMaxDepth);
    CHECK(bvh.primitive_count() == 3000);
    const Compare c = compare(p, bvh, hard_rays(boxes, bounds_of(boxes), 3000, 14));
    CHECK(c.mismatches == 0);
    CHECK(c.any_mismatches == 0);

    const accel::Bvh none = accel::Bvh::build(std::span<const Bbox3<Real>>{});
    Ray r{{0, 0, 0}, {1, 0, 0}};
    CHECK(!none.intersect(r, [](std::uint32_t, Ray&) { return true; }));
    CHECK(none.bounds().empty());
    CHECK(none.memory_bytes() == 0);

    std::vector<Bbox3<Real>> one{Bbox3<Real>({0, 0, 0}, {1, 1, 1})};
    const accel::Bvh b1 = accel::Bvh::build(one);
    Ray r1{{-1, 0.5f, 0.5f}, {1, 0, 0}};
    int calls = 0;
    CHECK(b1.intersect(r1, [&](std::uint32_t i, Ray& rr) { ++calls; rr.t_max = 1; return i == 0; }));
    CHECK(calls == 1);
    Ray r2{{-1, 2, 0.5f}, {1, 0, 0}};
    CHECK(!b1.occluded(r2, [](std::uint32_t, const Ray&) { return true; }));

    // empty and NaN boxes are left out
    std::vector<Bbox3<Real>> bad{Bbox3<Real>{}, Bbox3<Real>({0, 0, 0}, {1, 1, 1}),
                                 Bbox3<Real>({0, std::nanf(""), 0}, {1, 1, 1})};
    const accel::Bvh bb = accel::Bvh::build(bad);
    CHECK(bb.primitive_count() == 1);
    std::vector<std::uint32_t> seen;
    Ray r3{{0.5f, 0.5f, -1}, {0, 0, 1}};
    bb.intersect(r3, [&](std::uint32_t i, Ray&) { seen.push_back(i); return false; });
    CHECK(seen == std::vector<std::uint32_t>{1});
    // a NaN ray reports nothing
    Ray rn{{std::nanf(""), 0, 0}, {0, 0, 1}};
    CHECK(!b1.occluded(rn, [](std::uint32_t, const Ray&) { return true; }));
}

TEST_CASE("bvh: children visited in entry order, culled beyond the closest hit", "[accel]") {
    // A row of unit boxes along x; a ray along +x must see them in order and stop after the
    // first hit (the others start beyond it).
    std::vector<Bbox3<Real>> row;
    for (int i = 0; i < 200; ++i) row.push_back(Bbox3<Real>({Real(i), 0, 0}, {Real(i) + 0.5f, 1, 1}));
    // shuffle the input order
    std::vector<Bbox3<Real>> boxes(row.size());
    std::vector<int> at(row.size());
    for (std::size_t i = 0; i < row.size(); ++i) at[i] = int((i * 73) % row.size());
    for (std::size_t i = 0; i < row.size(); ++i) boxes[std::size_t(at[i])] = row[i];
    const accel::Bvh bvh = accel::Bvh::build(boxes);
    for (int dir : {1, -1}) {
        Ray r{{dir > 0 ? Real(-1) : Real(300), 0.5f, 0.5f}, {Real(dir), 0, 0}};
        std::vector<Real> entries;
        const bool hit = bvh.intersect(r, [&](std::uint32_t i, Ray& rr) {
            entries.push_back(dir > 0 ? boxes[i].lo.x : -boxes[i].hi.x);
            if (entries.size() < 3) return false;  // the first two boxes are "missed"
            rr.t_max = dir > 0 ? boxes[i].lo.x - rr.org.x : rr.org.x - boxes[i].hi.x;
            return true;
        });
        CHECK(hit);
        REQUIRE(entries.size() == 3);
        CHECK(std::is_sorted(entries.begin(), entries.end()));
        CHECK(entries[0] == (dir > 0 ? Real(0) : -Real(199.5)));
    }
}

TEST_CASE("bvh: parallel build gives the same tree as the serial build", "[accel]") {
    const Prims p = random_prims(20000, 20000, 21, 30.0);
    const auto boxes = p.boxes();
    accel::BvhBuildOptions o;
    o.parallel_threshold = 256;
    const accel::Bvh a = accel::Bvh::build(boxes, o);
    const accel::Bvh b = accel::Bvh::build(boxes, o, TbbExecutor{});
    REQUIRE(a.node_count() == b.node_count());
    bool same = true;
    for (std::size_t i = 0; i < a.node_count(); ++i)
        same = same && std::memcmp(&a.nodes()[i], &b.nodes()[i], sizeof(accel::BvhNode)) == 0;
    CHECK(same);
    CHECK(std::equal(a.primitive_indices().begin(), a.primitive_indices().end(),
                     b.primitive_indices().begin()));
    CHECK(a.bounds() == bounds_of(boxes));
    // fill: the greedy collapse (open the largest child) fills 4-wide nodes to ~75 % and
    // 8-wide ones to ~57 % on this input; a broken collapse (one child per node) would not
    std::size_t slots = 0;
    for (const auto& n : a.nodes())
        for (auto ref : n.child) slots += ref != accel::kEmptySlot;
    CHECK(double(slots) / double(a.node_count() * accel::kBvhWidth) > (accel::kBvhWidth == 4 ? 0.7 : 0.55));
}

TEST_CASE("bvh: renumbered leaves (packets) give the brute-force hits through the leaf queries", "[accel]") {
    const Prims p = random_prims(1500, 3000, 41, 6.0);
    const auto boxes = p.boxes();
    accel::BvhBuildOptions o;
    o.max_leaf_size = 4;
    o.leaf_block = 4;
    accel::Bvh bvh = accel::Bvh::build(boxes, o);
    // Payload k = the items of the k-th leaf renumbered, in the order renumber_leaves visits them.
    std::vector<std::vector<std::uint32_t>> payload;
    const auto items = bvh.primitive_indices();
    std::vector<std::uint32_t> copy(items.begin(), items.end());
    bvh.renumber_leaves([&](std::uint32_t first, std::uint32_t count) {
        payload.emplace_back(copy.begin() + first, copy.begin() + first + count);
        return std::uint32_t(payload.size() - 1);
    });
    CHECK(bvh.primitive_indices().empty());
    CHECK(bvh.primitive_count() == p.size());
    std::size_t in_payload = 0;
    for (const auto& v : payload) in_payload += v.size();
    CHECK(in_payload == p.size());
    std::size_t mismatches = 0, hits = 0;
    for (const Ray& r0 : hard_rays(boxes, bounds_of(boxes), 20000, 43)) {
        Ray rb = r0;
        bool brute = false;
        for (std::uint32_t i = 0; i < p.size(); ++i) {
            PrimHit h;
            if (p.hit(i, rb, h)) { rb.t_max = h.t; brute = true; }
        }
        Ray rt = r0;
        const bool found = bvh.intersect_leaves(rt, [&](std::uint32_t k, std::uint32_t count, Ray& r) {
            REQUIRE(count == payload[k].size());
            bool f = false;
            for (std::uint32_t i : payload[k]) {
                PrimHit h;
                if (p.hit(i, r, h)) { r.t_max = h.t; f = true; }
            }
            return f;
        });
        const bool occ = bvh.occluded_leaves(r0, [&](std::uint32_t k, std::uint32_t, const Ray& r) {
            for (std::uint32_t i : payload[k]) {
                PrimHit h;
                if (p.hit(i, r, h)) return true;
            }
            return false;
        });
        hits += brute;
        if (found != brute || (found && rt.t_max != rb.t_max) || occ != brute) ++mismatches;
    }
    CHECK(hits > 1000);
    CHECK(mismatches == 0);
}

TEST_CASE("bvh: the node test's assumption about the sign of the default NaN holds here", "[accel]") {
    // NodeRay: integer max/min are NaN-safe only if 0 * inf has the sign bit kNanSignBit says.
    volatile Real zero = 0, inf = kInf<Real>;
    const Real nan = zero * inf;
    REQUIRE(nan != nan);
    CHECK(std::signbit(nan) == accel::kNanSignBit);
    using V = accel::Simd<Real>;
    volatile Real z2 = 0;
    const V vz = V{} + z2, vinf = V{} + Real(inf);
    const V vn = vz * vinf;  // the vector unit the node test runs on
    for (int l = 0; l < accel::kBvhWidth; ++l) CHECK(std::signbit(vn[l]) == accel::kNanSignBit);
}
