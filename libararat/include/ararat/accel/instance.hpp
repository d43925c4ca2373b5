#pragma once
/// \file
/// Clones as instances (clones are data, docs/architecture.md; tinybvh-style plain data): a
/// prototype index, the transform both ways in tracing precision, and the world box. Rays move
/// into prototype space; the direction is *not* renormalised, so the ray parameter t means the
/// same point in both spaces and hits from different instances compare directly.
#include <cmath>
#include <cstdint>

#include "ararat/core/bbox.hpp"
#include "ararat/core/math.hpp"
#include "ararat/core/ray.hpp"
#include "ararat/core/transform.hpp"

namespace ararat::accel {

struct Instance {
    Affine3<Real> world_to_local, local_to_world;
    std::uint32_t prototype = 0;
    /// Contains the prototype's bounds mapped to world, padded for the rounding of the ray
    /// transform (see make_instance), so that a parent hierarchy never culls a hit the
    /// prototype's own hierarchy would find.
    Bbox3<Real> world_bounds;
};

/// Instance of `prototype` placed by local_to_world (double; must be invertible), whose
/// prototype-space bounds are local_bounds. The world box is computed in double (Arvo 1990)
/// and padded by a relative 2^-18 of the coordinates' magnitude (about 16 float ulps): more than
/// the few float roundings of moving a ray, so boundary hits are not lost by the parent's box
/// test (except, in principle, for rays whose origin is > ~1000 box sizes away).
inline Instance make_instance(const Transform& local_to_world, std::uint32_t prototype,
                              const Bbox3<Real>& local_bounds) {
    Instance inst;
    inst.prototype = prototype;
    inst.local_to_world = Affine3<Real>(local_to_world);
    inst.world_to_local = Affine3<Real>(local_to_world.inverse());
    if (local_bounds.empty()) return inst;  // world_bounds stays empty: never entered
    const Bbox3<double> wb = local_to_world.apply_box(Bbox3<double>(local_bounds));
    Bbox3<double> padded = wb;
    for (int i = 0; i < 3; ++i) {
        const double mag = std::max(std::abs(wb.lo[i]), std::abs(wb.hi[i])) + (wb.hi[i] - wb.lo[i]);
        const double pad = mag * 0x1p-18;
        padded.lo[i] -= pad;
        padded.hi[i] += pad;
    }
    if constexpr (sizeof(Real) == sizeof(float)) {
        inst.world_bounds = Bbox3<Real>(conservative_float_box(padded));
    } else {
        inst.world_bounds = Bbox3<Real>(padded);
    }
    return inst;
}

/// The ray in prototype space: origin and direction by world_to_local, same t range.
inline Ray to_local(const Instance& inst, const Ray& r) {
    Ray l;
    l.org = inst.world_to_local.point(r.org);
    l.dir = inst.world_to_local.vector(r.dir);
    l.t_min = r.t_min;
    l.t_max = r.t_max;
    return l;
}

}  // namespace ararat::accel
