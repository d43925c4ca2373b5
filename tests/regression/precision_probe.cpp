// Single and double precision agree where float suffices (docs/validation.md, "Hard cases").
// This file is built twice (tests/CMakeLists.txt): with Real = float, as the library traces,
// and with ARARAT_TRACE_DOUBLE (Real = double), which only the std-only core/ and geometry/
// headers support (the hierarchy in accel/ is float by design: docs/build.md). Both builds
// trace the same rays against the same primitives, every number float-representable so that
// the inputs are identical:
//   precision_probe write FILE     one line per ray: hit flag and t (17 digits)
//   precision_probe compare FILE   the same rays, compared with FILE (the other build's)
// Each ray is aimed, by construction, well inside a primitive (a hit) or well outside it (a
// miss), and never grazing, so the answer does not depend on rounding: both builds must give
// the constructed answer, and t within float tolerance of each other: 2e-6 relative to
// max(1, t), about 16 float ulps (the worst measured is 2.3e-7). Exit status 0 when they agree.
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "ararat/core/math.hpp"
#include "ararat/core/ray.hpp"
#include "ararat/core/rng.hpp"
#include "ararat/core/vec.hpp"
#include "ararat/geometry/cylinder.hpp"
#include "ararat/geometry/disc.hpp"
#include "ararat/geometry/ellipsoid.hpp"
#include "ararat/geometry/plane.hpp"
#include "ararat/geometry/sphere.hpp"
#include "ararat/geometry/spheroid.hpp"
#include "ararat/geometry/triangle.hpp"

using namespace ararat;

namespace {

struct Result {
    std::string kind;
    bool expect_hit = false, hit = false;
    double t = 0;
    double tol = 2e-6;  ///< relative tolerance on t between the builds
};

/// Float-representable inputs: both builds see exactly these numbers.
double f(double v) { return double(float(v)); }
Vec3d f(const Vec3d& v) { return {f(v.x), f(v.y), f(v.z)}; }
Vec3r R(const Vec3d& v) { return Vec3r(Real(v.x), Real(v.y), Real(v.z)); }

struct Probe {
    RngStream rng{2027, 0, 0, 0};
    std::vector<Result> out;
    double u() { return rng.next_double(); }
    Vec3d unit() {
        const double z = 2 * u() - 1, p = kTwoPi * u(), s = std::sqrt(1 - z * z);
        return {s * std::cos(p), s * std::sin(p), z};
    }
    /// A unit vector perpendicular to n.
    Vec3d perp(const Vec3d& n) {
        const Vec3d a = std::abs(n.x) < 0.9 ? Vec3d(1, 0, 0) : Vec3d(0, 1, 0);
        const Vec3d e1 = normalize(cross(n, a)), e2 = cross(n, e1);
        const double p = kTwoPi * u();
        return e1 * std::cos(p) + e2 * std::sin(p);
    }
    /// A ray from `dist` away towards aim, along a direction at least acos(min_cos) from the
    /// surface's tangent plane (normal n; n = 0 for no constraint).
    Ray towards(const Vec3d& aim, const Vec3d& n, double min_cos, double dist, Vec3d& dir) {
        Vec3d d;
        do d = unit();
        while (length_squared(n) > 0 && std::abs(dot(d, n)) < min_cos);
        dir = f(d);
        return Ray{R(f(aim - dir * dist)), R(dir), Real(0), kInf<Real>};
    }
    template <class P>
    void trace(const char* kind, const P& p, const Ray& r, bool expect, double tol) {
        PrimHit h;
        Result res{kind, expect, p.intersect(r, h), 0, tol};
        if (res.hit) res.t = double(h.t);
        // the any-hit query must agree with the closest hit
        if (p.occluded(r) != res.hit) res.kind += "(occluded disagrees)";
        out.push_back(res);
    }

