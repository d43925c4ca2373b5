// Unit tests of the primitive headers: hand-computed intersections, t windows, rays from
// inside, uv mappings and normals against analytic parametrisations, areas against closed forms
// and std::ellint, exact/conservative bounds, validation helpers.
#include <cmath>
#include <cstring>
#include <limits>
#include <type_traits>
#include <utility>
#include <vector>

#include "ararat/geometry/cylinder.hpp"
#include "ararat/geometry/disc.hpp"
#include "ararat/geometry/ellipsoid.hpp"
#include "ararat/geometry/plane.hpp"
#include "ararat/geometry/sphere.hpp"
#include "ararat/geometry/spheroid.hpp"
#include "ararat/geometry/triangle.hpp"
#include "catch.hpp"
#include "geometry_fixtures.hpp"

using namespace ararat;
using namespace ararat::test;

namespace {

constexpr double kTolF = 2e-5;  // float storage: a few ulps at unit scale

void check_vec(const Vec3r& got, const Vec3d& want, double tol) {
    CHECK(std::abs(double(got.x) - want.x) <= tol);
    CHECK(std::abs(double(got.y) - want.y) <= tol);
    CHECK(std::abs(double(got.z) - want.z) <= tol);
}

Ray ray(Vec3d o, Vec3d d, double t_min = 0, double t_max = kInf<double>) {
    return make_ray(o, d, t_min, t_max);
}

// The test's own sample points carry ~1e-16 relative rounding: in double tracing mode (no
// outward rounding to float) allow a few double ulps of them.
bool box_contains(const Bbox3<Real>& b, const Vec3d& p) {
    for (int i = 0; i < 3; ++i) {
        const double slack = sizeof(Real) == 8 ? 8 * kMachineEps<double> * (std::abs(p[i]) + 1) : 0.0;
        if (!(double(b.lo[i]) - slack <= p[i] && p[i] <= double(b.hi[i]) + slack)) return false;
    }
    return true;
}

// For a convex shape (or a flat one, from either side), a ray arriving at a surface point p from
// outside must hit p first. Checks t, p, ng, uv, and that p's distance to the surface along the
// normal is within the offset bound dot(|ng|, p_error).
template <class Shape>
void check_param_hits(const Shape& s, double scale, bool two_sided, int n, std::uint64_t seed,
                      double uv_lo = 0.02, double uv_hi = 0.98, bool disc_coords = false) {
    RngStream rng(seed, 0, 0, 0);
    int checked = 0;
    for (int i = 0; i < n; ++i) {
        double a = uniform(rng, uv_lo, uv_hi), b = uniform(rng, uv_lo, uv_hi);
        if (disc_coords) {  // (a, b) in the unit disc, then u = (a+1)/2...
            a = 2 * a - 1;
            b = 2 * b - 1;
            if (a * a + b * b > 0.95) continue;
        }
        const SurfacePoint sp = param(s, a, b);
        const double side = two_sided && (i % 2) ? -1.0 : 1.0;
        const Vec3d d = -random_dir_side(rng, sp.n, side);  // arriving: d.n has sign -side
        if (std::abs(dot(normalize(d), sp.n)) < 0.05) continue;  // not grazing here
        const double t0 = uniform(rng, 1.0, 5.0) * scale / length(d);
        const Vec3d o = sp.p - d * t0;
        const Ray r = ray(o, d);
        PrimHit h;
        REQUIRE(s.intersect(r, h));
        CHECK(s.occluded(r));
        // the float origin/direction move the true hit by ~ulp(o)/|d|: relative tolerance
        CHECK(std::abs(double(h.t) - t0) <= kTolF * (t0 + scale / length(d)));
        const SurfaceRecord sr = s.surface(r, h);
        check_vec(sr.p, sp.p, kTolF * (scale + max_component(abs(sp.p))));
        check_vec(sr.ng, sp.n, kTolF);
        check_vec(sr.ns, Vec3d(sr.ng), 0.0);
        CHECK(std::abs(length(Vec3d(sr.ng)) - 1) < 1e-6);
        CHECK(std::abs(double(sr.uv.x) - sp.uv.x) <= kTolF);
        CHECK(std::abs(double(sr.uv.y) - sp.uv.y) <= kTolF);
        CHECK(sr.material == s.material);
        ++checked;
    }
    CHECK(checked > n / 2);
}

}  // namespace

