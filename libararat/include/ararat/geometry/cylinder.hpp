#pragma once
/// \file
/// Right circular cylinder from a base point to a top point (ARARAT `cyl b t r`, open, and
/// `ccyl b t r`, closed with two flat caps).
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

/// The cylinder of radius `radius` about the segment base -> top; with `capped`, also the two
/// discs closing it. ng points away from the axis on the side, along -axis on the base cap and
/// +axis on the top cap (outward for the closed cylinder; for the open one the side's normal is
/// still the outward one, whichever side the ray arrives from).
/// uv on the side: (phi / 2 pi, h / L) with phi measured in Frame<double>::from_normal(axis)
/// about the axis and h the height above the base (L = |top - base|); on a cap: the disc map
/// ((x / r + 1) / 2, (y / r + 1) / 2) in that same frame.
/// PrimHit: t, b0 = residual of t, b1 = part hit (0 side, 1 base cap, 2 top cap).
struct Cylinder {
    Vec3r base;
    Vec3r top{0, 0, 1};
    Real radius = 1;
    std::uint32_t material = 0;
    bool capped = false;

    /// nullptr if valid, else a message.
    static const char* invalid(const Vec3r& base, const Vec3r& top, Real radius) {
        if (!detail::finite(base) || !detail::finite(top) || !detail::finite(radius))
            return "non-finite coordinate";
        if (!(radius > 0)) return "radius must be > 0";
        if (length_squared(Vec3d(top) - Vec3d(base)) == 0) return "zero-length axis";
        return nullptr;
    }
    /// Cylinder from a base point and the axis vector base -> top.
    static Cylinder from_axis(const Vec3r& base, const Vec3r& axis, Real radius,
                              std::uint32_t material = 0, bool capped = false) {
        return Cylinder{base, base + axis, radius, material, capped};
    }

    /// Exact box of the two rim circles (half-extent r sqrt(1 - a_i^2) about each end), padded.
    Bbox3<Real> bounds() const {
        const Vec3d b(base), t(top), a = normalize(t - b);
        const double r = radius;
        Vec3d e;
        for (int i = 0; i < 3; ++i) e[i] = r * std::sqrt(std::max(0.0, 1.0 - a[i] * a[i]));
        const Bbox3<double> box{min(b, t) - e, max(b, t) + e};
        return detail::real_box_outward(box, (abs(b) + abs(t)) * gamma<double>(4) +
                                                 Vec3d(r * gamma<double>(16)));
    }

    bool intersect(const Ray& r, PrimHit& hit) const {
        const Vec3d b(base), axis = Vec3d(top) - b;
        const double len = length(axis);
        const Vec3d ah = axis / len;
        const Vec3d f = Vec3d(r.org) - b, d(r.dir);
        const double fa = dot(f, ah), da = dot(d, ah);
        const Vec3d fp = f - ah * fa, dp = d - ah * da;  // components across the axis
        const double r2 = double(radius) * double(radius);
        double best = kInf<double>;
        int part = -1;
        auto consider = [&](double t, int which) {
            if (t < best && Real(t) > r.t_min && Real(t) < r.t_max) {
                best = t;
                part = which;
            }
        };
        double t0, t1;
        if (detail::quadric_roots(fp, dp, r2, t0, t1)) {
            const double h0 = fa + t0 * da, h1 = fa + t1 * da;
            if (h0 >= 0 && h0 <= len) consider(t0, 0);
            if (h1 >= 0 && h1 <= len) consider(t1, 0);
        }
        if (capped && da != 0) {
            const double tb = -fa / da, tt = (len - fa) / da;
            const Vec3d qb = fp + dp * tb, qt = fp + dp * tt;
            if (dot(qb, qb) <= r2) consider(tb, 1);
            if (dot(qt, qt) <= r2) consider(tt, 2);
        }
        if (part < 0) return false;
        detail::accept_t(best, r, hit.t, hit.b0);
        hit.b1 = Real(part);
        return true;
    }

    bool occluded(const Ray& r) const {
        PrimHit h;
        return intersect(r, h);
    }

    /// 2 pi r L, plus 2 pi r^2 when capped.
    double area() const {
        const double r = radius, len = length(Vec3d(top) - Vec3d(base));
        return kTwoPi * r * len + (capped ? kTwoPi * r * r : 0.0);
    }

    SurfaceRecord surface(const Ray& r, const PrimHit& hit) const {
        const Vec3d b(base), axis = Vec3d(top) - b;
        const double len = length(axis), rad = radius;
        const Vec3d ah = axis / len;
        const double t = detail::rebuild_t(hit.t, hit.b0);
        const Vec3d q = Vec3d(r.org) + Vec3d(r.dir) * t - b;  // relative to the base
        const double h = dot(q, ah);
        Vec3d radial = q - ah * h;
        const Frame<double> fr = Frame<double>::from_normal(ah);
        SurfaceRecord s;
        const Vec3d scale = abs(b) + abs(axis) + Vec3d(rad);
        const int part = int(hit.b1);
        if (part == 0) {
            const double rl = length(radial);
            const Vec3d n = rl > 0 ? radial / rl : fr.s;
            const double hc = clamp(h, 0.0, len);
            detail::round_point(b + ah * hc + n * rad, scale, 10, s.p, s.p_error);
            s.ng = Vec3r(n);
            s.uv = {detail::unit_interval(detail::phi_2pi(dot(n, fr.t), dot(n, fr.s)) / kTwoPi),
                    detail::unit_interval(hc / len)};
        } else {
            const double hc = part == 1 ? 0.0 : len;
            detail::round_point(b + ah * hc + radial, scale, 10, s.p, s.p_error);
            s.ng = Vec3r(part == 1 ? -ah : ah);
            s.uv = {detail::unit_interval(0.5 * (dot(radial, fr.s) / rad + 1.0)),
                    detail::unit_interval(0.5 * (dot(radial, fr.t) / rad + 1.0))};
        }
        s.ns = s.ng;
        s.material = material;
        return s;
    }
};

}  // namespace ararat