    void run() {
        const int n = 400;
        for (int i = 0; i < n; ++i) {  // triangles: barycentrics >= 0.05 inside, <= -0.05 outside
            const Vec3d v0 = f(unit() * (1 + u())), v1 = f(unit() * (1 + u())), v2 = f(unit() * (1 + u()));
            const Vec3d nn = cross(v1 - v0, v2 - v0);
            if (length(nn) < 0.3) continue;  // well shaped only
            const Triangle t{R(v0), R(v1), R(v2)};
            const bool in = i % 2;
            double b1 = 0.05 + 0.45 * u(), b2 = 0.05 + 0.45 * u();
            if (!in) b1 = -0.05 - u();
            const Vec3d aim = v0 + (v1 - v0) * b1 + (v2 - v0) * b2;
            Vec3d d;
            trace("triangle", t, towards(aim, normalize(nn), 0.2, 1 + 9 * u(), d), in, 2e-6);
        }
        for (int i = 0; i < n; ++i) {  // discs: inside 0.9 r, outside 1.1 r
            const Vec3d c = f(unit() * 3), nn = f(unit());
            const double r = f(0.01 + u());
            const Disc k = Disc::make(R(c), R(nn), Real(r));
            const Vec3d nu = normalize(Vec3d(k.normal));
            const bool in = i % 2;
            const Vec3d aim = c + perp(nu) * (r * (in ? 0.9 * u() : 1.1 + u()));
            Vec3d d;
            trace("disc", k, towards(aim, nu, 0.2, 1 + 9 * u(), d), in, 2e-6);
        }
        for (int i = 0; i < n; ++i) {  // spheres (radius 1e-3 .. 1e4): impact parameter < 0.8 r or > 1.2 r
            const double r = f(std::pow(10.0, -3 + 7 * u()));
            const Vec3d c = f(unit() * (r * 2 * u()));
            const Sphere s{R(c), Real(r)};
            const bool in = i % 2;
            const Vec3d d = f(unit());
            const Vec3d foot = c + perp(d) * (r * (in ? 0.8 * u() : 1.2 + u()));
            const Ray ray{R(f(foot - d * (r * (2 + 8 * u())))), R(d), Real(0), kInf<Real>};
            trace("sphere", s, ray, in, 2e-6);
        }
        for (int i = 0; i < n; ++i) {  // cylinders (radius 1e-4 .. 0.1, length >= 0.5): at the side's middle
            const double r = f(std::pow(10.0, -4 + 3 * u()));
            const Vec3d b = f(unit()), a = f(unit() * (0.5 + u()));
            const Cylinder cy{R(b), R(b + a), Real(r)};
            const Vec3d ax = normalize(Vec3d(cy.top) - Vec3d(cy.base));
            const bool in = i % 2;
            // a direction across the axis (|d . axis| < 0.5), passing at < 0.8 r or > 1.2 r
            Vec3d d;
            do d = unit();
            while (std::abs(dot(d, ax)) > 0.5);
            d = f(d);
            const Vec3d side = normalize(cross(d, ax));
            const Vec3d mid = Vec3d(cy.base) + (Vec3d(cy.top) - Vec3d(cy.base)) * (0.3 + 0.4 * u());
            const Vec3d foot = mid + side * (r * (in ? 0.8 * (2 * u() - 1) : (1.2 + u()) * (u() < 0.5 ? -1 : 1)));
            const Ray ray{R(f(foot - d * (1 + 9 * u()))), R(d), Real(0), kInf<Real>};
            trace("cylinder", cy, ray, in, 2e-6);
        }
        for (int i = 0; i < n; ++i) {  // ellipsoids: the unit sphere's test in the scaled frame
            const Vec3d c = f(unit() * 2), s = f(Vec3d(0.05 + u(), 0.05 + u(), 0.05 + u()));
            const Ellipsoid e{R(c), R(s)};
            const bool in = i % 2;
            const Vec3d dl = normalize(unit());  // direction in the frame where e is a unit sphere
            const Vec3d footl = perp(dl) * (in ? 0.8 * u() : 1.2 + u());
            auto world = [&](const Vec3d& p) { return Vec3d(p.x * s.x, p.y * s.y, p.z * s.z); };
            const Vec3d d = f(normalize(world(dl)));
            const Vec3d foot = c + world(footl);
            const Ray ray{R(f(foot - d * (2 + 8 * u()))), R(d), Real(0), kInf<Real>};
            trace("ellipsoid", e, ray, in, 2e-6);
        }
        for (int i = 0; i < n; ++i) {  // spheroids: aimed at the centre (hit) or far beside it (miss)
            const Vec3d b = f(unit()), tip = f(b + unit() * (0.5 + u()));
            const double r = f(0.05 + 0.5 * u());
            const Spheroid sp{R(b), R(tip), Real(r)};
            const Vec3d c = 0.5 * (b + tip);
            const bool in = i % 2;
            const Vec3d d = f(unit());
            const double far = length(tip - b) + r;
            const Vec3d foot = c + perp(d) * (in ? 0.3 * r * u() : 1.5 * far + u());
            const Ray ray{R(f(foot - d * (3 + 8 * u()))), R(d), Real(0), kInf<Real>};
            trace("spheroid", sp, ray, in, 2e-6);
        }
        for (int i = 0; i < n; ++i) {  // planes: towards (hit) or away from (miss) the plane
            const Vec3d p = f(unit() * 100), nn = f(unit());
            const Plane pl = Plane::make(R(p), R(nn));
            const Vec3d nu = normalize(Vec3d(pl.normal));
            const bool in = i % 2;
            Vec3d d;
            const Vec3d aim = p + perp(nu) * (10 * u());
            Ray r = towards(aim, nu, 0.1, 1 + 50 * u(), d);
            if (!in) r.dir = -r.dir;  // pointing away: never meets it
            trace("plane", pl, r, in, 2e-6);
        }
    }
};

}  // namespace

