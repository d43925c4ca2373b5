#pragma once
/// \file
/// The sun: a point source or a uniform solar disc of given angular radius (docs/physics.md).
/// Shadow rays sample its direction; the contribution of an unoccluded shadow ray is
/// E_sun w f |S.N| with f = rho/pi or tau/pi (Lewis & Muller 1992) and w = sample_weight().
#include <cmath>

#include "ararat/core/frame.hpp"
#include "ararat/core/math.hpp"
#include "ararat/core/sampling.hpp"
#include "ararat/core/spectrum.hpp"
#include "ararat/core/vec.hpp"

namespace ararat {

struct Sun {
    Vec3d direction{0, 0, 1};   ///< unit vector towards the sun (docs/physics.md angles)
    double half_angle_rad = 0;  ///< 0: point source
    Tabulated irradiance;       ///< E_sun(lambda) on a plane normal to the beam; empty = off
    Frame<double> frame = Frame<double>::from_normal({0, 0, 1});

    static Sun from_angles(double zenith_deg, double azimuth_deg, double half_angle_deg, Tabulated e) {
        Sun s;
        s.direction = direction_from_angles(radians(zenith_deg), radians(azimuth_deg));
        s.half_angle_rad = radians(half_angle_deg);
        s.irradiance = std::move(e);
        s.frame = Frame<double>::from_normal(s.direction);
        return s;
    }
    bool enabled() const {
        if (irradiance.y.empty()) return false;
        for (double v : irradiance.y)
            if (v > 0) return true;
        return false;
    }
    /// A direction towards the sun: exact for a point source, uniform over the disc's solid
    /// angle otherwise. Weight every sample by sample_weight().
    Vec3r sample_direction(float u1, float u2) const {
        if (half_angle_rad <= 0) return Vec3r(direction);
        const Vec3d local = sample_uniform_cone<double>(u1, u2, std::cos(half_angle_rad));
        return Vec3r(normalize(frame.to_world(local)));
    }
    /// What one shadow-ray sample carries, in units of E: a uniform disc of half-angle alpha
    /// whose normal irradiance is E has radiance L = E / (pi sin^2 alpha); a sample uniform
    /// over its solid angle Omega = 2 pi (1 - cos alpha) carries L Omega = 2E / (1 + cos alpha).
    /// 1 for a point source.
    double sample_weight() const {
        if (half_angle_rad <= 0) return 1.0;
        return 2.0 / (1.0 + std::cos(half_angle_rad));
    }
    /// Irradiance on a horizontal plane per unit E: the integral of L max(0, z) over the disc,
    /// over E. cos(theta_sun) for a point source and for a disc entirely above the horizon; a
    /// disc partly below the horizon is clipped. On the ring at angle theta' from the disc
    /// centre, z = A + B cos(psi) with A = cos(theta') z_c, B = sin(theta') sin(theta_c), and the
    /// integral of max(0, z) over psi is closed-form; the rings are summed by Gauss-Legendre
    /// quadrature in cos(theta') (256 panels of 16 nodes; the unit test checks it against a
    /// brute-force quadrature of the cone to 1e-5).
    double horizontal_factor() const {
        const double zc = direction.z;
        if (half_angle_rad <= 0) return std::max(0.0, zc);
        const double ca = std::cos(half_angle_rad), sa = std::sin(half_angle_rad);
        const double s_c = std::sqrt(std::max(0.0, 1 - zc * zc));
        if (zc * ca - s_c * sa >= 0) return zc;   // the whole disc is above the horizon
        if (zc * ca + s_c * sa <= 0) return 0.0;  // the whole disc is below it
        auto ring = [&](double mu) {              // integral over psi of max(0, A + B cos psi)
            const double a = mu * zc, b = std::sqrt(std::max(0.0, 1 - mu * mu)) * s_c;
            if (a >= b) return kTwoPi * a;
            if (a <= -b) return 0.0;
            const double psi0 = std::acos(-a / b);
            return 2 * (a * psi0 + b * std::sin(psi0));
        };
        static constexpr double kX[8] = {0.0950125098376374, 0.2816035507792589, 0.4580167776572274,
                                         0.6178762444026438, 0.7554044083550030, 0.8656312023878318,
                                         0.9445750230732326, 0.9894009349916499};
        static constexpr double kW[8] = {0.1894506104550685, 0.1826034150449236, 0.1691565193950025,
                                         0.1495959888165767, 0.1246289712555339, 0.0951585116824928,
                                         0.0622535239386479, 0.0271524594117541};
        const int panels = 256;  // 16-point Gauss-Legendre per panel
        const double h = (1 - ca) / panels;
        double sum = 0;
        for (int p = 0; p < panels; ++p) {
            const double mid = ca + h * (p + 0.5);
            for (int k = 0; k < 8; ++k)
                sum += kW[k] * (ring(mid - h / 2 * kX[k]) + ring(mid + h / 2 * kX[k])) * (h / 2);
        }
        return sum / (kPi * sa * sa);
    }
};

/// Isotropic sky of radiance L_sky(lambda) (docs/job.md `[sky] radiance`) over the upper
/// hemisphere only (no light from below the horizon); downward irradiance on a horizontal plane
/// is pi L_sky.
struct IsotropicSky {
    Tabulated radiance;  ///< empty or zero = black sky (never sampled)
    bool enabled() const {
        for (double v : radiance.y)
            if (v > 0) return true;
        return false;
    }
};

}  // namespace ararat