TEST_CASE("sphere: hand-computed hits, windows, inside, misses", "[geometry]") {
    const Sphere s{{1, 2, 3}, 2, 7};
    PrimHit h;
    // from below along +z with |d| = 2: enters at z = 1, t = 11 / 2
    Ray r = ray({1, 2, -10}, {0, 0, 2});
    REQUIRE(s.intersect(r, h));
    CHECK(h.t == Approx(5.5));
    SurfaceRecord sr = s.surface(r, h);
    check_vec(sr.p, {1, 2, 1}, 1e-6);
    check_vec(sr.ng, {0, 0, -1}, 1e-7);
    CHECK(sr.uv.y == Approx(1.0));  // theta = pi at the bottom
    CHECK(sr.material == 7u);
    // t window: t_max before the entry -> miss; t_min past the entry -> the far side (t = 7.5)
    CHECK_FALSE(s.intersect(ray({1, 2, -10}, {0, 0, 2}, 0, 5.4), h));
    CHECK_FALSE(s.occluded(ray({1, 2, -10}, {0, 0, 2}, 0, 5.4)));
    REQUIRE(s.intersect(ray({1, 2, -10}, {0, 0, 2}, 6.0), h));
    CHECK(h.t == Approx(7.5));
    CHECK_FALSE(s.intersect(ray({1, 2, -10}, {0, 0, 2}, 7.6), h));
    // the window is open: t_max exactly at the hit is a miss
    CHECK_FALSE(s.intersect(ray({1, 2, -10}, {0, 0, 2}, 0, 5.5), h));
    // from the centre: hits the far side with the outward normal, uv = (0, 1/2)
    r = ray({1, 2, 3}, {1, 0, 0});
    REQUIRE(s.intersect(r, h));
    CHECK(h.t == Approx(2.0));
    sr = s.surface(r, h);
    check_vec(sr.ng, {1, 0, 0}, 1e-7);
    CHECK(sr.uv.x == Approx(0.0).margin(1e-7));
    CHECK(sr.uv.y == Approx(0.5));
    // misses: beside, behind, zero and NaN direction
    CHECK_FALSE(s.intersect(ray({10, 10, 10}, {1, 0, 0}), h));
    CHECK_FALSE(s.intersect(ray({1, 2, 10}, {0, 0, 1}), h));
    CHECK_FALSE(s.intersect(ray({1, 2, -10}, {0, 0, 0}), h));
    CHECK_FALSE(s.intersect(Ray{{1, 2, -10}, {0, std::numeric_limits<Real>::quiet_NaN(), 1}}, h));
    CHECK(s.area() == Approx(16 * kPi));
}

TEST_CASE("sphere, ellipsoid, spheroid: point, normal and uv match the parametrisation", "[geometry]") {
    check_param_hits(Sphere{{0.5, -1, 2}, 1.5, 3}, 1.5, false, 400, 1);
    check_param_hits(Ellipsoid{{1, 2, -1}, {0.5, 1.0, 2.0}, 4}, 2.0, false, 400, 2);
    check_param_hits(Spheroid{{1, 1, 1}, {2, 3, 4}, 3.0f, 5}, 3.0, false, 400, 3);   // oblate
    check_param_hits(Spheroid{{0, 0, 0}, {0.3f, -0.2f, 4}, 0.4f, 6}, 2.0, false, 400, 4);  // prolate
}

TEST_CASE("cylinder: side and caps, open vs capped, inside rays, areas", "[geometry]") {
    Cylinder c{{0, 0, 0}, {0, 0, 2}, 0.5f, 9, false};
    PrimHit h;
    Ray r = ray({-3, 0, 1}, {1, 0, 0});
    REQUIRE(c.intersect(r, h));
    CHECK(h.t == Approx(2.5));
    SurfaceRecord sr = c.surface(r, h);
    check_vec(sr.p, {-0.5, 0, 1}, 1e-6);
    check_vec(sr.ng, {-1, 0, 0}, 1e-7);
    CHECK(sr.uv.y == Approx(0.5));
    // outside the height range: miss
    CHECK_FALSE(c.intersect(ray({-3, 0, 2.5}, {1, 0, 0}), h));
    // along the axis: the open tube lets it through; the capped one is hit on the top cap
    r = ray({0.1, 0.2, 5}, {0, 0, -1});
    CHECK_FALSE(c.intersect(r, h));
    Cylinder cc = c;
    cc.capped = true;
    REQUIRE(cc.intersect(r, h));
    CHECK(h.t == Approx(3.0));
    sr = cc.surface(r, h);
    check_vec(sr.ng, {0, 0, 1}, 1e-7);
    check_vec(sr.p, {0.1, 0.2, 2}, 1e-6);
    // from inside the closed cylinder, down the axis: the base cap, outward normal -z
    r = ray({0, 0, 1}, {0, 0, -1});
    REQUIRE(cc.intersect(r, h));
    CHECK(h.t == Approx(1.0));
    check_vec(cc.surface(r, h).ng, {0, 0, -1}, 1e-7);
    // from inside the open tube across: the far wall, outward normal
    r = ray({0, 0, 1}, {0, 2, 0});
    REQUIRE(c.intersect(r, h));
    CHECK(h.t == Approx(0.25));
    check_vec(c.surface(r, h).ng, {0, 1, 0}, 1e-7);
    CHECK(c.area() == Approx(2 * kPi));
    CHECK(cc.area() == Approx(2.5 * kPi));
    // factory from the axis vector
    const Cylinder fa = Cylinder::from_axis({1, 2, 3}, {0, 0, 2}, 0.5f, 1, true);
    check_vec(fa.top, {1, 2, 5}, 0);
    CHECK(fa.capped);
}

