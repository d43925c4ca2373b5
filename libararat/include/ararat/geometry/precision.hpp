#pragma once
/// \file
/// Numerics shared by the primitive headers: conservative conversion of double boxes to Real,
/// splitting a double ray parameter into Real + residual (so that phase two recovers the hit in
/// double), rigorous error boxes for points rounded to Real, and the robust ray-quadric root
/// solver of Haines et al. 2019 ("Precision improvements for ray/sphere intersection", Ray
/// Tracing Gems ch. 7).
///
/// Policy: primitives are *stored* in Real (float by default) but every quadric, disc and plane
/// computation is carried out in double on the exactly-converted Real data, so that the hit
/// parameter, the hit point and the normal are accurate to ~1e-16 relative to the scene scale;
/// only the final rounding to Real enters the error bounds (pbrt-v4 §6.8). Triangles use the
/// watertight Real test (triangle.hpp). Scalar double arithmetic costs about the same as float
/// on x86-64; this buys robustness (very large spheres, thin cylinders, offsets from the origin)
/// without per-primitive epsilons.
///
/// Floating-point contraction (FMA fusion) must be off for the watertight triangle test; the
/// project compiles with -std=c++20 (ISO mode), where GCC and Clang default to
/// -ffp-contract=off/on-within-statement respectively.
#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "ararat/core/bbox.hpp"
#include "ararat/core/math.hpp"
#include "ararat/core/ray.hpp"
#include "ararat/core/vec.hpp"

namespace ararat::detail {

/// Box in Real that contains the double box b padded on every side by pad_abs[i]
/// (an absolute bound on the rounding error with which b was computed).
inline Bbox3<Real> real_box_outward(const Bbox3<double>& b, const Vec3d& pad_abs) {
    Bbox3<Real> r;
    for (int i = 0; i < 3; ++i) {
        const double lo = b.lo[i] - pad_abs[i], hi = b.hi[i] + pad_abs[i];
        Real rl = Real(lo), rh = Real(hi);
        if (double(rl) > lo) rl = next_float_down(rl);
        if (double(rh) < hi) rh = next_float_up(rh);
        r.lo[i] = rl;
        r.hi[i] = rh;
    }
    return r;
}

/// Accept a double root t_d if its Real rounding lies strictly inside (t_min, t_max).
/// Writes the rounding and its residual (t_d - t) so that phase two can rebuild t_d.
inline bool accept_t(double t_d, const Ray& r, Real& t, Real& residual) {
    const Real tr = Real(t_d);
    if (!(tr > r.t_min && tr < r.t_max)) return false;  // also rejects NaN
    t = tr;
    residual = Real(t_d - double(tr));
    return true;
}

/// The double ray parameter stored by accept_t (t + residual).
inline double rebuild_t(Real t, Real residual) { return double(t) + double(residual); }

/// Round a double point to Real and return a conservative per-axis bound on |p_real - p_true|,
/// where p_d is within gamma<double>(n_double) * scale_abs[i] of p_true on each axis.
[[gnu::always_inline]] inline void round_point(const Vec3d& p_d, const Vec3d& scale_abs, int n_double, Vec3r& p,
                        Vec3r& p_error) {
    p = Vec3r(p_d);
    for (int i = 0; i < 3; ++i) {
        const double rounding = std::abs(double(p[i]) - p_d[i]);
        const double e = rounding + gamma<double>(n_double) * scale_abs[i];
        Real er = Real(e);
        if (double(er) < e) er = next_float_up(er);
        // never report an exact zero: the stored geometry itself was rounded at load, and
        // offset_ray_origin relies on a non-zero push.
        p_error[i] = std::max(er, std::numeric_limits<Real>::denorm_min());
    }
}

/// Unit vector in Real from a non-zero double vector.
inline Vec3r unit_real(const Vec3d& v) { return Vec3r(v / length(v)); }

/// Roots t0 <= t1 of |f + t d|^2 = r2 (f: origin relative to the centre), computed without the
/// catastrophic cancellation of b^2 - 4ac: the discriminant is a (r2 - |f - (f.d/a) d|^2)
/// (Haines et al. 2019, eq. 10) and the second root comes from Vieta's formula c/q.
/// Returns false when the line misses (or d == 0).
inline bool quadric_roots(const Vec3d& f, const Vec3d& d, double r2, double& t0, double& t1) {
    const double a = dot(d, d);
    if (!(a > 0)) return false;
    const double b = dot(f, d);  // half of the usual b
    const Vec3d l = f - d * (b / a);
    const double disc = a * (r2 - dot(l, l));
    if (!(disc >= 0)) return false;
    const double q = -(b + std::copysign(std::sqrt(disc), b));
    const double c = dot(f, f) - r2;
    t0 = q / a;
    t1 = q != 0 ? c / q : t0;
    if (t0 > t1) std::swap(t0, t1);
    return true;
}

/// Angle atan2(y, x) mapped to [0, 2 pi).
inline double phi_2pi(double y, double x) {
    double phi = std::atan2(y, x);
    if (phi < 0) phi += kTwoPi;
    return phi;
}

/// Clamp a double in [0,1] and round to Real (for uv).
inline Real unit_interval(double v) { return Real(clamp(v, 0.0, 1.0)); }

inline bool finite(const Vec3r& v) { return is_finite(v); }
inline bool finite(Real v) { return std::isfinite(v); }

}  // namespace ararat::detail
