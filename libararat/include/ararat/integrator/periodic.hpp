#pragma once
/// \file
/// Periodic (infinite) scenes (docs/physics.md): a ray leaving the tile through a side face re-enters
/// through the opposite face. Wraps any geometry G with the integrator's geometry interface:
///   typename G::Hit; bool intersect(Ray&, Hit&) const; bool occluded(const Ray&) const;
///   SurfaceRecord surface(const Ray&, const Hit&) const; bool is_ground(const Hit&) const;
///   Bbox3<Real> finite_bounds() const (bounds of everything but infinite planes).
/// Primitives that stick out of the tile are seen through the opposite face too: each ray
/// segment inside the tile is also tested, shifted by one tile width, against the parts of the
/// geometry within reach (the shifted segment clipped to the finite bounds; usually empty).
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "ararat/core/math.hpp"
#include "ararat/core/ray.hpp"
#include "ararat/geometry/surface.hpp"

namespace ararat {

/// The tile [x0,x1] x [y0,y1] and the vertical extent [z0,z1] of everything in it.
struct Tile {
    Real x0 = 0, y0 = 0, x1 = 0, y1 = 0;
    Real z0 = 0, z1 = 0;
};

template <class G>
class PeriodicGeometry {
public:
    using Hit = typename G::Hit;
    /// Rays crossing more tile faces than this without hitting anything are taken as escaped
    /// (only exactly horizontal rays in an empty layer can get there).
    static constexpr int kMaxCrossings = 100000;

    PeriodicGeometry(const G& inner, const Tile& tile) : g_(inner), tile_(tile) {}

    /// Closest hit in the infinite repetition. On return `ray` holds the (possibly wrapped)
    /// origin of the last segment and t_max = the hit distance from it, so that
    /// surface(ray, hit) is consistent.
    bool intersect(Ray& ray, Hit& hit) const {
        wrap_origin(ray.org);
        for (int crossing = 0; crossing < kMaxCrossings; ++crossing) {
            int axis = -1;
            const Real t_exit = lateral_exit(ray, axis);
            Ray seg = ray;
            seg.t_max = std::min(ray.t_max, t_exit);
            if (segment_intersect(seg, hit)) {
                ray = seg;
                return true;
            }
            if (axis < 0 || t_exit >= ray.t_max) return false;
            if (!advance(ray, t_exit, axis)) return false;
        }
        return false;
    }

    bool occluded(const Ray& ray_in) const {
        Ray ray = ray_in;
        wrap_origin(ray.org);
        for (int crossing = 0; crossing < kMaxCrossings; ++crossing) {
            int axis = -1;
            const Real t_exit = lateral_exit(ray, axis);
            Ray seg = ray;
            seg.t_max = std::min(ray.t_max, t_exit);
            if (segment_occluded(seg)) return true;
            if (axis < 0 || t_exit >= ray.t_max) return false;
            if (!advance(ray, t_exit, axis)) return false;
        }
        return false;
    }

    [[gnu::always_inline]] SurfaceRecord surface(const Ray& ray, const Hit& hit) const { return g_.surface(ray, hit); }
    bool is_ground(const Hit& hit) const { return g_.is_ground(hit); }
    const Tile& tile() const { return tile_; }

