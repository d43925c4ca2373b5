#pragma once
// A tiny brute-force geometry for integrator tests (independent of the hierarchy): horizontal
// ground planes and two-sided discs, exact intersection in double, rounded to Real.
#include <cmath>
#include <vector>

#include "ararat/core/bbox.hpp"
#include "ararat/core/frame.hpp"
#include "ararat/core/ray.hpp"
#include "ararat/geometry/surface.hpp"

namespace ararat::test {

struct BruteDisc {
    Vec3d c, n;
    double r;
    std::uint32_t material;
};

struct BruteGeometry {
    struct Hit {
        int index = -1;  // -1 ground, >= 0 disc
        double t = 0;
    };
    bool has_ground = true;
    double ground_z = 0;
    std::uint32_t ground_material = 0;
    std::vector<BruteDisc> discs;

    bool intersect(Ray& ray, Hit& hit) const {
        bool found = false;
        const Vec3d o(ray.org), d(ray.dir);
        double best = double(ray.t_max);
        if (has_ground && d.z != 0) {
            const double t = (ground_z - o.z) / d.z;
            if (t > double(ray.t_min) && t < best) { best = t; hit = {-1, t}; found = true; }
        }
        for (std::size_t i = 0; i < discs.size(); ++i) {
            const auto& k = discs[i];
            const double dn = dot(d, k.n);
            if (dn == 0) continue;
            const double t = dot(k.c - o, k.n) / dn;
            if (!(t > double(ray.t_min) && t < best)) continue;
            const Vec3d p = o + d * t;
            if (length_squared(p - k.c) > k.r * k.r) continue;
            best = t;
            hit = {int(i), t};
            found = true;
        }
        if (found) ray.t_max = Real(best);
        return found;
    }
    bool occluded(const Ray& ray) const {
        Ray r = ray;
        Hit h;
        return intersect(r, h);
    }
    SurfaceRecord surface(const Ray& ray, const Hit& hit) const {
        SurfaceRecord s;
        const Vec3d p = Vec3d(ray.org) + Vec3d(ray.dir) * hit.t;
        s.p = Vec3r(p);
        s.p_error = abs(s.p) * Real(8 * kMachineEps<Real>) + Vec3r(Real(1e-6));
        if (hit.index < 0) {
            s.ng = s.ns = {0, 0, 1};
            s.p.z = Real(ground_z);
            s.material = ground_material;
        } else {
            s.ng = s.ns = Vec3r(discs[std::size_t(hit.index)].n);
            s.material = discs[std::size_t(hit.index)].material;
        }
        return s;
    }
    bool is_ground(const Hit& h) const { return h.index < 0; }
    Bbox3<Real> finite_bounds() const {
        Bbox3<Real> b;
        for (const auto& k : discs) {
            b.extend(Vec3r(k.c - Vec3d(k.r)));
            b.extend(Vec3r(k.c + Vec3d(k.r)));
        }
        return b;
    }
};

}  // namespace ararat::test
