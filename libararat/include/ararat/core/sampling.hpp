#pragma once
/// \file
/// Sampling warps from the unit square and their densities (solid-angle or area measure).
/// Every warp here has a chi-square test against its pdf in tests/statistical/.
#include <cmath>

#include "ararat/core/math.hpp"
#include "ararat/core/vec.hpp"

namespace ararat {

/// Cosine-weighted direction about +z, ARARAT's form (Lewis & Muller 1992):
/// theta = asin(sqrt(u1)), phi = 2 pi u2. pdf = cos(theta) / pi per steradian.
template <class T>
inline Vec3<T> sample_cosine_hemisphere(T u1, T u2) {
    const T sin_t = std::sqrt(u1);
    const T cos_t = safe_sqrt(T(1) - u1);
    const T phi = T(kTwoPi) * u2;
    return {sin_t * std::cos(phi), sin_t * std::sin(phi), cos_t};
}
template <class T>
constexpr T cosine_hemisphere_pdf(T cos_theta) { return cos_theta > T(0) ? cos_theta * T(kInvPi) : T(0); }

/// Uniform direction on the unit sphere (Archimedes: z uniform in [-1, 1]). pdf = 1/(4 pi).
template <class T>
inline Vec3<T> sample_uniform_sphere(T u1, T u2) {
    const T z = T(1) - T(2) * u1;
    const T r = safe_sqrt(T(1) - z * z);
    const T phi = T(kTwoPi) * u2;
    return {r * std::cos(phi), r * std::sin(phi), z};
}
template <class T>
constexpr T uniform_sphere_pdf() { return T(1) / T(4 * kPi); }

/// Uniform direction on the +z hemisphere. pdf = 1/(2 pi).
template <class T>
inline Vec3<T> sample_uniform_hemisphere(T u1, T u2) {
    const T z = u1;
    const T r = safe_sqrt(T(1) - z * z);
    const T phi = T(kTwoPi) * u2;
    return {r * std::cos(phi), r * std::sin(phi), z};
}
template <class T>
constexpr T uniform_hemisphere_pdf() { return T(1) / T(kTwoPi); }

/// Uniform point on the unit disc, concentric map (Shirley & Chiu 1997): low distortion,
/// so stratified squares stay compact. pdf = 1/pi per unit area.
template <class T>
inline Vec2<T> sample_uniform_disc(T u1, T u2) {
    const T a = T(2) * u1 - T(1), b = T(2) * u2 - T(1);
    if (a == T(0) && b == T(0)) return {T(0), T(0)};
    T r, phi;
    if (std::abs(a) > std::abs(b)) {
        r = a;
        phi = T(kPi / 4) * (b / a);
    } else {
        r = b;
        phi = T(kPi / 2) - T(kPi / 4) * (a / b);
    }
    return {r * std::cos(phi), r * std::sin(phi)};
}
template <class T>
constexpr T uniform_disc_pdf() { return T(kInvPi); }

/// Uniform direction in the cone of half-angle theta_max about +z. pdf = 1/(2 pi (1 - cos_max)).
template <class T>
inline Vec3<T> sample_uniform_cone(T u1, T u2, T cos_theta_max) {
    const T cos_t = (T(1) - u1) + u1 * cos_theta_max;
    const T sin_t = safe_sqrt(T(1) - cos_t * cos_t);
    const T phi = T(kTwoPi) * u2;
    return {sin_t * std::cos(phi), sin_t * std::sin(phi), cos_t};
}
template <class T>
constexpr T uniform_cone_pdf(T cos_theta_max) { return T(1) / (T(kTwoPi) * (T(1) - cos_theta_max)); }

}  // namespace ararat
