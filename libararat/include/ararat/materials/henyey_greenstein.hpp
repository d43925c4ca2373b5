#pragma once
/// \file
/// The Henyey–Greenstein phase function (Henyey & Greenstein 1941, ApJ 93, 70): its value,
/// exact inverse-CDF sampling and density. Pure math in double precision, no state.
///
/// Convention: theta is the angle between two PROPAGATION directions (the direction light
/// travels before and after scattering), so g > 0 is forward scattering, g < 0 backward and
/// g = 0 isotropic. Every function here assumes |g| < 1 (g = +-1 is a delta, not a density);
/// the caller checks it.
#include <cmath>

#include "ararat/core/frame.hpp"
#include "ararat/core/math.hpp"
#include "ararat/core/vec.hpp"

namespace ararat::brdf {

/// HG phase function per steradian, normalised over the sphere (its integral over all
/// directions is 1): (1/4 pi) (1 - g^2) / (1 + g^2 - 2 g cos_theta)^(3/2).
/// cos_theta: cosine of the angle between the propagation directions; |g| < 1. g = 0 gives
/// 1/(4 pi).
inline double hg_phase(double cos_theta, double g) {
    const double one_minus_g2 = (1.0 - g) * (1.0 + g);  // 1 - g^2 without cancellation near |g| = 1
    const double d = 1.0 + g * g - 2.0 * g * cos_theta;
    return one_minus_g2 / (4.0 * kPi * d * std::sqrt(d));
}

/// Samples a unit direction d with density hg_phase(dot(axis, d), g) per steradian, by the exact
/// inverse of the CDF of cos_theta (u1) and a uniform azimuth about axis (u2).
/// axis: the unit propagation direction of the incident light; |g| < 1; u1, u2 in [0, 1).
/// The CDF inverse, with xi = 2 u1 - 1 and s = (1 - g^2) / (1 + g xi), is
///   cos_theta = (1 + g^2 - s^2) / (2 g)
///             = (xi + g (3 + xi^2)/2 + g^2 xi - g^3 (1 - xi^2)/2) / (1 + g xi)^2.
/// The first form loses digits as g -> 0 (a difference of O(g) divided by g), the second as
/// |g| -> 1 near xi = -sign(g) (a difference of O((1 - |g|)^2)); the second is used for
/// |g| < 0.1, where it has no cancellation and becomes the uniform-sphere formula
/// cos_theta = 2 u1 - 1 at g = 0 (so no approximate fallback is needed), the first otherwise.
/// cos_theta is clamped into [-1, 1] against rounding.
inline Vec3d hg_sample(const Vec3d& axis, double g, double u1, double u2) {
    const double xi = 2.0 * u1 - 1.0;
    double cos_t;
    if (std::abs(g) < 0.1) {
        const double a = 1.0 + g * xi;
        cos_t = (xi + g * (0.5 * (3.0 + xi * xi) + g * (xi - 0.5 * g * (1.0 - xi * xi)))) / (a * a);
    } else {
        const double s = (1.0 - g) * (1.0 + g) / (1.0 + g * xi);
        cos_t = (1.0 + g * g - s * s) / (2.0 * g);
    }
    cos_t = clamp(cos_t, -1.0, 1.0);
    const double sin_t = safe_sqrt(1.0 - cos_t * cos_t);
    const double phi = kTwoPi * u2;
    return Frame<double>::from_normal(axis).to_world(
        {sin_t * std::cos(phi), sin_t * std::sin(phi), cos_t});
}

/// Density of hg_sample per steradian: hg_phase(dot(axis, d), g). axis and d unit vectors.
inline double hg_pdf(const Vec3d& axis, double g, const Vec3d& d) {
    return hg_phase(dot(axis, d), g);
}

}  // namespace ararat::brdf