TEST_CASE("cylinder: side and cap points match the parametrisation (tilted axis)", "[geometry]") {
    const Cylinder c{{0.5f, -1, 2}, {1.5f, 1, 3.5f}, 0.3f, 2, true};
    check_param_hits(c, 1.0, false, 400, 5);
    // caps: the disc map in Frame<double>::from_normal(axis)
    RngStream rng(6, 0, 0, 0);
    for (int i = 0; i < 200; ++i) {
        const double x = uniform(rng, -0.7, 0.7), y = uniform(rng, -0.7, 0.7);
        const SurfacePoint sp = param_cap(c, x, y, i % 2 == 0);
        const Vec3d d = -random_dir_side(rng, sp.n, 1.0);
        if (dot(normalize(d), sp.n) > -0.1) continue;
        const Ray r = ray(sp.p - d * 3.0, d);
        PrimHit h;
        REQUIRE(c.intersect(r, h));
        CHECK(h.b1 == Real(i % 2 == 0 ? 2 : 1));
        const SurfaceRecord sr = c.surface(r, h);
        check_vec(sr.p, sp.p, 1e-5);
        check_vec(sr.ng, sp.n, 1e-6);
        CHECK(double(sr.uv.x) == Approx(sp.uv.x).margin(1e-5));
        CHECK(double(sr.uv.y) == Approx(sp.uv.y).margin(1e-5));
    }
}

TEST_CASE("disc: hand-computed hits, two-sided normal, rim, uv", "[geometry]") {
    const Disc d{{0, 0, 1}, {0, 0, 1}, 1, 4};
    PrimHit h;
    Ray r = ray({0.5, 0.5, 3}, {0, 0, -1});
    REQUIRE(d.intersect(r, h));
    CHECK(h.t == Approx(2.0));
    SurfaceRecord sr = d.surface(r, h);
    check_vec(sr.ng, {0, 0, 1}, 0);
    // Frame::from_normal(+z) is the identity: uv = ((x/r+1)/2, (y/r+1)/2)
    CHECK(sr.uv.x == Approx(0.75));
    CHECK(sr.uv.y == Approx(0.75));
    // from below: still the stated normal
    r = ray({-0.5, 0.25, -1}, {0, 0, 2});
    REQUIRE(d.intersect(r, h));
    CHECK(h.t == Approx(1.0));
    sr = d.surface(r, h);
    check_vec(sr.ng, {0, 0, 1}, 0);
    CHECK(sr.uv.x == Approx(0.25));
    CHECK(sr.uv.y == Approx(0.625));
    CHECK_FALSE(d.intersect(ray({0.8, 0.8, 3}, {0, 0, -1}), h));  // outside the rim
    CHECK(d.intersect(ray({1, 0, 3}, {0, 0, -1}), h));            // on the rim: inclusive
    CHECK_FALSE(d.intersect(ray({-5, 0, 1}, {1, 0, 0}), h));      // in the plane: miss
    CHECK_FALSE(d.intersect(ray({0, 0, 3}, {0, 0, 1}), h));       // pointing away
    CHECK(d.area() == Approx(kPi));
    const Disc dm = Disc::make({0, 0, 0}, {0, 3, 4}, 2, 1);
    check_vec(dm.normal, {0, 0.6, 0.8}, 1e-7);
    // tilted disc, both sides, disc map
    check_param_hits(Disc::make({1, -2, 0.5f}, {0.3f, -0.5f, 0.8f}, 0.7f, 3), 0.7, true, 400, 7,
                     0.0, 1.0, true);
}

