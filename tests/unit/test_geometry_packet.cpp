// Packet (4-lane) triangle test against the scalar watertight test it must reproduce bit for bit.
#include <array>
#include <bit>
#include <cstdint>
#include <cstring>
#include <vector>

#include "ararat/core/rng.hpp"
#include "ararat/geometry/triangle.hpp"
#include "ararat/geometry/triangle_packet.hpp"
#include "catch.hpp"

using namespace ararat;

namespace {

struct Ref {
    int index = -1;
    PrimHit hit;
};

/// Triangles one after another, t_max lowered after each hit (what a leaf loop does).
Ref sequential(const Triangle* tris, int count, Ray r) {
    const Triangle::RayShear rs(r);
    Ref out;
    for (int i = 0; i < count; ++i) {
        PrimHit h;
        if (tris[i].intersect(r, rs, h)) {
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

struct Tally {
    std::size_t rays = 0, hits = 0, mismatches = 0;
    void check(const Triangle* tris, int count, const Ray& r) {
        ++rays;
        const Ref want = sequential(tris, count, r);
        PrimHit got;
        const int lane = intersect_packet(tris, count, r, Triangle::RayShear(r), got);
        bool ok = lane == want.index;
        if (ok && lane >= 0) {
            ++hits;
            ok = same_bits(got.t, want.hit.t) && same_bits(got.b0, want.hit.b0) &&
                 same_bits(got.b1, want.hit.b1);
        }
        ok = ok && occluded_packet(tris, count, r, Triangle::RayShear(r)) == (want.index >= 0);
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
                            any |= intersect_packet(&mesh[first], 4, r, Triangle::RayShear(r), h) >= 0;
                        }
                    }
                leaks += !any;
            }
    CHECK(leaks == 0);
    CHECK(tally.mismatches == 0);
    CHECK(tally.hits > 100);
}
