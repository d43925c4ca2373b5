#pragma once
/// \file
/// Axis-aligned ellipsoid: centre and semi-axes (ARARAT `ell b ax ay az`; the reader converts
/// the lowest point b to the centre b + (0, 0, az)).
#include <cmath>
#include <cstdint>

#include "ararat/core/bbox.hpp"
#include "ararat/core/math.hpp"
#include "ararat/core/ray.hpp"
#include "ararat/core/vec.hpp"
#include "ararat/geometry/elliptic.hpp"
#include "ararat/geometry/precision.hpp"
#include "ararat/geometry/surface.hpp"

namespace ararat {

/// The ellipsoid sum_i ((x_i - centre_i) / semi_axes_i)^2 = 1. Closed: ng outward.
/// Traced by mapping the ray to the unit sphere (t is invariant under the scaling).
/// uv = (phi / 2 pi, theta / pi) of the point's image q on the unit sphere,
/// q = (x - centre) / semi_axes: phi = atan2(q_y, q_x) in [0, 2 pi), theta = acos(q_z)
/// (v = 0 at the top). PrimHit: t, b0 = residual of t, b1 unused.
struct Ellipsoid {
    Vec3r centre;
    Vec3r semi_axes{1, 1, 1};
    std::uint32_t material = 0;

    static const char* invalid(const Vec3r& centre, const Vec3r& semi_axes) {
        if (!detail::finite(centre) || !detail::finite(semi_axes)) return "non-finite coordinate";
        if (!(semi_axes.x > 0 && semi_axes.y > 0 && semi_axes.z > 0))
            return "semi-axes must be > 0";
        return nullptr;
    }

    /// centre +- semi_axes, rounded outward.
    Bbox3<Real> bounds() const {
        const Vec3d c(centre), s(semi_axes);
        return detail::real_box_outward({c - s, c + s}, (abs(c) + s) * gamma<double>(2));
    }

    bool intersect(const Ray& r, PrimHit& hit) const {
        const Vec3d s(semi_axes);
        const Vec3d f = (Vec3d(r.org) - Vec3d(centre)) / s, d = Vec3d(r.dir) / s;
        double t0, t1;
        if (!detail::quadric_roots(f, d, 1.0, t0, t1)) return false;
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

    /// Exact area 4 pi a b c R_G(a^-2, b^-2, c^-2) via Carlson's integrals (elliptic.hpp;
    /// relative error ~1e-15).
    double area() const {
        return detail::ellipsoid_area(semi_axes.x, semi_axes.y, semi_axes.z);
    }

    SurfaceRecord surface(const Ray& r, const PrimHit& hit) const {
        const Vec3d c(centre), s(semi_axes);
        const double t = detail::rebuild_t(hit.t, hit.b0);
        Vec3d q = (Vec3d(r.org) + Vec3d(r.dir) * t - c) / s;
        q = q / length(q);  // reprojection onto the unit sphere
        SurfaceRecord sr;
        detail::round_point(c + q * s, abs(c) + s, 10, sr.p, sr.p_error);
        sr.ng = detail::unit_real(q / s);  // gradient of the implicit function
        sr.ns = sr.ng;
        sr.uv = {detail::unit_interval(detail::phi_2pi(q.y, q.x) / kTwoPi),
                 detail::unit_interval(std::acos(clamp(q.z, -1.0, 1.0)) / kPi)};
        sr.material = material;
        return sr;
    }
};

}  // namespace ararat