    /// Moves a point into the tile (x, y modulo the tile size).
    void wrap_origin(Vec3r& p) const {
        const Real wx = tile_.x1 - tile_.x0, wy = tile_.y1 - tile_.y0;
        if (p.x < tile_.x0 || p.x > tile_.x1) p.x = tile_.x0 + wrap(p.x - tile_.x0, wx);
        if (p.y < tile_.y0 || p.y > tile_.y1) p.y = tile_.y0 + wrap(p.y - tile_.y0, wy);
    }

private:
    /// Closest hit on one in-tile segment over the central tile and its 8 neighbours. On a hit
    /// in a neighbour, seg is returned shifted (its origin in that neighbour's frame).
    bool segment_intersect(Ray& seg, Hit& hit) const {
        bool found = g_.intersect(seg, hit);
        int sx0, sx1, sy0, sy1;
        if (!neighbour_range(seg, sx0, sx1, sy0, sy1)) return found;
        const Bbox3<Real> b = g_.finite_bounds();
        const Real wx = tile_.x1 - tile_.x0, wy = tile_.y1 - tile_.y0;
        const Vec3r org0 = seg.org;
        const RayPrecomp<Real> pc(seg);  // direction only: the same for every shift
        for (int sx = sx0; sx <= sx1; ++sx)
            for (int sy = sy0; sy <= sy1; ++sy) {
                if (sx == 0 && sy == 0) continue;
                Ray s2 = seg;  // t_max = the closest hit so far
                s2.org = {org0.x + Real(sx) * wx, org0.y + Real(sy) * wy, org0.z};
                Real t_enter;
                if (!intersect_box(b, s2, pc, s2.t_max, t_enter)) continue;
                Hit h2;
                if (g_.intersect(s2, h2)) {
                    hit = h2;
                    seg = s2;
                    found = true;
                }
            }
        return found;
    }
    bool segment_occluded(const Ray& seg) const {
        if (g_.occluded(seg)) return true;
        int sx0, sx1, sy0, sy1;
        if (!neighbour_range(seg, sx0, sx1, sy0, sy1)) return false;
        const Bbox3<Real> b = g_.finite_bounds();
        const Real wx = tile_.x1 - tile_.x0, wy = tile_.y1 - tile_.y0;
        const RayPrecomp<Real> pc(seg);
        for (int sx = sx0; sx <= sx1; ++sx)
            for (int sy = sy0; sy <= sy1; ++sy) {
                if (sx == 0 && sy == 0) continue;
                Ray s2 = seg;
                s2.org.x += Real(sx) * wx;
                s2.org.y += Real(sy) * wy;
                Real t_enter;
                if (!intersect_box(b, s2, pc, s2.t_max, t_enter)) continue;
                if (g_.occluded(s2)) return true;
            }
        return false;
    }
    /// Which neighbour shifts (-1, 0, +1 per axis) can reach geometry for this in-tile segment:
    /// only those where the segment comes within the geometry's overhang of a tile face.
    /// Returns false when no shift can (the common case: nothing to test).
    bool neighbour_range(const Ray& seg, int& sx0, int& sx1, int& sy0, int& sy1) const {
        const Bbox3<Real> b = g_.finite_bounds();
        if (b.empty()) return false;
        // the segment's extent (its end is finite: the lateral exit or the closest hit so far)
        Real lo[2], hi[2];
        for (int a = 0; a < 2; ++a) {
            const Real o = seg.org[a], d = seg.dir[a];
            const Real e = (d == Real(0) || !(seg.t_max < kInf<Real>)) ? o : o + d * seg.t_max;
            lo[a] = std::min(o, e);
            hi[a] = std::max(o, e);
        }
        const Real wx = tile_.x1 - tile_.x0, wy = tile_.y1 - tile_.y0;
        // shift +w: the segment moved by +w overlaps [b.lo, b.hi] iff lo + w <= b.hi
        sx0 = hi[0] - wx >= b.lo.x ? -1 : 0;
        sx1 = lo[0] + wx <= b.hi.x ? 1 : 0;
        sy0 = hi[1] - wy >= b.lo.y ? -1 : 0;
        sy1 = lo[1] + wy <= b.hi.y ? 1 : 0;
        return sx0 != 0 || sx1 != 0 || sy0 != 0 || sy1 != 0;
    }

    static Real wrap(Real v, Real w) {
        Real r = std::fmod(v, w);
        if (r < 0) r += w;
        return r;
    }
    /// Distance to the lateral face through which the ray leaves the tile; axis 0/1, or -1 if
    /// the ray never leaves laterally (vertical ray).
    Real lateral_exit(const Ray& r, int& axis) const {
        Real t = kInf<Real>;
        axis = -1;
        if (r.dir.x != 0) {
            const Real tx = ((r.dir.x > 0 ? tile_.x1 : tile_.x0) - r.org.x) / r.dir.x;
            if (tx < t) { t = tx; axis = 0; }
        }
        if (r.dir.y != 0) {
            const Real ty = ((r.dir.y > 0 ? tile_.y1 : tile_.y0) - r.org.y) / r.dir.y;
            if (ty < t) { t = ty; axis = 1; }
        }
        return std::max(t, Real(0));
    }
    /// Moves the ray's origin to its exit point on `axis`, re-entered on the opposite face.
    /// Returns false when the ray has left the scene's vertical extent for good.
    bool advance(Ray& r, Real t_exit, int axis) const {
        Vec3r p = r.at(t_exit);
        if ((p.z > tile_.z1 && r.dir.z >= 0) || (p.z < tile_.z0 && r.dir.z <= 0)) return false;
        if (axis == 0) p.x = r.dir.x > 0 ? tile_.x0 : tile_.x1;
        else p.y = r.dir.y > 0 ? tile_.y0 : tile_.y1;
        // keep the other coordinate inside the tile despite rounding
        if (axis == 0) p.y = std::clamp(p.y, tile_.y0, tile_.y1);
        else p.x = std::clamp(p.x, tile_.x0, tile_.x1);
        r.org = p;
        if (r.t_max < kInf<Real>) r.t_max -= t_exit;
        r.t_min = 0;
        return true;
    }

    const G& g_;
    Tile tile_;
};

}  // namespace ararat
