#pragma once
/// \file
/// Carlson's symmetric elliptic integrals R_F, R_D, R_G by the duplication algorithm (Carlson
/// 1995, "Numerical computation of real or complex elliptic integrals", Numer. Algorithms 10;
/// the stopping rule and series of Press et al., Numerical Recipes §6.11) and the surface area of
/// a triaxial ellipsoid, S = 4 pi a b c R_G(a^-2, b^-2, c^-2) (DLMF 19.33.1).
/// Accuracy: the tolerances below bound the truncation error of R_F by tol^6 / 4 < 1e-19 and of
/// R_D by 3 tol^6 < 1e-19 (relative); with rounding, the ellipsoid area is accurate to a few
/// 1e-15 relative (tests check 1e-12 against closed forms and independent quadrature).
#include <algorithm>
#include <cmath>

#include "ararat/core/math.hpp"

namespace ararat::detail {

/// R_F(x, y, z) = 1/2 int_0^inf dt / sqrt((t+x)(t+y)(t+z)); x, y, z >= 0, at most one zero.
inline double carlson_rf(double x, double y, double z) {
    constexpr double kTol = 0.0008, c1 = 1.0 / 24.0, c2 = 0.1, c3 = 3.0 / 44.0, c4 = 1.0 / 14.0;
    double ave = 1, dx = 0, dy = 0, dz = 0;
    for (int it = 0; it < 100; ++it) {
        const double sx = std::sqrt(x), sy = std::sqrt(y), sz = std::sqrt(z);
        const double lam = sx * (sy + sz) + sy * sz;
        x = 0.25 * (x + lam);
        y = 0.25 * (y + lam);
        z = 0.25 * (z + lam);
        ave = (x + y + z) / 3.0;
        dx = (ave - x) / ave;
        dy = (ave - y) / ave;
        dz = (ave - z) / ave;
        if (std::max({std::abs(dx), std::abs(dy), std::abs(dz)}) <= kTol) break;
    }
    const double e2 = dx * dy - dz * dz, e3 = dx * dy * dz;
    return (1.0 + (c1 * e2 - c2 - c3 * e3) * e2 + c4 * e3) / std::sqrt(ave);
}

/// R_D(x, y, z) = 3/2 int_0^inf dt / ((t+z) sqrt((t+x)(t+y)(t+z))); x, y >= 0 (not both 0), z > 0.
inline double carlson_rd(double x, double y, double z) {
    constexpr double kTol = 0.0005, c1 = 3.0 / 14.0, c2 = 1.0 / 6.0, c3 = 9.0 / 22.0,
                     c4 = 3.0 / 26.0, c5 = 0.25 * c3, c6 = 1.5 * c4;
    double sum = 0, fac = 1, ave = 1, dx = 0, dy = 0, dz = 0;
    for (int it = 0; it < 100; ++it) {
        const double sx = std::sqrt(x), sy = std::sqrt(y), sz = std::sqrt(z);
        const double lam = sx * (sy + sz) + sy * sz;
        sum += fac / (sz * (z + lam));
        fac *= 0.25;
        x = 0.25 * (x + lam);
        y = 0.25 * (y + lam);
        z = 0.25 * (z + lam);
        ave = 0.2 * (x + y + 3.0 * z);
        dx = (ave - x) / ave;
        dy = (ave - y) / ave;
        dz = (ave - z) / ave;
        if (std::max({std::abs(dx), std::abs(dy), std::abs(dz)}) <= kTol) break;
    }
    const double ea = dx * dy, eb = dz * dz, ec = ea - eb, ed = ea - 6.0 * eb, ee = ed + ec + ec;
    return 3.0 * sum + fac *
                           (1.0 + ed * (-c1 + c5 * ed - c6 * dz * ee) +
                            dz * (c2 * ee + dz * (-c3 * ec + dz * c4 * ea))) /
                           (ave * std::sqrt(ave));
}

/// R_G(x, y, z) = 1/2 [z R_F - (x-z)(y-z) R_D / 3 + sqrt(x y / z)] (DLMF 19.21.10), with the
/// arguments permuted so that z is the middle one: then (x-z)(y-z) <= 0 and no term cancels.
inline double carlson_rg(double x, double y, double z) {
    double v[3] = {x, y, z};
    std::sort(v, v + 3);
    const double lo = v[0], mid = v[1], hi = v[2];
    return 0.5 * (mid * carlson_rf(lo, hi, mid) - (lo - mid) * (hi - mid) * carlson_rd(lo, hi, mid) / 3.0 +
                  std::sqrt(lo * hi / mid));
}

/// Surface area of the ellipsoid with semi-axes a, b, c > 0.
inline double ellipsoid_area(double a, double b, double c) {
    return 4.0 * kPi * a * b * c * carlson_rg(1.0 / (a * a), 1.0 / (b * b), 1.0 / (c * c));
}

}  // namespace ararat::detail
