// Numerical hard cases for the primitives (docs/validation.md): secondary rays leaving a surface
// via offset_ray_origin never re-hit it spuriously (checked against long-double references), a
// watertight tiled ground and a closed mesh never leak at vertices/edges (also far from the
// origin), grazing rays, very thin cylinders, very large spheres, far-from-origin primitives.
#include <cmath>
#include <cstdio>
#include <optional>
#include <vector>

#include "ararat/geometry/cylinder.hpp"
#include "ararat/geometry/disc.hpp"
#include "ararat/geometry/ellipsoid.hpp"
#include "ararat/geometry/plane.hpp"
#include "ararat/geometry/sphere.hpp"
#include "ararat/geometry/spheroid.hpp"
#include "ararat/geometry/surface.hpp"
#include "ararat/geometry/triangle.hpp"
#include "ararat/sensors/brf_sensor.hpp"
#include "catch.hpp"
#include "geometry_fixtures.hpp"

using namespace ararat;
using namespace ararat::test;

namespace {

struct ReStats {
    int primary = 0;        // primary hits used
    int primary_miss = 0;   // primary rays that missed (legitimately: the target is on the shape)
    int primary_bad = 0;    // primary t disagreeing with the reference
    int secondary = 0;      // secondary rays traced
    int wrong_side = 0;     // offset origin not on w's side (flat shapes)
    int mismatch = 0;       // secondary hit/miss or t disagreeing with the reference
    int ambiguous = 0;      // reference root within 1e-5 size of the origin (near-tangent)
};

// Random surface point sampler for each shape (uniform in its parameters).
SurfacePoint sample_point(const Sphere& s, RngStream& g) { return param(s, g.next_double(), g.next_double()); }
SurfacePoint sample_point(const Ellipsoid& s, RngStream& g) { return param(s, g.next_double(), g.next_double()); }
SurfacePoint sample_point(const Spheroid& s, RngStream& g) { return param(s, g.next_double(), g.next_double()); }
SurfacePoint sample_point(const Cylinder& c, RngStream& g) {
    if (c.capped && g.next_double() < 0.3) {
        const Vec2d q = sample_uniform_disc(g.next_double(), g.next_double());
        return param_cap(c, q.x, q.y, g.next_double() < 0.5);
    }
    return param(c, g.next_double(), g.next_double());
}
SurfacePoint sample_point(const Disc& d, RngStream& g) {
    const Vec2d q = sample_uniform_disc(g.next_double(), g.next_double());
    return param(d, q.x, q.y);
}
SurfacePoint sample_point(const Triangle& t, RngStream& g) {
    double u = g.next_double(), v = g.next_double();
    if (u + v > 1) u = 1 - u, v = 1 - v;
    return param(t, u, v);
}

template <class S>
constexpr bool is_flat = std::is_same_v<S, Disc> || std::is_same_v<S, Triangle> || std::is_same_v<S, Plane>;

// Shoot rays at random surface points from random directions; at each first hit, launch
// secondary rays (the exact retrace -dir first, then random directions on both sides) from
// offset_ray_origin and compare with the long-double reference of the same float ray.
template <class S>
ReStats reintersect(const S& s, double size, int n_points, int n_dirs, std::uint64_t seed) {
    RngStream g(seed, 1, 0, 0);
    ReStats st;
    const Vec3d anchor = Vec3d(s.bounds().center());
    for (int i = 0; i < n_points; ++i) {
        SurfacePoint sp;
        if constexpr (std::is_same_v<S, Plane>) {
            sp.p = Vec3d(s.point) + Vec3d(uniform(g, -size, size), uniform(g, -size, size), 0);
            sp.p = sp.p - normalize(Vec3d(s.normal)) * dot(sp.p - Vec3d(s.point), normalize(Vec3d(s.normal)));
            sp.n = normalize(Vec3d(s.normal));
        } else {
            sp = sample_point(s, g);
        }
        const Vec3d din = random_unit(g) * uniform(g, 0.5, 2.0);
        const Vec3d o = sp.p - din * (3.0 * size / length(din));
        const Ray r = make_ray(o, din);
        PrimHit h;
        if (!s.intersect(r, h)) {
            ++st.primary_miss;
            continue;
        }
        if constexpr (!is_flat<S>) {
            const auto ref = reference_hit(s, L3(r.org), L3(r.dir));
            if (!ref || std::abs(LD(h.t) - *ref) > 1e-6L * *ref + 1e-7L * LD(size)) {
                ++st.primary_bad;  // only a near-tangent (ill-conditioned) ray may land here
                continue;
            }
        }
        ++st.primary;
        const SurfaceRecord sr = s.surface(r, h);
        const Vec3d ng(sr.ng);
        for (int k = 0; k < 2 * n_dirs + 1; ++k) {
            Vec3r w;
            if (k == 0) w = -r.dir;  // exact retrace
            else w = Vec3r(random_dir_side(g, ng, k % 2 ? 1.0 : -1.0));
            const Vec3r o2 = offset_ray_origin(sr.p, sr.p_error, sr.ng, w);
            const Ray r2{o2, w, 0, kInf<Real>};
            PrimHit h2;
            const bool got = s.intersect(r2, h2);
            CHECK(got == s.occluded(r2));
            ++st.secondary;
            if constexpr (is_flat<S>) {
                Vec3L c, n;
                if constexpr (std::is_same_v<S, Triangle>) {
                    c = L3(s.v0);
                    n = L3(cross(Vec3d(s.v1) - Vec3d(s.v0), Vec3d(s.v2) - Vec3d(s.v0)));
                } else if constexpr (std::is_same_v<S, Disc>) {
                    c = L3(s.centre);
                    n = L3(s.normal);
                } else {
                    c = L3(s.point);
                    n = L3(s.normal);
                }
                if (!(plane_side(L3(o2), c, n) * dot(L3(w), n) > 0)) ++st.wrong_side;
                if (got) ++st.mismatch;  // a flat primitive can never be hit again
            } else {
                const auto ref = reference_hit(s, L3(o2), L3(w));
                const LD wl = std::sqrt(dot(L3(w), L3(w)));
                if (ref && *ref * wl < 1e-5L * LD(size)) {
                    ++st.ambiguous;
                    continue;
                }
                if (got != bool(ref)) ++st.mismatch;
                else if (got && std::abs(LD(h2.t) - *ref) > 1e-5L * *ref) ++st.mismatch;
            }
        }
        (void)anchor;
    }
    return st;
}

template <class S>
void check_reintersect(const char* name, const S& s, double size, int n_points = 150, int n_dirs = 6) {
    const ReStats st = reintersect(s, size, n_points, n_dirs, 1234);
    INFO(name << " size " << size << ": primary " << st.primary << " (bad " << st.primary_bad
              << ", miss " << st.primary_miss
              << "), secondary " << st.secondary << ", mismatch " << st.mismatch << ", wrong side "
              << st.wrong_side << ", ambiguous " << st.ambiguous);
    CHECK(st.primary > n_points / 4);
    CHECK(st.primary_bad <= 1);
    CHECK(st.mismatch == 0);
    CHECK(st.wrong_side == 0);
    CHECK(st.ambiguous <= st.secondary / 1000 + 1);
}

}  // namespace

