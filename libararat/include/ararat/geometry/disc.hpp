#pragma once
/// \file
/// Two-sided flat disc: centre, unit normal, radius (ARARAT `disc c n r`, the usual leaf).
#include <cmath>
#include <cstdint>

#include "ararat/core/bbox.hpp"
#include "ararat/core/frame.hpp"
#include "ararat/core/math.hpp"
#include "ararat/core/ray.hpp"
#include "ararat/core/vec.hpp"
#include "ararat/geometry/precision.hpp"
#include "ararat/geometry/surface.hpp"

namespace ararat {

/// The disc {x : (x - centre).normal = 0, |x - centre| <= radius}. `normal` is unit length
/// (use Disc::make to normalise an arbitrary direction); ng is always the stated normal, on
/// whichever side the ray arrives (two-sided: the integrator picks the side).
/// uv = ((x / r + 1) / 2, (y / r + 1) / 2) where (x, y) are the hit's coordinates in the disc's
/// local frame Frame<Real>::from_normal(normal) (Duff et al. 2017), so u, v in [0, 1] and the
/// centre maps to (0.5, 0.5).
/// PrimHit: t, b0 = residual of t, b1 unused. A ray lying in the disc's plane misses.
struct Disc {
    Vec3r centre;
    Vec3r normal{0, 0, 1};
    Real radius = 1;
    std::uint32_t material = 0;

    /// nullptr if valid, else a message. normal may have any non-zero length.
    static const char* invalid(const Vec3r& centre, const Vec3r& normal, Real radius) {
        if (!detail::finite(centre) || !detail::finite(normal) || !detail::finite(radius))
            return "non-finite coordinate";
        if (!(radius > 0)) return "radius must be > 0";
        if (length_squared(Vec3d(normal)) == 0) return "zero-length normal";
        return nullptr;
    }
    /// Disc with the normal direction normalised (precondition: invalid(...) == nullptr).
    static Disc make(const Vec3r& centre, const Vec3r& normal_dir, Real radius,
                     std::uint32_t material = 0) {
        return Disc{centre, detail::unit_real(Vec3d(normal_dir)), radius, material};
    }

    /// Exact box of the rim circle: half-extent on axis i is r sqrt(1 - n_i^2); padded outward.
    Bbox3<Real> bounds() const {
        const Vec3d c(centre), n = normalize(Vec3d(normal));
        const double r = radius;
        Vec3d e;
        for (int i = 0; i < 3; ++i) e[i] = r * std::sqrt(std::max(0.0, 1.0 - n[i] * n[i]));
        return detail::real_box_outward({c - e, c + e},
                                        abs(c) * gamma<double>(4) + Vec3d(r * gamma<double>(16)));
    }

    bool intersect(const Ray& r, PrimHit& hit) const {
        const Vec3d n(normal), d(r.dir), f = Vec3d(r.org) - Vec3d(centre);
        const double dn = dot(d, n);
        if (dn == 0) return false;
        const double t = -dot(f, n) / dn;
        const Vec3d q = f + d * t;  // hit relative to the centre
        if (!(dot(q, q) <= double(radius) * double(radius))) return false;  // inclusive rim
        if (!detail::accept_t(t, r, hit.t, hit.b0)) return false;
        hit.b1 = 0;
        return true;
    }

    bool occluded(const Ray& r) const {
        PrimHit h;
        return intersect(r, h);
    }

    /// One-sided area pi r^2.
    double area() const { return kPi * double(radius) * double(radius); }

    SurfaceRecord surface(const Ray& r, const PrimHit& hit) const {
        const Vec3d c(centre), nd = normalize(Vec3d(normal));
        const double t = detail::rebuild_t(hit.t, hit.b0);
        Vec3d q = Vec3d(r.org) + Vec3d(r.dir) * t - c;
        q = q - nd * dot(q, nd);  // project onto the plane
        SurfaceRecord s;
        detail::round_point(c + q, abs(c) + Vec3d(double(radius)), 8, s.p, s.p_error);
        s.ng = normal;
        s.ns = normal;
        const Frame<Real> fr = Frame<Real>::from_normal(normal);
        const Vec3d fs(fr.s), ft(fr.t);
        const double inv_r = 1.0 / double(radius);
        s.uv = {detail::unit_interval(0.5 * (dot(q, fs) * inv_r + 1.0)),
                detail::unit_interval(0.5 * (dot(q, ft) * inv_r + 1.0))};
        s.dpdu = fr.s * (Real(2) * radius);
        s.dpdv = fr.t * (Real(2) * radius);
        s.material = material;
        return s;
    }
};

}  // namespace ararat