TEST_CASE("triangle: hand-computed hits, winding normal, barycentric uv, edges", "[geometry]") {
    const Triangle t{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 11};
    PrimHit h;
    Ray r = ray({0.25, 0.5, 1}, {0, 0, -1});
    REQUIRE(t.intersect(r, h));
    CHECK(h.t == Approx(1.0));
    SurfaceRecord sr = t.surface(r, h);
    check_vec(sr.ng, {0, 0, 1}, 0);  // (v1-v0) x (v2-v0) = +z
    CHECK(sr.uv.x == Approx(0.25));  // weight of v1
    CHECK(sr.uv.y == Approx(0.5));   // weight of v2
    CHECK(sr.material == 11u);
    // back side: two-sided, same ng
    r = ray({0.25, 0.25, -2}, {0, 0, 4});
    REQUIRE(t.intersect(r, h));
    CHECK(h.t == Approx(0.5));
    check_vec(t.surface(r, h).ng, {0, 0, 1}, 0);
    // the reversed winding flips ng
    const Triangle tr{{0, 0, 0}, {0, 1, 0}, {1, 0, 0}, 0};
    REQUIRE(tr.intersect(r, h));
    check_vec(tr.surface(r, h).ng, {0, 0, -1}, 0);
    // vertices and edges are inside (closed triangle); beyond the hypotenuse is outside
    CHECK(t.intersect(ray({0, 0, 1}, {0, 0, -1}), h));
    CHECK(t.intersect(ray({0.5, 0.5, 1}, {0, 0, -1}), h));
    CHECK(t.intersect(ray({0.5, 0, 1}, {0, 0, -1}), h));
    CHECK_FALSE(t.intersect(ray({0.5f, 0.5001f, 1}, {0, 0, -1}), h));
    CHECK_FALSE(t.intersect(ray({-0.0001f, 0.5f, 1}, {0, 0, -1}), h));
    CHECK_FALSE(t.intersect(ray({0.2, 0.2, -1}, {1, 0, 0}), h));  // parallel
    CHECK_FALSE(t.intersect(ray({0.2, 0.2, 0}, {1, 1, 0}), h));   // in the plane
    CHECK_FALSE(t.intersect(ray({0.2, 0.2, 1}, {0, 0, -1}, 0, 0.99), h));
    CHECK_FALSE(t.intersect(ray({0.2, 0.2, 1}, {0, 0, -1}, 1.01), h));
    CHECK(t.area() == Approx(0.5));
    check_param_hits(Triangle{{1, 2, 3}, {2.5f, 2.2f, 3.1f}, {1.2f, 3.4f, 2.5f}, 2}, 1.5, true, 400, 8,
                     0.01, 0.49);
}

TEST_CASE("triangle: the ray shear picks max_dimension's axis and keeps the winding", "[geometry]") {
    // The branch-free RayShear against the definition (Woop et al. 2013 §3): kz the largest
    // |dir| component (max_dimension, ties included), (kx, ky) = (kz + 1, kz + 2) mod 3,
    // swapped when dir[kz] < 0; then sx = dir[kx] / dir[kz], sy = dir[ky] / dir[kz], sz = 1 / dir[kz].
    const float values[] = {0.f, -0.f, 1.f, -1.f, 0.5f, -0.5f, 2.f, -2.f};
    int checked = 0;
    for (float x : values)
        for (float y : values)
            for (float z : values) {
                const Ray r{Vec3r(0), Vec3r(x, y, z)};
                const Triangle::RayShear rs(r);
                const Vec3r ad = abs(r.dir);
                const int kz = max_dimension(ad);
                if (!(ad[kz] > 0)) {
                    CHECK_FALSE(rs.valid);
                    continue;
                }
                int kx = (kz + 1) % 3, ky = (kx + 1) % 3;
                if (r.dir[kz] < 0) std::swap(kx, ky);
                INFO("dir " << x << " " << y << " " << z);
                REQUIRE(rs.valid);
                CHECK(rs.kz == kz);
                CHECK(rs.kx == kx);
                CHECK(rs.ky == ky);
                CHECK(rs.sx == r.dir[kx] / r.dir[kz]);
                CHECK(rs.sy == r.dir[ky] / r.dir[kz]);
                CHECK(rs.sz == 1.f / r.dir[kz]);
                ++checked;
            }
    CHECK(checked == 8 * 8 * 8 - 8);  // every direction but the eight signed zeros
    const float nan = std::numeric_limits<float>::quiet_NaN();
    CHECK_FALSE(Triangle::RayShear(Ray{Vec3r(0), Vec3r(nan, 0, 0)}).valid);
    CHECK_FALSE(Triangle::RayShear(Ray{Vec3r(0), Vec3r(0, 0, nan)}).valid);
}

