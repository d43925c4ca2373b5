#pragma once
/// \file
/// Infinite plane: a point on it and a unit normal (ARARAT `plane n p`). Planes have infinite
/// bounds and are kept outside the bounding-box hierarchy (the scene tests them separately).
#include <cmath>
#include <cstdint>
#include <limits>

#include "ararat/core/bbox.hpp"
#include "ararat/core/frame.hpp"
#include "ararat/core/math.hpp"
#include "ararat/core/ray.hpp"
#include "ararat/core/vec.hpp"
#include "ararat/geometry/precision.hpp"
#include "ararat/geometry/surface.hpp"

namespace ararat {

/// The plane {x : (x - point).normal = 0}; ng is the stated normal on both sides.
/// uv = fractional parts of the hit's local coordinates in metres, in the frame
/// Frame<Real>::from_normal(normal) about `point`: a material map tiles every 1 m x 1 m.
/// PrimHit: t, b0 = residual of t, b1 unused. A ray lying in the plane misses.
struct Plane {
    Vec3r point;
    Vec3r normal{0, 0, 1};
    std::uint32_t material = 0;

    static const char* invalid(const Vec3r& point, const Vec3r& normal) {
        if (!detail::finite(point) || !detail::finite(normal)) return "non-finite coordinate";
        if (length_squared(Vec3d(normal)) == 0) return "zero-length normal";
        return nullptr;
    }
    /// Plane with the normal direction normalised (precondition: invalid(...) == nullptr).
    static Plane make(const Vec3r& point, const Vec3r& normal_dir, std::uint32_t material = 0) {
        return Plane{point, detail::unit_real(Vec3d(normal_dir)), material};
    }

    /// The infinite box (-inf, +inf)^3.
    Bbox3<Real> bounds() const { return {Vec3r(-kInf<Real>), Vec3r(kInf<Real>)}; }

    bool intersect(const Ray& r, PrimHit& hit) const {
        const Vec3d n(normal), d(r.dir), f = Vec3d(r.org) - Vec3d(point);
        const double dn = dot(d, n);
        if (dn == 0) return false;
        if (!detail::accept_t(-dot(f, n) / dn, r, hit.t, hit.b0)) return false;
        hit.b1 = 0;
        return true;
    }

    bool occluded(const Ray& r) const {
        PrimHit h;
        return intersect(r, h);
    }

    /// +infinity.
    double area() const { return std::numeric_limits<double>::infinity(); }

    SurfaceRecord surface(const Ray& r, const PrimHit& hit) const {
        const Vec3d c(point), nd = normalize(Vec3d(normal));
        const double t = detail::rebuild_t(hit.t, hit.b0);
        Vec3d q = Vec3d(r.org) + Vec3d(r.dir) * t - c;
        q = q - nd * dot(q, nd);
        SurfaceRecord s;
        detail::round_point(c + q, abs(c) + abs(q), 8, s.p, s.p_error);
        s.ng = normal;
        s.ns = normal;
        const Frame<Real> fr = Frame<Real>::from_normal(normal);
        const double x = dot(q, Vec3d(fr.s)), y = dot(q, Vec3d(fr.t));
        s.uv = {detail::unit_interval(x - std::floor(x)), detail::unit_interval(y - std::floor(y))};
        s.dpdu = fr.s;  // (u,v) advance 1 per metre along the frame's tangents
        s.dpdv = fr.t;
        s.material = material;
        return s;
    }
};

}  // namespace ararat