TEST_CASE("secondary rays never re-hit the surface they leave (all primitives, scales, offsets)",
          "[geometry][robust]") {
    const Vec3d offsets[] = {{0, 0, 0}, {1000, -700, 300}};
    for (const Vec3d& off : offsets) {
        for (double sc : {1e-3, 1.0, 1e3}) {
            // at 1e3 m offsets, millimetre shapes are below float resolution: skip that combination
            if (off.x != 0 && sc < 1e-2) continue;
            auto at = [&](Vec3d v) { return Vec3r(off + v * sc); };
            const Real S = Real(sc);
            check_reintersect("sphere", Sphere{at({0.1, 0.2, -0.3}), 0.8f * S}, sc);
            check_reintersect("ellipsoid", Ellipsoid{at({0.1, 0.2, -0.3}), Vec3r{0.5f, 1, 0.3f} * S}, sc);
            check_reintersect("oblate spheroid", Spheroid{at({0, 0, 0}), at({0.3, 0.4, 1.2}), 1.5f * S}, sc);
            check_reintersect("prolate spheroid", Spheroid{at({0, 0, 0}), at({0.3, -0.4, 2.0}), 0.2f * S}, sc);
            check_reintersect("open cylinder", Cylinder{at({0, 0, 0}), at({0.2, 1, 0.5}), 0.2f * S, 0, false}, sc);
            check_reintersect("capped cylinder", Cylinder{at({0, 0, 0}), at({0.2, 1, 0.5}), 0.2f * S, 0, true}, sc);
            check_reintersect("disc", Disc::make(at({0.3, 0, 0}), {0.2f, -0.4f, 0.9f}, 0.5f * S), sc);
            check_reintersect("triangle", Triangle{at({0, 0, 0}), at({1, 0.1, 0.2}), at({0.2, 0.9, -0.3})}, sc);
            check_reintersect("plane", Plane::make(at({0, 0, 0}), {0.1f, 0.2f, 1}), sc);
        }
    }
}