TEST_CASE("triangle: per-vertex shading normals are interpolated", "[geometry]") {
    const Triangle t{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 0};
    const Vec3r vn[3] = {{0, 0, 1}, {1, 0, 1}, {0, 1, 1}};
    const Ray r = ray({0.25, 0.5, 1}, {0, 0, -1});
    PrimHit h;
    REQUIRE(t.intersect(r, h));
    const SurfaceRecord sr = t.surface(r, h, vn);
    const Vec3d want = normalize(Vec3d{0, 0, 1} * 0.25 + Vec3d{1, 0, 1} * 0.25 + Vec3d{0, 1, 1} * 0.5);
    check_vec(sr.ns, want, 1e-6);
    check_vec(sr.ng, {0, 0, 1}, 0);
    // normals opposite to the winding are flipped into ng's hemisphere
    const Vec3r vneg[3] = {{0, 0, -1}, {0, 0, -1}, {0, 0, -1}};
    check_vec(t.surface(r, h, vneg).ns, {0, 0, 1}, 1e-7);
    // vanishing interpolation falls back to ng
    const Vec3r vzero[3] = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}};
    check_vec(t.surface(r, h, vzero).ns, {0, 0, 1}, 0);
}

TEST_CASE("plane: hits from both sides, infinite bounds, tiling uv", "[geometry]") {
    const Plane p = Plane::make({0, 0, 2}, {0, 0, 5}, 3);
    check_vec(p.normal, {0, 0, 1}, 0);
    PrimHit h;
    Ray r = ray({10.25, -3.5, 5}, {0, 0, -1});
    REQUIRE(p.intersect(r, h));
    CHECK(h.t == Approx(3.0));
    SurfaceRecord sr = p.surface(r, h);
    check_vec(sr.p, {10.25, -3.5, 2}, 1e-5);
    check_vec(sr.ng, {0, 0, 1}, 0);
    CHECK(sr.uv.x == Approx(0.25).margin(1e-5));  // frac(10.25)
    CHECK(sr.uv.y == Approx(0.5).margin(1e-5));   // frac(-3.5)
    r = ray({0, 0, -1}, {0.1, 0.2, 1});
    REQUIRE(p.intersect(r, h));
    CHECK(h.t == Approx(3.0));
    CHECK_FALSE(p.intersect(ray({0, 0, 3}, {1, 0, 0}), h));
    CHECK_FALSE(p.intersect(ray({0, 0, 3}, {0, 0, 1}), h));
    const Bbox3<Real> b = p.bounds();
    CHECK(std::isinf(b.lo.x));
    CHECK(b.lo.x < 0);
    CHECK(std::isinf(b.hi.z));
    CHECK(b.hi.z > 0);
    CHECK(std::isinf(p.area()));
}

TEST_CASE("ellipsoid: hand-computed hits along the axes", "[geometry]") {
    const Ellipsoid e{{0, 0, 0}, {1, 2, 3}, 1};
    PrimHit h;
    const double ts[3] = {4, 3, 2};
    for (int i = 0; i < 3; ++i) {
        Vec3d o(0), d(0), n(0);
        o[i] = -5;
        d[i] = 1;
        n[i] = -1;
        const Ray r = ray(o, d);
        REQUIRE(e.intersect(r, h));
        CHECK(h.t == Approx(ts[i]));
        check_vec(e.surface(r, h).ng, n, 1e-7);
    }
    const Ray r = ray({0, 0, 0}, {0, 0, 1});
    REQUIRE(e.intersect(r, h));
    CHECK(h.t == Approx(3.0));
    CHECK(e.surface(r, h).uv.y == Approx(0.0).margin(1e-7));
}

