// Packet (4-lane) triangle and disc tests against the scalar tests they must reproduce bit for bit.
#include <array>
#include <cmath>
#include <bit>
#include <cstdint>
#include <cstring>
#include <type_traits>
#include <vector>

#include "ararat/core/frame.hpp"
#include "ararat/core/rng.hpp"
#include "ararat/geometry/triangle.hpp"
#include "ararat/geometry/packet.hpp"
#include "catch.hpp"

using namespace ararat;

namespace {

struct Ref {
    int index = -1;
    PrimHit hit;
};

/// Primitives one after another with the scalar test, t_max lowered after each hit (what a
/// leaf loop does).
template <class Prim>
Ref sequential(const Prim* prims, int count, Ray r) {
    Ref out;
    for (int i = 0; i < count; ++i) {
        PrimHit h;
        if (prims[i].intersect(r, h)) {
            out.index = i;
            out.hit = h;
            r.t_max = h.t;
        }
    }
    return out;
}

bool same_bits(Real a, Real b) { return std::memcmp(&a, &b, sizeof a) == 0; }

Vec3r uniform_in(RngStream& g, Real lo, Real hi) {
    return {lo + (hi - lo) * Real(g.next_double()), lo + (hi - lo) * Real(g.next_double()),
            lo + (hi - lo) * Real(g.next_double())};
}

constexpr std::uint32_t kFirstItem = 100;

struct Tally {
    std::size_t rays = 0, hits = 0, mismatches = 0;
    /// One packet of prims[0 .. count) against the scalar loop: same lane, item, t and
    /// barycentrics (bit for bit), and the same occlusion answer.
    template <class Prim>
    void check(const Prim* prims, int count, const Ray& r) {
        constexpr bool tri = std::is_same_v<Prim, Triangle>;
        using Block = std::conditional_t<tri, TriangleBlock, DiscBlock>;
        using PacketRay = std::conditional_t<tri, TrianglePacketRay, DiscPacketRay>;
        ++rays;
        const Ref want = sequential(prims, count, r);
        const Block b = Block::make(prims, kFirstItem, count);
        PrimHit got;
        const int lane = intersect_block(b, count, r, PacketRay(r), got);
        bool ok = lane == want.index && (lane < 0 || b.item[lane] == kFirstItem + std::uint32_t(lane));
        if (ok && lane >= 0) {
            ++hits;
            ok = same_bits(got.t, want.hit.t) && same_bits(got.b0, want.hit.b0) &&
                 same_bits(got.b1, want.hit.b1);
        }
        ok = ok && occluded_block(b, count, r, PacketRay(r)) == (want.index >= 0);
        if (!ok) {
            if (mismatches < 5)
                UNSCOPED_INFO("count " << count << " org " << r.org.x << ' ' << r.org.y << ' ' << r.org.z
                                       << " dir " << r.dir.x << ' ' << r.dir.y << ' ' << r.dir.z
                                       << " lane " << lane << " want " << want.index);
            ++mismatches;
        }
    }
};

}  // namespace

TEST_CASE("triangle packet: random triangles and rays, bit-identical to the scalar test", "[geometry]") {
    RngStream g(17, 3, 0, 0);
    Tally tally;
    for (int trial = 0; trial < 200000; ++trial) {
        const int count = 1 + trial % 4;
        std::array<Triangle, 4> tris;
        for (int i = 0; i < count; ++i)
            tris[std::size_t(i)] = {uniform_in(g, -1, 1), uniform_in(g, -1, 1), uniform_in(g, -1, 1), 0};
        // Occasionally a duplicate (equal t: the earliest must win) or a shared edge.
        if (count > 1 && trial % 7 == 0) tris[std::size_t(count - 1)] = tris[0];
        if (count > 1 && trial % 11 == 0) tris[1] = {tris[0].v1, tris[0].v0, uniform_in(g, -1, 1), 0};
        Ray r;
        r.org = uniform_in(g, -3, 3);
        // aim at a vertex, an edge point or an interior point of one triangle
        const Triangle& aim = tris[std::size_t(g.next_double() * count) % std::size_t(count)];
        const Real a = Real(g.next_double()), b = Real(g.next_double());
        Vec3r target;
        switch (trial % 3) {
            case 0: target = aim.v1; break;
            case 1: target = aim.v0 + (aim.v2 - aim.v0) * a; break;
            default: target = aim.v0 + (aim.v1 - aim.v0) * (a * (1 - b)) + (aim.v2 - aim.v0) * b; break;
        }
        r.dir = target - r.org;
        if (trial % 5 == 0) r.t_max = Real(0.7 + 0.5 * g.next_double());  // some hits beyond t_max
        if (trial % 13 == 0) r.t_min = Real(0.9);
        tally.check(tris.data(), count, r);
    }
    INFO("hits " << tally.hits << " of " << tally.rays);
    CHECK(tally.hits > tally.rays / 2);
    CHECK(tally.mismatches == 0);
}