TEST_CASE("secondary rays: very thin cylinders and very large spheres", "[geometry][robust]") {
    check_reintersect("thin cylinder r=1e-4", Cylinder{{0, 0, 0}, {0.1f, 0.2f, 1}, 1e-4f, 0, true}, 1e-4);
    check_reintersect("thin cylinder r=1e-4 at 10 m", Cylinder{{10, -10, 2}, {10.1f, -9.8f, 3}, 1e-4f, 0, false}, 1e-4);
    check_reintersect("sphere r=1e4", Sphere{{0, 0, -1e4f}, 1e4f}, 1e4);
    check_reintersect("sphere r=1e4 off-centre", Sphere{{3e3f, -2e3f, 5e3f}, 1e4f}, 1e4);
}

namespace {

// A tiled ground of n x n cells of size h at (x0, y0, z0), two triangles per cell sharing
// bit-identical vertices; rays aimed at `targets` from direction d. Returns the number of rays
// that hit no triangle (leaks) among the 5 x 5 cells around the target.
struct Ground {
    int n;
    std::vector<Vec3r> v;  // (n+1)^2 vertices
    std::vector<Triangle> tri;
    double x0, y0, h;
    Ground(int n_, double x0_, double y0_, double z0, double h_) : n(n_), x0(x0_), y0(y0_), h(h_) {
        for (int j = 0; j <= n; ++j)
            for (int i = 0; i <= n; ++i) v.push_back(Vec3r(Vec3d{x0 + i * h, y0 + j * h, z0}));
        for (int j = 0; j < n; ++j) {
            for (int i = 0; i < n; ++i) {
                const Vec3r a = v[j * (n + 1) + i], b = v[j * (n + 1) + i + 1];
                const Vec3r c = v[(j + 1) * (n + 1) + i + 1], d = v[(j + 1) * (n + 1) + i];
                // alternate the diagonal so that both orientations of shared edges occur
                if ((i + j) % 2) {
                    tri.push_back({a, b, c, 0});
                    tri.push_back({a, c, d, 0});
                } else {
                    tri.push_back({a, b, d, 0});
                    tri.push_back({b, c, d, 0});
                }
            }
        }
    }
    bool hit_near(const Ray& r, double tx, double ty) const {
        const int ci = int(std::floor((tx - x0) / h)), cj = int(std::floor((ty - y0) / h));
        for (int j = cj - 2; j <= cj + 2; ++j)
            for (int i = ci - 2; i <= ci + 2; ++i) {
                if (i < 0 || j < 0 || i >= n || j >= n) continue;
                PrimHit hh;
                if (tri[2 * (j * n + i)].intersect(r, hh) || tri[2 * (j * n + i) + 1].intersect(r, hh))
                    return true;
            }
        return false;
    }
};

struct LeakCount {
    long rays = 0, leaks = 0;
};

LeakCount ground_leaks(const Ground& g, const Vec3d& d, std::uint64_t seed) {
    LeakCount lc;
    RngStream rng(seed, 2, 0, 0);
    const double lo_x = g.x0 + 0.25 * g.h, hi_x = g.x0 + (g.n - 0.25) * g.h;
    const double lo_y = g.y0 + 0.25 * g.h, hi_y = g.y0 + (g.n - 0.25) * g.h;
    auto shoot = [&](const Vec3d& target) {
        // targets on the ground's outer border may legitimately be missed by oblique rays
        if (target.x < lo_x || target.x > hi_x || target.y < lo_y || target.y > hi_y) return;
        // origin 10 m before the target along d, rounded to float: for vertical d, x and y stay
        // exactly on the vertex / edge; for oblique d, within an ulp of it (the hard case)
        const Vec3d o = target - normalize(d) * 10.0;
        const Ray r = make_ray(o, d);
        ++lc.rays;
        if (!g.hit_near(r, target.x, target.y)) ++lc.leaks;
    };
    const int n = g.n;
    for (int j = 0; j <= n; ++j) {
        for (int i = 0; i <= n; ++i) {
            const Vec3d p(g.v[j * (n + 1) + i]);
            shoot(p);  // vertex
            if (i < n) shoot((p + Vec3d(g.v[j * (n + 1) + i + 1])) * 0.5);        // horizontal edge
            if (j < n) shoot((p + Vec3d(g.v[(j + 1) * (n + 1) + i])) * 0.5);      // vertical edge
            if (i < n && j < n) {
                const Vec3d q(g.v[(j + 1) * (n + 1) + i + 1]), q2(g.v[j * (n + 1) + i + 1]),
                    q3(g.v[(j + 1) * (n + 1) + i]);
                shoot((p + q) * 0.5);    // one diagonal
                shoot((q2 + q3) * 0.5);  // the other (an edge in half of the cells)
                shoot(p + (q - p) * Vec3d(rng.next_double(), rng.next_double(), 0));  // random
            }
        }
    }
    return lc;
}

}  // namespace