TEST_CASE("spheroid: hand-computed hits (axis along z and tilted)", "[geometry]") {
    const Spheroid s{{0, 0, 0}, {0, 0, 2}, 0.5f, 1};  // centre (0,0,1), h = 1, r = 0.5
    PrimHit h;
    Ray r = ray({0, 0, -1}, {0, 0, 1});
    REQUIRE(s.intersect(r, h));
    CHECK(h.t == Approx(1.0));
    SurfaceRecord sr = s.surface(r, h);
    check_vec(sr.ng, {0, 0, -1}, 1e-7);
    CHECK(sr.uv.y == Approx(1.0));  // theta = pi at the base
    r = ray({-3, 0, 1}, {1, 0, 0});
    REQUIRE(s.intersect(r, h));
    CHECK(h.t == Approx(2.5));
    CHECK(s.surface(r, h).uv.y == Approx(0.5));
    // tilted: base (1,1,1) tip (1,1,1)+2*(0.6,0.8,0), r = 3 (oblate): hit the tip along the axis
    const Spheroid st{{1, 1, 1}, {2.2f, 2.6f, 1}, 3.0f, 1};
    r = ray(Vec3d{1, 1, 1} + Vec3d{0.6, 0.8, 0} * 7.0, {-0.6, -0.8, 0});
    REQUIRE(st.intersect(r, h));
    CHECK(h.t == Approx(5.0).epsilon(1e-6));
    sr = st.surface(r, h);
    check_vec(sr.ng, {0.6, 0.8, 0}, 1e-6);
    CHECK(sr.uv.y == Approx(0.0).margin(1e-4));
}

TEST_CASE("areas: closed forms, std::ellint reference, Carlson accuracy", "[geometry]") {
    // ellipsoid = sphere
    CHECK(Ellipsoid{{0, 0, 0}, {2, 2, 2}}.area() == Approx(16 * kPi).epsilon(1e-14));
    // spheroids: closed forms (prolate h > r, oblate h < r)
    auto prolate = [](double r, double h) {
        const double e = std::sqrt(1 - r * r / (h * h));
        return 2 * kPi * r * r * (1 + h / (r * e) * std::asin(e));
    };
    auto oblate = [](double r, double h) {
        const double e = std::sqrt(1 - h * h / (r * r));
        return 2 * kPi * r * r * (1 + (1 - e * e) / e * std::atanh(e));
    };
    for (double r : {0.25, 0.5, 2.0, 3.0, 10.0}) {
        for (double h : {0.1, 0.5, 1.0, 4.0}) {
            if (std::abs(r - h) < 1e-9) continue;
            const Spheroid s{{0, 0, 0}, {0, 0, Real(2 * h)}, Real(r)};
            // the shape stores Real: evaluate the closed forms at the stored values
            const double rs = double(Real(r)), hs = 0.5 * double(Real(2 * h));
            REQUIRE(double(Real(h)) == hs);
            const double want = h > r ? prolate(rs, hs) : oblate(rs, hs);
            CHECK(s.area() == Approx(want).epsilon(1e-12));
            // same shape as an axis-aligned ellipsoid
            CHECK(Ellipsoid{{0, 0, 0}, {Real(r), Real(r), Real(h)}}.area() == Approx(want).epsilon(1e-12));
        }
    }
    // nearly spherical (no cancellation)
    CHECK(Spheroid{{0, 0, 0}, {0, 0, 2}, 1.0f}.area() == Approx(4 * kPi).epsilon(1e-14));
    // triaxial: Legendre form S = 2 pi c^2 + 2 pi a b / sin(phi) (E sin^2 phi + F cos^2 phi),
    // cos(phi) = c / a, k^2 = a^2 (b^2 - c^2) / (b^2 (a^2 - c^2)), a >= b >= c
    auto legendre = [](double a, double b, double c) {
        const double phi = std::acos(c / a);
        const double k = std::sqrt(a * a * (b * b - c * c) / (b * b * (a * a - c * c)));
        const double s = std::sin(phi);
        return 2 * kPi * c * c +
               2 * kPi * a * b / s * (std::ellint_2(k, phi) * s * s + std::ellint_1(k, phi) * (1 - s * s));
    };
    CHECK(Ellipsoid{{0, 0, 0}, {1, 2, 3}}.area() == Approx(legendre(3, 2, 1)).epsilon(1e-12));
    CHECK(Ellipsoid{{5, 5, 5}, {0.1f, 4, 0.5f}}.area() ==
          Approx(legendre(4, 0.5, double(0.1f))).epsilon(1e-12));
    CHECK(Ellipsoid{{0, 0, 0}, {7, 0.01f, 3}}.area() ==
          Approx(legendre(7, 3, double(0.01f))).epsilon(1e-12));
}

