#pragma once
/// \file
/// Rays and the per-ray data precomputed once for box traversal.
#include <cstdint>

#include "ararat/core/bbox.hpp"
#include "ararat/core/math.hpp"
#include "ararat/core/vec.hpp"

namespace ararat {

/// A ray o + t d with t in [t_min, t_max]. d need not be unit length unless a caller says so.
template <class T>
struct RayT {
    Vec3<T> org;
    Vec3<T> dir;
    T t_min = T(0);
    T t_max = kInf<T>;
    constexpr Vec3<T> at(T t) const { return org + dir * t; }
};
using Ray = RayT<Real>;
using Rayd = RayT<double>;

/// Reciprocal direction and octant, computed once per ray (Kay & Kajiya 1986 slab selection:
/// for each axis, which box face is "near" depends only on the sign of the direction).
template <class T>
struct RayPrecomp {
    Vec3<T> inv_dir;
    /// Scaled-up inverse for a conservative far bound (Ize 2013, "Robust BVH ray traversal").
    Vec3<T> inv_dir_up;
    std::uint32_t octant[3];  ///< 1 if dir[i] < 0: the near face on axis i is hi
    explicit RayPrecomp(const RayT<T>& r) {
        for (int i = 0; i < 3; ++i) {
            // 1/±0 gives ±inf; the slab test below never multiplies inf by 0 because it
            // subtracts the origin first and the box-origin difference is finite.
            const T d = r.dir[i];
            inv_dir[i] = T(1) / d;
            inv_dir_up[i] = inv_dir[i] * (T(1) + T(2) * gamma<T>(3));
            octant[i] = std::signbit(d) ? 1u : 0u;
        }
    }
};

/// Robust slab test of a ray against a box (Williams et al. 2005 with Ize 2013 rounding).
/// Returns true and the entry distance when [t_min, t_max] overlaps the box.
/// NaN-free: when dir[i] == 0 and the origin lies exactly on a face, (lo - o) * inf is
/// 0 * inf = NaN; the max/min below are written so that NaN never wins (the comparison
/// with NaN is false and keeps the other operand).
template <class T>
inline bool intersect_box(const Bbox3<T>& b, const RayT<T>& r, const RayPrecomp<T>& p, T t_max,
                          T& t_entry) {
    T t0 = r.t_min, t1 = t_max;
    for (int i = 0; i < 3; ++i) {
        const T near_plane = p.octant[i] ? b.hi[i] : b.lo[i];
        const T far_plane = p.octant[i] ? b.lo[i] : b.hi[i];
        const T tn = (near_plane - r.org[i]) * p.inv_dir[i];
        const T tf = (far_plane - r.org[i]) * p.inv_dir_up[i];
        t0 = tn > t0 ? tn : t0;
        t1 = tf < t1 ? tf : t1;
    }
    t_entry = t0;
    return t0 <= t1;
}

}  // namespace ararat
