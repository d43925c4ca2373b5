#pragma once
/// \file
/// Sphere: centre and radius (ARARAT `sph c r`).
#include <cmath>
#include <cstdint>

#include "ararat/core/bbox.hpp"
#include "ararat/core/math.hpp"
#include "ararat/core/ray.hpp"
#include "ararat/core/vec.hpp"
#include "ararat/geometry/precision.hpp"
#include "ararat/geometry/surface.hpp"

namespace ararat {

/// A sphere |x - centre| = radius. Closed: ng points outward.
/// uv = (phi / 2 pi, theta / pi) with phi = atan2(y, x) in [0, 2 pi) and theta the angle from
/// world +z (v = 0 at the top, 1 at the bottom), both about the centre.
/// PrimHit: t, b0 = residual of t (double t = t + b0), b1 unused.
struct Sphere {
    Vec3r centre;
    Real radius = 1;
    std::uint32_t material = 0;

    /// nullptr if (centre, radius) make a traceable sphere, else a message for file:line errors.
    static const char* invalid(const Vec3r& centre, Real radius) {
        if (!detail::finite(centre) || !detail::finite(radius)) return "non-finite coordinate";
        if (!(radius > 0)) return "radius must be > 0";
        return nullptr;
    }

    /// Conservative box: contains the sphere; exact up to one outward rounding.
    Bbox3<Real> bounds() const {
        const Vec3d c(centre);
        const double r = radius;
        const Bbox3<double> b{c - Vec3d(r), c + Vec3d(r)};
        return detail::real_box_outward(b, abs(c) * gamma<double>(2) + Vec3d(r * gamma<double>(2)));
    }

    /// Closest hit with r.t_min < t < r.t_max (ray from inside: the far side). No allocation.
    bool intersect(const Ray& r, PrimHit& hit) const {
        double t0, t1;
        const Vec3d f = Vec3d(r.org) - Vec3d(centre), d(r.dir);
        if (!detail::quadric_roots(f, d, double(radius) * double(radius), t0, t1)) return false;
        if (detail::accept_t(t0, r, hit.t, hit.b0) || detail::accept_t(t1, r, hit.t, hit.b0)) {
            hit.b1 = 0;
            return true;
        }
        return false;
    }

    /// Any hit with r.t_min < t < r.t_max.
    bool occluded(const Ray& r) const {
        PrimHit h;
        return intersect(r, h);
    }

    /// 4 pi r^2.
    double area() const { return 4.0 * kPi * double(radius) * double(radius); }

    /// Phase two: the hit point re-projected onto the sphere in double, its error bound
    /// (rounding to Real plus a few double ulps of the centre/radius scale), outward normal, uv.
    SurfaceRecord surface(const Ray& r, const PrimHit& hit) const {
        const Vec3d c(centre);
        const double rad = radius;
        const double t = detail::rebuild_t(hit.t, hit.b0);
        Vec3d q = Vec3d(r.org) + Vec3d(r.dir) * t - c;
        q = q * (rad / length(q));  // reprojection (pbrt-v4 §6.8.5)
        SurfaceRecord s;
        detail::round_point(c + q, abs(c) + Vec3d(rad), 8, s.p, s.p_error);
        s.ng = detail::unit_real(q);
        s.ns = s.ng;
        const Vec3d qn = q / rad;
        s.uv = {detail::unit_interval(detail::phi_2pi(qn.y, qn.x) / kTwoPi),
                detail::unit_interval(std::acos(clamp(qn.z, -1.0, 1.0)) / kPi)};
        s.material = material;
        return s;
    }
};

}  // namespace ararat
