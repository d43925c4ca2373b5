#pragma once
/// \file
/// The sun: a point source or a uniform solar disc of given angular radius (DESIGN §1). Shadow
/// rays sample its direction; the contribution of an unoccluded shadow ray is E_sun f |S.N|
/// with f = rho/pi or tau/pi (Lewis & Muller 1992).
#include <cmath>

#include "ararat/core/frame.hpp"
#include "ararat/core/math.hpp"
#include "ararat/core/sampling.hpp"
#include "ararat/core/spectrum.hpp"
#include "ararat/core/vec.hpp"

namespace ararat {

struct Sun {
    Vec3d direction{0, 0, 1};   ///< unit vector towards the sun (DESIGN §5 angles)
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
    /// angle otherwise. Each sample carries the whole irradiance E (uniform-radiance disc).
    Vec3r sample_direction(float u1, float u2) const {
        if (half_angle_rad <= 0) return Vec3r(direction);
        const Vec3d local = sample_uniform_cone<double>(u1, u2, std::cos(half_angle_rad));
        return Vec3r(normalize(frame.to_world(local)));
    }
};

/// Isotropic sky of radiance L_sky(lambda) (FORMATS §3 `[sky] radiance`); downward irradiance
/// on a horizontal plane is pi L_sky.
struct IsotropicSky {
    Tabulated radiance;  ///< empty or zero = black sky (never sampled)
    bool enabled() const {
        for (double v : radiance.y)
            if (v > 0) return true;
        return false;
    }
};

}  // namespace ararat
