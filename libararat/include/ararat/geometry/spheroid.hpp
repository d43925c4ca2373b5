#pragma once
/// \file
/// Spheroid of arbitrary orientation from a base point to a tip point with an equatorial radius
/// (ARARAT `spheroid b t r`): polar semi-axis h = |tip - base| / 2 along the axis, equatorial
/// radius r across it. r > h is oblate, r < h prolate. The bounds are exact (the old readers'
/// were wrong for r > 1).
#include <cmath>
#include <cstdint>

#include "ararat/core/bbox.hpp"
#include "ararat/core/frame.hpp"
#include "ararat/core/math.hpp"
#include "ararat/core/ray.hpp"
#include "ararat/core/vec.hpp"
#include "ararat/geometry/elliptic.hpp"
#include "ararat/geometry/precision.hpp"
#include "ararat/geometry/surface.hpp"

namespace ararat {

/// The spheroid centred at c = (base + tip) / 2 with unit axis a = (tip - base) / 2h:
/// |x_perp|^2 / r^2 + (x.a)^2 / h^2 = 1 for x relative to c. Closed: ng outward.
/// Traced by the linear map x' = x + (r/h - 1)(x.a) a, which sends it to the sphere of radius r
/// (t is invariant under a linear map of both origin and direction).
/// uv = (phi / 2 pi, theta / pi) of the point's image on that sphere, in the frame
/// Frame<double>::from_normal(a): phi about the axis, theta from the tip (v = 0 at the tip,
/// 1 at the base). PrimHit: t, b0 = residual of t, b1 unused.
struct Spheroid {
    Vec3r base;
    Vec3r tip{0, 0, 1};
    Real radius = 1;  ///< equatorial radius
    std::uint32_t material = 0;

    static const char* invalid(const Vec3r& base, const Vec3r& tip, Real radius) {
        if (!detail::finite(base) || !detail::finite(tip) || !detail::finite(radius))
            return "non-finite coordinate";
        if (!(radius > 0)) return "radius must be > 0";
        if (length_squared(Vec3d(tip) - Vec3d(base)) == 0) return "zero-length axis";
        return nullptr;
    }

    /// Exact box: half-extent on world axis i is sqrt(h^2 a_i^2 + r^2 (1 - a_i^2)) (the support
    /// function of the ellipsoid), computed in double and rounded outward.
    Bbox3<Real> bounds() const {
        const Vec3d b(base), t(tip), axis = t - b;
        const double h = 0.5 * length(axis), r = radius;
        const Vec3d a = axis / (2.0 * h), c = (b + t) * 0.5;
        Vec3d e;
        for (int i = 0; i < 3; ++i) {
            const double ai2 = a[i] * a[i];
            e[i] = std::sqrt(h * h * ai2 + r * r * std::max(0.0, 1.0 - ai2));
        }
        return detail::real_box_outward({c - e, c + e},
                                        abs(c) * gamma<double>(4) + Vec3d((h + r) * gamma<double>(16)));
    }

    bool intersect(const Ray& r, PrimHit& hit) const {
        const Vec3d b(base), t(tip), axis = t - b;
        const double len = length(axis);
        const Vec3d a = axis / len;
        const double k = 2.0 * double(radius) / len - 1.0;  // r/h - 1
        Vec3d f = Vec3d(r.org) - (b + t) * 0.5, d(r.dir);
        f = f + a * (k * dot(f, a));
        d = d + a * (k * dot(d, a));
        double t0, t1;
        if (!detail::quadric_roots(f, d, double(radius) * double(radius), t0, t1)) return false;
        if (detail::accept_t(t0, r, hit.t, hit.b0) || detail::accept_t(t1, r, hit.t, hit.b0)) {
            hit.b1 = 0;
            return true;
        }
        return false;
    }

    bool occluded(const Ray& r) const {
        PrimHit h;
        return intersect(r, h);
    }

    /// Exact area (the ellipsoid formula with semi-axes r, r, h; elliptic.hpp, ~1e-15 relative).
    double area() const {
        const double h = 0.5 * length(Vec3d(tip) - Vec3d(base));
        return detail::ellipsoid_area(double(radius), double(radius), h);
    }

    SurfaceRecord surface(const Ray& r, const PrimHit& hit) const {
        const Vec3d b(base), tp(tip), axis = tp - b, c = (b + tp) * 0.5;
        const double len = length(axis), rad = radius, h = 0.5 * len;
        const Vec3d a = axis / len;
        const double t = detail::rebuild_t(hit.t, hit.b0);
        Vec3d x = Vec3d(r.org) + Vec3d(r.dir) * t - c;
        // image on the unit sphere: perpendicular part / r, axial part / h
        const double xa = dot(x, a);
        Vec3d q = (x - a * xa) / rad + a * (xa / h);
        q = q / length(q);  // reprojection
        const double qa = dot(q, a);
        const Vec3d q_perp = q - a * qa;
        x = q_perp * rad + a * (qa * h);
        SurfaceRecord s;
        detail::round_point(c + x, abs(c) + Vec3d(rad + h), 12, s.p, s.p_error);
        // gradient of |x_perp|^2/r^2 + (x.a)^2/h^2 is 2 (q_perp / r + a qa / h)
        s.ng = detail::unit_real(q_perp / rad + a * (qa / h));
        s.ns = s.ng;
        const Frame<double> fr = Frame<double>::from_normal(a);
        s.uv = {detail::unit_interval(detail::phi_2pi(dot(q, fr.t), dot(q, fr.s)) / kTwoPi),
                detail::unit_interval(std::acos(clamp(qa, -1.0, 1.0)) / kPi)};
        s.material = material;
        return s;
    }
};

}  // namespace ararat