TEST_CASE("watertight: a tiled ground never leaks at vertices, edges or random points",
          "[geometry][robust]") {
    const Vec3d dirs[] = {{0, 0, -1}, {0.3, -0.2, -1}, {1, 0.3, -0.5}, {-0.7, 0.7, -0.01}};
    struct Case { double x0, y0, z0, h; };
    const Case cases[] = {{0, 0, 0, 1.0}, {-5, -5, 0.3, 0.1}, {1000, 1000, 12.5, 0.25}, {1000.3, -2000.7, 100, 0.013}};
    long total = 0, leaks = 0;
    for (const Case& c : cases) {
        const Ground g(100, c.x0, c.y0, c.z0, c.h);
        for (const Vec3d& d : dirs) {
            const LeakCount lc = ground_leaks(g, d, 7);
            INFO("grid at (" << c.x0 << ", " << c.y0 << ") h " << c.h << ", dir (" << d.x << ", " << d.y
                             << ", " << d.z << "): " << lc.leaks << " leaks of " << lc.rays);
            CHECK(lc.leaks == 0);
            total += lc.rays;
            leaks += lc.leaks;
        }
    }
    std::printf("[geometry] tiled ground: %ld leaks in %ld rays\n", leaks, total);
}

TEST_CASE("watertight: a closed cube mesh never leaks at vertices and edges", "[geometry][robust]") {
    for (const Vec3d off : {Vec3d{0, 0, 0}, Vec3d{1000, -1000, 500}}) {
        std::vector<Vec3r> v;
        for (int k = 0; k < 8; ++k)
            v.push_back(Vec3r(off + Vec3d{k & 1 ? 1.0 : -1.0, k & 2 ? 1.0 : -1.0, k & 4 ? 1.0 : -1.0} * 0.37));
        // 12 triangles, outward winding
        const int f[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                              {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
        std::vector<Triangle> tri;
        for (auto& t : f) tri.push_back({v[t[0]], v[t[1]], v[t[2]], 0});
        // outward winding check: every normal points away from the centre
        for (const Triangle& t : tri) {
            PrimHit hh;
            const Vec3d c = (Vec3d(t.v0) + Vec3d(t.v1) + Vec3d(t.v2)) / 3.0;
            const Ray r = make_ray(off, c - off);
            REQUIRE(t.intersect(r, hh));
            CHECK(dot(Vec3d(t.surface(r, hh).ng), c - off) > 0);
        }
        std::vector<Vec3d> targets;
        for (int a = 0; a < 8; ++a) {
            targets.push_back(Vec3d(v[a]));
            for (int b = a + 1; b < 8; ++b) targets.push_back((Vec3d(v[a]) + Vec3d(v[b])) * 0.5);
        }
        RngStream rng(3, 3, 0, 0);
        long rays = 0, leaks = 0;
        for (const Vec3d& tg : targets) {
            for (int k = 0; k < 400; ++k) {
                // aim from outside through the target towards a random interior point
                const Vec3d inner = off + Vec3d{uniform(rng, -0.3, 0.3), uniform(rng, -0.3, 0.3),
                                                uniform(rng, -0.3, 0.3)};
                const Vec3d d = inner - tg;
                const Ray r = make_ray(tg - d * 5.0, d);
                bool any = false;
                for (const Triangle& t : tri) {
                    PrimHit hh;
                    any |= t.intersect(r, hh);
                }
                ++rays;
                leaks += !any;
            }
        }
        INFO("cube at offset " << off.x << ": " << leaks << " leaks in " << rays);
        CHECK(leaks == 0);
    }
}

TEST_CASE("grazing rays: spheres, discs, triangles, cylinders", "[geometry][robust]") {
    PrimHit h;
    // sphere r = 1: impact parameter just inside / outside the silhouette
    const Sphere s{{0, 0, 0}, 1};
    CHECK(s.intersect(Ray{{-10, 1 - 1e-6f, 0}, {1, 0, 0}}, h));
    CHECK(std::abs(double(h.t) - (10 - std::sqrt(1 - sqr(double(1 - 1e-6f))))) < 1e-5);
    CHECK_FALSE(s.intersect(Ray{{-10, 1 + 1e-6f, 0}, {1, 0, 0}}, h));
    // disc at 1e-4 rad elevation: hit with the exact t
    const Disc d{{0, 0, 0}, {0, 0, 1}, 1, 0};
    const double e = 1e-4;
    const Ray rg = make_ray(Vec3d{-0.5 - std::cos(e), 0, std::sin(e)}, Vec3d{std::cos(e), 0, -std::sin(e)});
    REQUIRE(d.intersect(rg, h));
    const double t_ref = -double(rg.org.z) / double(rg.dir.z);
    CHECK(std::abs(double(h.t) - t_ref) < 1e-6 * t_ref);
    // triangle at 1e-3 rad elevation, from either side
    const Triangle t{{-1, -1, 0}, {1, -1, 0}, {0, 1, 0}, 0};
    for (double sign : {1.0, -1.0}) {
        const Ray rt = make_ray(Vec3d{-5, 0.1, sign * 5 * std::tan(1e-3)}, Vec3d{1, 0, -sign * std::tan(1e-3)});
        REQUIRE(t.intersect(rt, h));
        CHECK(double(h.t) == Approx(-double(rt.org.z) / double(rt.dir.z)).epsilon(1e-5));
    }
    // ray in the triangle's plane: no hit, no NaN trouble
    CHECK_FALSE(t.intersect(Ray{{-5, 0, 0}, {1, 0, 0}}, h));
    // cylinder: ray nearly parallel to the axis through the wall
    const Cylinder c{{0, 0, 0}, {0, 0, 10}, 0.5f, 0, false};
    const Ray rc = make_ray({0.51, 0, -1}, {-1e-3, 0, 1});  // meets the wall at z ~ 9
    REQUIRE(c.intersect(rc, h));
    const auto ref = reference_hit(c, L3(rc.org), L3(rc.dir));
    REQUIRE(ref);
    CHECK(std::abs(LD(h.t) - *ref) < 1e-6L * *ref);
}

TEST_CASE("very thin cylinders (r = 1e-4 m) are hit exactly where they should be", "[geometry][robust]") {
    for (const Vec3d base : {Vec3d{0, 0, 0}, Vec3d{3, -2, 1}}) {
        const Cylinder c{Vec3r(base), Vec3r(base + Vec3d{0, 0, 1}), 1e-4f, 0, false};
        PrimHit h;
        RngStream rng(5, 5, 0, 0);
        int wrong = 0, tested = 0;
        for (int i = 0; i < 2000; ++i) {
            const double b = uniform(rng, -2e-4, 2e-4);  // impact parameter
            if (std::abs(std::abs(b) - 1e-4) < 1e-7) continue;
            const Ray r = make_ray(base + Vec3d{-1, b, 0.5}, {1, 0, 0});
            const bool got = c.intersect(r, h);
            const auto ref = reference_hit(c, L3(r.org), L3(r.dir));
            ++tested;
            if (got != bool(ref)) ++wrong;
            else if (got) {
                if (std::abs(LD(h.t) - *ref) > 1e-6L) ++wrong;
                const SurfaceRecord sr = c.surface(r, h);
                // hit point on the cylinder: radial distance r within its error bound, to first
                // order dot(|ng|, p_error), plus the curvature term |p_error|^2 / r
                const double rad = std::hypot(double(sr.p.x) - base.x, double(sr.p.y) - base.y);
                const Vec3d pe(sr.p_error);
                if (std::abs(rad - double(1e-4f)) >
                    dot(abs(Vec3d(sr.ng)), pe) + length_squared(pe) / double(1e-4f) + 1e-15)
                    ++wrong;
                if (std::abs(double(sr.ng.y) - (double(r.org.y) - base.y) / double(1e-4f)) > 1e-3) ++wrong;
            }
        }
        INFO("thin cylinder at " << base.x << ": " << wrong << " wrong of " << tested);
        CHECK(wrong == 0);
    }
}

TEST_CASE("very large spheres (r = 1e4 m) are hit with small relative error of t", "[geometry][robust]") {
    const Sphere s{{0, 0, 0}, 1e4f};
    PrimHit h;
    // camera 1 m above the surface looking straight down: t = 1 (all values exact in float)
    REQUIRE(s.intersect(Ray{{0, 0, 10001}, {0, 0, -1}}, h));
    CHECK(std::abs(double(h.t) - 1.0) < 1e-6);
    // from 2e4 m away towards the centre: t = 1e4
    REQUIRE(s.intersect(Ray{{2e4f, 0, 0}, {-1, 0, 0}}, h));
    CHECK(std::abs(double(h.t) - 1e4) < 1e-3);
    // oblique rays from 10 m above the surface: relative error of t against long double
    RngStream rng(8, 8, 0, 0);
    double worst = 0;
    for (int i = 0; i < 2000; ++i) {
        const Vec3d up = random_unit(rng);
        const Vec3d o = up * 10010.0;
        Vec3d d = random_dir_side(rng, up, -1.0);
        const Ray r = make_ray(o, d);
        const auto ref = reference_hit(s, L3(r.org), L3(r.dir));
        const bool got = s.intersect(r, h);
        if (!ref) {
            CHECK_FALSE(got);
            continue;
        }
        REQUIRE(got);
        worst = std::max(worst, double(std::abs(LD(h.t) - *ref) / *ref));
        const SurfaceRecord sr = s.surface(r, h);
        CHECK(std::abs(length(Vec3d(sr.p)) - 1e4) <= dot(abs(Vec3d(sr.ng)), Vec3d(sr.p_error)) + 1e-9);
    }
    INFO("worst relative t error " << worst);
    CHECK(worst < 1e-6);
}

TEST_CASE("primitives 1e3 m from the origin: t matches long-double references", "[geometry][robust]") {
    const Vec3d off{1234.5, -987.25, 512.0};
    auto at = [&](Vec3d v) { return Vec3r(off + v); };
    const Sphere sp{at({0, 0, 0}), 0.05f};
    const Ellipsoid el{at({0.2, 0, 0}), {0.05f, 0.02f, 0.1f}};
    const Spheroid sd{at({0, 0.3, 0}), at({0.01, 0.3, 0.2}), 0.03f};
    const Cylinder cy{at({0, -0.3, 0}), at({0.02, -0.3, 0.5}), 0.01f, 0, true};
    RngStream rng(10, 10, 0, 0);
    auto run = [&](const auto& s, const char* name) {
        int bad = 0, hits = 0;
        for (int i = 0; i < 3000; ++i) {
            const Vec3d tgt = Vec3d(s.bounds().center()) +
                              Vec3d{uniform(rng, -0.1, 0.1), uniform(rng, -0.1, 0.1), uniform(rng, -0.1, 0.1)};
            const Vec3d d = random_unit(rng);
            const Ray r = make_ray(tgt - d * 2.0, d);
            PrimHit h;
            const bool got = s.intersect(r, h);
            const auto ref = reference_hit(s, L3(r.org), L3(r.dir));
            if (got != bool(ref)) {
                // only a near-tangent ray may disagree: its reference chord is tiny
                ++bad;
                continue;
            }
            if (!got) continue;
            ++hits;
            if (std::abs(LD(h.t) - *ref) > 2e-7L * *ref + 1e-9L) ++bad;
        }
        INFO(name << ": " << bad << " disagreements in " << hits << " hits");
        CHECK(bad <= 1);
        CHECK(hits > 100);
    };
    run(sp, "sphere");
    run(el, "ellipsoid");
    run(sd, "spheroid");
    run(cy, "capped cylinder");
}

namespace {

// GCC 12.2 regression guards (see the probe in the top-level CMakeLists.txt): with the SLP
// vectoriser on, GCC 12 folds a vectorised double -> float -> double round trip,
// (v2df)(v2sf)x, back to x, so code that rounds a Vec3d to Vec3r and widens it again in the
// same function sees the unrounded double x, y (z, left scalar, is right). A Ray built from
// doubles and intersected in the same function then had t off by ~1e-5 relative.
[[gnu::noinline]] Vec3d rounding_of(const Vec3d& v, Vec3r& stored) {
    const Vec3r r(v);
    stored = r;
    return Vec3d(r) - v;
}

struct InlineHit {
    bool hit = false;
    PrimHit h;
    Vec3r p;
};
// The integrator's pattern (brf_primary_ray straight into intersect and surface); the same ray
// through a non-inlined copy is the reference, and both must agree bit for bit.
[[gnu::noinline]] InlineHit built_in_place(const Sphere& s, const TargetArea& t, const Vec3d& w, double u1,
                                           double u2) {
    InlineHit out;
    const Ray r = brf_primary_ray(t, w, u1, u2);
    out.hit = s.intersect(r, out.h);
    if (out.hit) out.p = s.surface(r, out.h).p;
    return out;
}
[[gnu::noinline]] Ray copied(const Ray& r) { return r; }
[[gnu::noinline]] InlineHit built_out_of_line(const Sphere& s, const TargetArea& t, const Vec3d& w, double u1,
                                              double u2) {
    InlineHit out;
    const Ray r = copied(brf_primary_ray(t, w, u1, u2));
    out.hit = s.intersect(r, out.h);
    if (out.hit) out.p = s.surface(r, out.h).p;
    return out;
}

}  // namespace

TEST_CASE("rounding a Vec3d to Real and widening it again keeps the rounding (GCC 12 SLP fold)",
          "[geometry][robust]") {
    volatile double x = 0.1, y = 0.2, z = 0.3;  // no constant propagation into rounding_of
    const Vec3d v{x, y, z};
    Vec3r stored;
    const Vec3d e = rounding_of(v, stored);
    for (std::size_t i = 0; i < 3; ++i) {
        INFO("axis " << i);
        CHECK(e[i] == double(Real(v[i])) - v[i]);
        CHECK(double(stored[i]) - v[i] == e[i]);
    }
}

TEST_CASE("a ray built from doubles and traced in the same function uses its rounded origin",
          "[geometry][robust]") {
    const Sphere s{{0.5f, 0.5f, 0.3f}, 0.25f};
    const TargetArea t{0, 0, 1, 1, 0, 1};
    const Vec3d w = direction_from_angles(radians(30), radians(40));
    int hits = 0, differ = 0;
    for (int i = 0; i < 2000; ++i) {
        const double u1 = (i % 47) / 47.0 + 1e-4, u2 = (i / 47) / 43.0 + 1e-4;
        const InlineHit a = built_in_place(s, t, w, u1, u2), b = built_out_of_line(s, t, w, u1, u2);
        if (a.hit != b.hit) {
            ++differ;
            continue;
        }
        if (!a.hit) continue;
        ++hits;
        if (a.h.t != b.h.t || a.h.b0 != b.h.b0 || !(a.p == b.p)) ++differ;
    }
    INFO(differ << " of " << hits << " hits differ");
    CHECK(hits > 100);
    CHECK(differ == 0);
}
