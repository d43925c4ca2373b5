#pragma once
// Test fixtures for the primitive headers: analytic surface parametrisations (point, outward
// normal, expected uv) written from the mathematical definitions, and independent reference
// intersections in long double (textbook quadratic / Moller-Trumbore), so that tests compare the
// library against separate code, never against its own output.
#include <cmath>
#include <optional>

#include "ararat/core/frame.hpp"
#include "ararat/core/ray.hpp"
#include "ararat/core/rng.hpp"
#include "ararat/core/sampling.hpp"
#include "ararat/core/vec.hpp"
#include "ararat/geometry/cylinder.hpp"
#include "ararat/geometry/disc.hpp"
#include "ararat/geometry/ellipsoid.hpp"
#include "ararat/geometry/plane.hpp"
#include "ararat/geometry/sphere.hpp"
#include "ararat/geometry/spheroid.hpp"
#include "ararat/geometry/triangle.hpp"

namespace ararat::test {

using LD = long double;
using Vec3L = Vec3<LD>;

struct SurfacePoint {
    Vec3d p;   // point on the surface
    Vec3d n;   // unit normal (outward / stated)
    Vec2d uv;  // the documented local coordinates
};

inline Vec3d sph_dir(double u, double v) {  // phi = 2 pi u, theta = pi v from +z
    const double phi = kTwoPi * u, th = kPi * v;
    return {std::sin(th) * std::cos(phi), std::sin(th) * std::sin(phi), std::cos(th)};
}

inline SurfacePoint param(const Sphere& s, double u, double v) {
    const Vec3d n = sph_dir(u, v);
    return {Vec3d(s.centre) + n * double(s.radius), n, {u, v}};
}
inline SurfacePoint param(const Ellipsoid& e, double u, double v) {
    const Vec3d q = sph_dir(u, v), sa(e.semi_axes);
    return {Vec3d(e.centre) + q * sa, normalize(q / sa), {u, v}};
}
inline SurfacePoint param(const Spheroid& s, double u, double v) {
    const Vec3d b(s.base), t(s.tip), axis = t - b, a = normalize(axis), c = (b + t) * 0.5;
    const double h = 0.5 * length(axis), r = s.radius;
    const Frame<double> f = Frame<double>::from_normal(a);
    const Vec3d ql = sph_dir(u, v);  // theta from the tip
    const Vec3d qp = f.s * ql.x + f.t * ql.y;
    return {c + qp * r + a * (h * ql.z), normalize(qp / r + a * (ql.z / h)), {u, v}};
}
/// Side of a cylinder: phi = 2 pi u about the axis, height fraction v.
inline SurfacePoint param(const Cylinder& cy, double u, double v) {
    const Vec3d b(cy.base), axis = Vec3d(cy.top) - b, a = normalize(axis);
    const Frame<double> f = Frame<double>::from_normal(a);
    const double phi = kTwoPi * u;
    const Vec3d n = f.s * std::cos(phi) + f.t * std::sin(phi);
    return {b + axis * v + n * double(cy.radius), n, {u, v}};
}
/// Cap of a cylinder (top if top_cap) at disc coordinates (x, y) in [-1, 1], x^2 + y^2 <= 1.
inline SurfacePoint param_cap(const Cylinder& cy, double x, double y, bool top_cap) {
    const Vec3d b(cy.base), axis = Vec3d(cy.top) - b, a = normalize(axis);
    const Frame<double> f = Frame<double>::from_normal(a);
    const Vec3d c = top_cap ? b + axis : b;
    return {c + (f.s * x + f.t * y) * double(cy.radius), top_cap ? a : -a,
            {0.5 * (x + 1), 0.5 * (y + 1)}};
}
/// Disc at local coordinates (x, y) in [-1, 1] (x^2 + y^2 <= 1), frame of the Real normal.
inline SurfacePoint param(const Disc& d, double x, double y) {
    const Frame<Real> f = Frame<Real>::from_normal(d.normal);
    const Vec3d p = Vec3d(d.centre) + (Vec3d(f.s) * x + Vec3d(f.t) * y) * double(d.radius);
    return {p, normalize(Vec3d(d.normal)), {0.5 * (x + 1), 0.5 * (y + 1)}};
}
/// Triangle at barycentrics (b1, b2) of v1, v2.
inline SurfacePoint param(const Triangle& t, double b1, double b2) {
    const Vec3d p0(t.v0), e1 = Vec3d(t.v1) - p0, e2 = Vec3d(t.v2) - p0;
    return {p0 + e1 * b1 + e2 * b2, normalize(cross(e1, e2)), {b1, b2}};
}

// ---- independent long-double references: smallest root t > t_min of the exact shape --------

template <class T>
inline Vec3L L3(const Vec3<T>& v) { return {LD(v.x), LD(v.y), LD(v.z)}; }

/// Roots of A t^2 + B t + C = 0 by the textbook formula in long double.
inline int quad_ld(LD A, LD B, LD C, LD& t0, LD& t1) {
    if (A == 0) return 0;
    const LD disc = B * B - 4 * A * C;
    if (disc < 0) return 0;
    const LD s = std::sqrt(disc);
    t0 = (-B - s) / (2 * A);
    t1 = (-B + s) / (2 * A);
    return 2;
}
inline std::optional<LD> first_root(int n, LD t0, LD t1, LD t_min) {
    if (n == 0) return std::nullopt;
    if (t0 > t_min) return t0;
    if (t1 > t_min) return t1;
    return std::nullopt;
}
/// Unit-sphere reference after an affine map (origin f, direction d already mapped).
inline std::optional<LD> unit_sphere_ref(const Vec3L& f, const Vec3L& d, LD t_min) {
    LD t0, t1;
    const int n = quad_ld(dot(d, d), 2 * dot(f, d), dot(f, f) - 1, t0, t1);
    return first_root(n, t0, t1, t_min);
}
inline std::optional<LD> reference_hit(const Sphere& s, const Vec3L& o, const Vec3L& d, LD t_min = 0) {
    const LD r = s.radius;
    return unit_sphere_ref((o - L3(s.centre)) / r, d / r, t_min);
}
inline std::optional<LD> reference_hit(const Ellipsoid& e, const Vec3L& o, const Vec3L& d, LD t_min = 0) {
    const Vec3L sa = L3(e.semi_axes);
    return unit_sphere_ref((o - L3(e.centre)) / sa, d / sa, t_min);
}
inline std::optional<LD> reference_hit(const Spheroid& s, const Vec3L& o, const Vec3L& d, LD t_min = 0) {
    const Vec3L b = L3(s.base), t = L3(s.tip), axis = t - b, c = (b + t) * LD(0.5);
    const LD len = std::sqrt(dot(axis, axis)), h = len / 2, r = s.radius;
    const Vec3L a = axis / len;
    auto map = [&](Vec3L x) {  // perpendicular / r, axial / h
        const LD xa = dot(x, a);
        return (x - a * xa) / r + a * (xa / h);
    };
    return unit_sphere_ref(map(o - c), map(d), t_min);
}
inline std::optional<LD> reference_hit(const Cylinder& cy, const Vec3L& o, const Vec3L& d, LD t_min = 0) {
    const Vec3L b = L3(cy.base), axis = L3(cy.top) - b;
    const LD len = std::sqrt(dot(axis, axis)), r = cy.radius;
    const Vec3L a = axis / len, f = o - b;
    const LD fa = dot(f, a), da = dot(d, a);
    const Vec3L fp = f - a * fa, dp = d - a * da;
    std::optional<LD> best;
    auto take = [&](LD t) {
        if (t > t_min && (!best || t < *best)) best = t;
    };
    LD t0, t1;
    if (quad_ld(dot(dp, dp), 2 * dot(fp, dp), dot(fp, fp) - r * r, t0, t1)) {
        for (LD t : {t0, t1}) {
            const LD hh = fa + t * da;
            if (hh >= 0 && hh <= len) take(t);
        }
    }
    if (cy.capped && da != 0) {
        for (LD hc : {LD(0), len}) {
            const LD t = (hc - fa) / da;
            const Vec3L q = fp + dp * t;
            if (dot(q, q) <= r * r) take(t);
        }
    }
    return best;
}
/// Signed distance of x from the plane through c with normal n (any length), long double.
inline LD plane_side(const Vec3L& x, const Vec3L& c, const Vec3L& n) {
    return dot(x - c, n) / std::sqrt(dot(n, n));
}

/// A Ray (Real) from double origin and direction, built out of line. Tests that built a ray
/// from doubles and traced it in the same function saw GCC 12.2 -O2/-O3 use the unrounded double
/// x, y of the origin: a GCC bug (its SLP vectoriser turns the double -> float -> double round
/// trip into vector conversions, which match.pd then folds to the identity), worked around
/// project-wide by the -fno-tree-slp-vectorize probe in the top-level CMakeLists.txt and guarded
/// by two tests in test_geometry_robust.cpp.
[[gnu::noinline]] inline Ray make_ray(const Vec3d& o, const Vec3d& d, double t_min = 0,
                                      double t_max = kInf<double>) {
    return Ray{Vec3r(o), Vec3r(d), Real(t_min), Real(t_max)};
}

/// Uniform in [lo, hi).
inline double uniform(RngStream& rng, double lo, double hi) { return lo + (hi - lo) * rng.next_double(); }
inline Vec3d random_unit(RngStream& rng) {
    return sample_uniform_sphere(rng.next_double(), rng.next_double());
}
/// Random direction with dot(w, n) of the given sign (n unit), length in [0.5, 2).
inline Vec3d random_dir_side(RngStream& rng, const Vec3d& n, double sign) {
    Vec3d w = random_unit(rng);
    if (dot(w, n) * sign < 0) w = -w;
    return w * uniform(rng, 0.5, 2.0);
}

}  // namespace ararat::test