TEST_CASE("triangle packet: grid mesh hit exactly at vertices and edges is watertight and identical",
          "[geometry]") {
    // Unit-grid triangles (integer coordinates), rays straight down and slanted through grid
    // vertices and edge midpoints: edge functions are exactly zero, the lanes take the exact
    // double-precision path of Woop et al.
    std::vector<Triangle> mesh;
    for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j) {
            const Vec3r p00(Real(i), Real(j), 0), p10(Real(i + 1), Real(j), 0), p01(Real(i), Real(j + 1), 0),
                p11(Real(i + 1), Real(j + 1), 0);
            mesh.push_back({p00, p10, p11, 0});
            mesh.push_back({p00, p11, p01, 0});
        }
    Tally tally;
    std::size_t leaks = 0;
    for (int x2 = 1; x2 < 8; ++x2)
        for (int y2 = 1; y2 < 8; ++y2)
            for (const Vec3r dir : {Vec3r(0, 0, -1), Vec3r(Real(0.25), Real(-0.5), -1), Vec3r(-1, -1, -1)}) {
                const Vec3r target(Real(0.5) * Real(x2), Real(0.5) * Real(y2), 0);
                const Ray r{target - dir * Real(3), dir};
                bool any = false;
                for (std::size_t first = 0; first + 4 <= mesh.size(); first += 4)
                    for (int count = 1; count <= 4; ++count) {
                        tally.check(&mesh[first], count, r);
                        if (count == 4) {
                            PrimHit h;
                            any |= intersect_block(TriangleBlock::make(&mesh[first], 0, 4), 4, r,
                                                   TrianglePacketRay(r), h) >= 0;
                        }
                    }
                leaks += !any;
            }
    CHECK(leaks == 0);
    CHECK(tally.mismatches == 0);
    CHECK(tally.hits > 100);
}

TEST_CASE("disc packet: random discs and rays, bit-identical to the scalar test", "[geometry]") {
    RngStream g(19, 5, 0, 0);
    Tally tally;
    for (int trial = 0; trial < 200000; ++trial) {
        const int count = 1 + trial % 4;
        std::array<Disc, 4> discs;
        for (int i = 0; i < count; ++i) {
            Vec3r n = uniform_in(g, -1, 1);
            if (trial % 17 == 0) n = {0, 0, 1};  // horizontal: rays in the plane, dn == 0
            discs[std::size_t(i)] = Disc::make(uniform_in(g, -1, 1), n, Real(0.05 + 0.5 * g.next_double()));
        }
        if (count > 1 && trial % 7 == 0) discs[std::size_t(count - 1)] = discs[0];  // equal t
        Ray r;
        r.org = uniform_in(g, -3, 3);
        const Disc& aim = discs[std::size_t(g.next_double() * count) % std::size_t(count)];
        const Frame<Real> f = Frame<Real>::from_normal(aim.normal);
        const Real a = Real(2 * kPi * g.next_double()), rho = aim.radius * Real(1.2 * g.next_double());
        r.dir = aim.centre + (f.s * std::cos(a) + f.t * std::sin(a)) * rho - r.org;  // some past the rim
        if (trial % 17 == 0) {
            r.org.z = aim.centre.z;  // in the disc's plane
            r.dir.z = 0;
        }
        if (trial % 5 == 0) r.t_max = Real(0.7 + 0.5 * g.next_double());
        if (trial % 13 == 0) r.t_min = Real(0.9);
        tally.check(discs.data(), count, r);
    }
    INFO("hits " << tally.hits << " of " << tally.rays);
    CHECK(tally.hits > tally.rays / 3);
    CHECK(tally.mismatches == 0);
}

TEST_CASE("triangles: a hit whose float t lies within its float error bound is decided again in double",
          "[geometry][packet]") {
    // A 2e5 m triangle around a ray that starts 5e-5 m above it and descends at 1e-3: the true
    // hit is at t = 0.05 in the middle of the triangle, but the float bound (~1e-6 x 1e5 m) is
    // larger than t, so the float test alone (pbrt's step 5) would reject it: a leak.
    const Triangle tri{{-1e5f, -1.0f, 0.0f}, {1e5f, -1.0f, 0.0f}, {0.0f, 1.0f, 0.0f}, 0};
    const double h = 5e-5, s = 1e-3;
    Ray r;
    r.org = {0.0f, 0.0f, Real(h)};
    r.dir = Vec3r(normalize(Vec3d{1, 0, -s}));
    r.t_min = 0;
    r.t_max = 1e30f;
    const double t_true = (double(r.org.z) / -double(r.dir.z));  // z = 0 plane
    PrimHit hit;
    REQUIRE(tri.intersect(r, hit));
    CHECK(double(hit.t) == Approx(t_true).epsilon(1e-5));
    // the packet test agrees, lane for lane, with other triangles around it
    std::vector<Triangle> four{Triangle{{5, 5, 5}, {6, 5, 5}, {5, 6, 5}, 0}, tri,
                               Triangle{{-5, 5, 5}, {-6, 5, 5}, {-5, 6, 5}, 0}, Triangle{{5, -5, 5}, {6, -5, 5}, {5, -6, 5}, 0}};
    PrimHit got;
    const int lane = intersect_block(TriangleBlock::make(four.data(), 0, 4), 4, r, TrianglePacketRay(r), got);
    CHECK(lane == 1);
    CHECK(got.t == hit.t);
    // and a ray leaving the plane upwards still misses it (the double bound keeps t > 0 honest)
    Ray up = r;
    up.dir = Vec3r(normalize(Vec3d{1, 0, s}));
    CHECK_FALSE(tri.intersect(up, hit));
    CHECK(intersect_block(TriangleBlock::make(four.data(), 0, 4), 4, up, TrianglePacketRay(up), got) == -1);
}