int main(int argc, char** argv) {
    if (argc != 3 || (std::strcmp(argv[1], "write") != 0 && std::strcmp(argv[1], "compare") != 0)) {
        std::fprintf(stderr, "usage: %s write|compare FILE\n", argv[0]);
        return 2;
    }
    Probe p;
    p.run();
    int wrong = 0;
    for (const auto& r : p.out)
        if (r.hit != r.expect_hit || r.kind.find("disagrees") != std::string::npos) {
            if (++wrong <= 10) std::fprintf(stderr, "%s (Real of %zu bytes): hit %d, constructed %d\n", r.kind.c_str(), sizeof(Real), r.hit, r.expect_hit);
        }
    if (std::strcmp(argv[1], "write") == 0) {
        std::ofstream o(argv[2]);
        o.precision(17);
        o << p.out.size() << "\n";
        for (const auto& r : p.out) o << r.kind << ' ' << r.hit << ' ' << r.t << "\n";
        std::printf("%zu rays, Real of %zu bytes, %d differ from their construction\n", p.out.size(), sizeof(Real), wrong);
        return wrong ? 1 : 0;
    }
    std::ifstream in(argv[2]);
    std::size_t count = 0;
    if (!(in >> count) || count != p.out.size()) {
        std::fprintf(stderr, "%s: %zu rays expected\n", argv[2], p.out.size());
        return 1;
    }
    int differ = 0;
    double worst = 0;
    for (const auto& r : p.out) {
        std::string kind;
        int hit = 0;
        double t = 0;
        in >> kind >> hit >> t;
        const double rel = r.hit ? std::abs(t - r.t) / std::max(1.0, std::abs(r.t)) : 0;
        if (r.hit) worst = std::max(worst, rel / r.tol);
        if (kind != r.kind || bool(hit) != r.hit || rel > r.tol) {
            if (++differ <= 10)
                std::fprintf(stderr, "%s: hit %d t %.9g here, hit %d t %.9g in %s\n", r.kind.c_str(), r.hit, r.t, hit, t, argv[2]);
        }
    }
    std::printf("%zu rays, Real of %zu bytes: %d differ from their construction, %d from %s; worst |dt| / tolerance %.3g\n",
                p.out.size(), sizeof(Real), wrong, differ, argv[2], worst);
    return wrong || differ ? 1 : 0;
}
