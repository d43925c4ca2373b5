#pragma once
/// \file
/// Axis-aligned boxes and the robust ray-box slab test.
#include <algorithm>

#include "ararat/core/math.hpp"
#include "ararat/core/vec.hpp"

namespace ararat {

template <class T>
struct Bbox3 {
    /// An empty box (lo = +inf, hi = -inf): extending it with anything gives that thing.
    Vec3<T> lo{kInf<T>}, hi{-kInf<T>};

    constexpr Bbox3() = default;
    constexpr Bbox3(Vec3<T> lo_, Vec3<T> hi_) : lo(lo_), hi(hi_) {}
    static constexpr Bbox3 from_point(Vec3<T> p) { return {p, p}; }
    template <class U>
    constexpr explicit Bbox3(const Bbox3<U>& o) : lo(Vec3<T>(o.lo)), hi(Vec3<T>(o.hi)) {}

    constexpr bool empty() const { return lo.x > hi.x || lo.y > hi.y || lo.z > hi.z; }
    constexpr Bbox3& extend(Vec3<T> p) { lo = min(lo, p); hi = max(hi, p); return *this; }
    constexpr Bbox3& extend(const Bbox3& b) { lo = min(lo, b.lo); hi = max(hi, b.hi); return *this; }
    constexpr Vec3<T> diagonal() const { return hi - lo; }
    constexpr Vec3<T> center() const { return (lo + hi) * T(0.5); }
    /// Surface area; 0 for an empty box.
    constexpr T half_area() const {
        if (empty()) return T(0);
        const Vec3<T> d = diagonal();
        return d.x * d.y + d.y * d.z + d.z * d.x;
    }
    constexpr T area() const { return T(2) * half_area(); }
    constexpr bool contains(Vec3<T> p) const {
        return p.x >= lo.x && p.x <= hi.x && p.y >= lo.y && p.y <= hi.y && p.z >= lo.z && p.z <= hi.z;
    }
    constexpr bool overlaps(const Bbox3& b) const {
        return lo.x <= b.hi.x && hi.x >= b.lo.x && lo.y <= b.hi.y && hi.y >= b.lo.y &&
               lo.z <= b.hi.z && hi.z >= b.lo.z;
    }
    friend constexpr bool operator==(const Bbox3&, const Bbox3&) = default;
};

template <class T>
constexpr Bbox3<T> merge(Bbox3<T> a, const Bbox3<T>& b) { return a.extend(b); }

/// Box padded outward by one ulp on every side (conservative conversion of double bounds).
inline Bbox3<float> conservative_float_box(const Bbox3<double>& b) {
    Bbox3<float> r;
    for (int i = 0; i < 3; ++i) {
        float lo = float(b.lo[i]), hi = float(b.hi[i]);
        if (double(lo) > b.lo[i]) lo = next_float_down(lo);
        if (double(hi) < b.hi[i]) hi = next_float_up(hi);
        r.lo[i] = lo;
        r.hi[i] = hi;
    }
    return r;
}

}  // namespace ararat