TEST_CASE("bounds contain every surface point and are tight", "[geometry]") {
    RngStream rng(9, 0, 0, 0);
    auto check_shape = [&](const auto& s, double tight_tol) {
        const Bbox3<Real> b = s.bounds();
        Bbox3<double> seen;
        int outside = 0;
        for (int i = 0; i < 20000; ++i) {
            double u = rng.next_double(), v = rng.next_double();
            if constexpr (std::is_same_v<std::decay_t<decltype(s)>, Triangle>) {
                if (u + v > 1) u = 1 - u, v = 1 - v;  // fold into the triangle
            }
            const SurfacePoint sp = param(s, u, v);
            outside += !box_contains(b, sp.p);
            seen.extend(sp.p);
        }
        CHECK(outside == 0);
        // tight: no face is further than tight_tol (relative to the size) beyond the samples
        // (random samples approach the extremes to ~1e-3; exact extents are checked below)
        const double size = max_component(seen.diagonal());
        for (int i = 0; i < 3; ++i) {
            CHECK(seen.lo[i] - double(b.lo[i]) <= tight_tol * size);
            CHECK(double(b.hi[i]) - seen.hi[i] <= tight_tol * size);
        }
    };
    check_shape(Sphere{{1, -2, 3}, 0.7f}, 1e-2);
    check_shape(Ellipsoid{{1000, -2, 3}, {0.5f, 2, 0.1f}}, 1e-2);
    // spheroids with r > 1, tilted (the old readers' bug), and prolate
    check_shape(Spheroid{{1, 1, 1}, {2, 3, 4}, 3.0f}, 1e-2);
    check_shape(Spheroid{{-5, 2, 0}, {-5, 2, 0.5f}, 2.5f}, 1e-2);
    check_shape(Spheroid{{0, 0, 0}, {0.3f, -0.2f, 4}, 0.4f}, 1e-2);
    check_shape(Cylinder{{0.5f, -1, 2}, {1.5f, 1, 3.5f}, 0.3f, 0, true}, 1e-2);
    const Triangle tri{{1, 2, 3}, {2.5f, 2.2f, 3.1f}, {1.2f, 3.4f, 2.5f}};
    check_shape(tri, 1e-2);
    CHECK(tri.bounds() == Bbox3<Real>{min(tri.v0, min(tri.v1, tri.v2)), max(tri.v0, max(tri.v1, tri.v2))});
    // spheroid extremes: along world axis e the farthest point is c + M e / sqrt(e.M e) with
    // M = r^2 I + (h^2 - r^2) a a^T; it lies on the surface and on the box face.
    for (const Spheroid& s : {Spheroid{{1, 1, 1}, {2, 3, 4}, 3.0f}, Spheroid{{0, 0, 0}, {0.3f, -0.2f, 4}, 0.4f},
                              Spheroid{{100, 50, 0}, {101, 50, 0}, 7.0f}}) {
        const Bbox3<Real> b = s.bounds();
        const Vec3d bs(s.base), ts(s.tip), axis = ts - bs, a = normalize(axis), c = (bs + ts) * 0.5;
        const double h = 0.5 * length(axis), r = s.radius;
        for (int i = 0; i < 3; ++i) {
            for (double sign : {-1.0, 1.0}) {
                Vec3d e(0);
                e[i] = sign;
                const Vec3d me = e * (r * r) + a * ((h * h - r * r) * dot(a, e));
                const Vec3d x = c + me / std::sqrt(dot(e, me));
                const Vec3d xr = x - c;
                const double xa = dot(xr, a);
                CHECK((dot(xr, xr) - xa * xa) / (r * r) + xa * xa / (h * h) == Approx(1.0).epsilon(1e-12));
                CHECK(box_contains(b, x));
                const double face = sign > 0 ? double(b.hi[i]) : double(b.lo[i]);
                CHECK(std::abs(face - x[i]) <= 4e-7 * (std::abs(x[i]) + r + h));
            }
        }
    }
    // discs: the exact rim, in a double frame of the normalised normal
    const Disc d = Disc::make({1, -2, 0.5f}, {0.3f, -0.5f, 0.8f}, 0.7f);
    const Bbox3<Real> db = d.bounds();
    const Frame<double> dfr = Frame<double>::from_normal(normalize(Vec3d(d.normal)));
    int outside = 0;
    for (int i = 0; i < 20000; ++i) {
        const double phi = kTwoPi * rng.next_double();
        const Vec3d p = Vec3d(d.centre) + (dfr.s * std::cos(phi) + dfr.t * std::sin(phi)) * double(d.radius);
        outside += !box_contains(db, p);
    }
    CHECK(outside == 0);
    // the rim extent r sqrt(1 - n_i^2) exactly (up to rounding)
    for (int i = 0; i < 3; ++i) {
        const double n_i = normalize(Vec3d(d.normal))[i];
        CHECK(double(db.hi[i]) - double(d.centre[i]) ==
              Approx(0.7 * std::sqrt(1 - n_i * n_i)).epsilon(1e-5));
    }
}

