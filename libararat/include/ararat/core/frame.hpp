#pragma once
/// \file
/// Orthonormal frames: local (s, t, n) coordinates around a unit normal.
#include <cmath>

#include "ararat/core/vec.hpp"

namespace ararat {

/// Right-handed orthonormal basis (s, t, n). Local z is n.
template <class T>
struct Frame {
    Vec3<T> s{T(1), T(0), T(0)}, t{T(0), T(1), T(0)}, n{T(0), T(0), T(1)};

    /// Basis around a unit vector n, continuous almost everywhere and branch-free
    /// (Duff et al. 2017, "Building an orthonormal basis, revisited", JCGT 6(1)).
    static Frame from_normal(Vec3<T> n) {
        const T sign = std::copysign(T(1), n.z);
        const T a = T(-1) / (sign + n.z);
        const T b = n.x * n.y * a;
        Frame f;
        f.s = {T(1) + sign * n.x * n.x * a, sign * b, -sign * n.x};
        f.t = {b, sign + n.y * n.y * a, -n.y};
        f.n = n;
        return f;
    }
    constexpr Vec3<T> to_local(Vec3<T> v) const { return {dot(v, s), dot(v, t), dot(v, n)}; }
    constexpr Vec3<T> to_world(Vec3<T> v) const { return s * v.x + t * v.y + n * v.z; }
};

}  // namespace ararat