TEST_CASE("validation helpers reject degenerate input with clear messages", "[geometry]") {
    const Real nan = std::numeric_limits<Real>::quiet_NaN(), inf = kInf<Real>;
    auto has = [](const char* msg, const char* word) { return msg && std::strstr(msg, word); };
    CHECK(Triangle::invalid({0, 0, 0}, {1, 0, 0}, {0, 1, 0}) == nullptr);
    CHECK(has(Triangle::invalid({0, 0, 0}, {1, 1, 1}, {2, 2, 2}), "zero-area"));
    CHECK(has(Triangle::invalid({0, 0, 0}, {0, 0, 0}, {0, 1, 0}), "zero-area"));
    CHECK(has(Triangle::invalid({0, 0, nan}, {1, 0, 0}, {0, 1, 0}), "non-finite"));
    CHECK(has(Triangle::invalid({0, 0, 0}, {inf, 0, 0}, {0, 1, 0}), "non-finite"));
    CHECK(Sphere::invalid({0, 0, 0}, 1) == nullptr);
    CHECK(has(Sphere::invalid({0, 0, 0}, 0), "radius must be > 0"));
    CHECK(has(Sphere::invalid({0, 0, 0}, -1), "radius must be > 0"));
    CHECK(has(Sphere::invalid({0, 0, 0}, nan), "non-finite"));
    CHECK(has(Sphere::invalid({nan, 0, 0}, 1), "non-finite"));
    CHECK(Disc::invalid({0, 0, 0}, {0, 0, 2}, 1) == nullptr);
    CHECK(has(Disc::invalid({0, 0, 0}, {0, 0, 1}, 0), "radius must be > 0"));
    CHECK(has(Disc::invalid({0, 0, 0}, {0, 0, 0}, 1), "zero-length normal"));
    CHECK(has(Disc::invalid({0, 0, 0}, {0, nan, 1}, 1), "non-finite"));
    CHECK(Cylinder::invalid({0, 0, 0}, {0, 0, 1}, 0.1f) == nullptr);
    CHECK(has(Cylinder::invalid({1, 2, 3}, {1, 2, 3}, 0.1f), "zero-length axis"));
    CHECK(has(Cylinder::invalid({0, 0, 0}, {0, 0, 1}, -0.1f), "radius must be > 0"));
    CHECK(has(Cylinder::invalid({0, 0, inf}, {0, 0, 1}, 0.1f), "non-finite"));
    CHECK(Spheroid::invalid({0, 0, 0}, {0, 0, 1}, 2) == nullptr);
    CHECK(has(Spheroid::invalid({0, 0, 1}, {0, 0, 1}, 2), "zero-length axis"));
    CHECK(has(Spheroid::invalid({0, 0, 0}, {0, 0, 1}, 0), "radius must be > 0"));
    CHECK(Ellipsoid::invalid({0, 0, 0}, {1, 2, 3}) == nullptr);
    CHECK(has(Ellipsoid::invalid({0, 0, 0}, {1, 0, 3}), "semi-axes must be > 0"));
    CHECK(has(Ellipsoid::invalid({0, 0, 0}, {1, nan, 3}), "non-finite"));
    CHECK(Plane::invalid({0, 0, 0}, {0, 0, 1}) == nullptr);
    CHECK(has(Plane::invalid({0, 0, 0}, {0, 0, 0}), "zero-length normal"));
    CHECK(has(Plane::invalid({0, 0, nan}, {0, 0, 1}), "non-finite"));
}

TEST_CASE("primitive sizes stay compact", "[geometry]") {
    if constexpr (sizeof(Real) == 4) {
        CHECK(sizeof(Triangle) <= 48);
        CHECK(sizeof(Triangle) == 40);
        CHECK(sizeof(Sphere) == 20);
        CHECK(sizeof(Disc) == 32);
    }
}
