#pragma once
/// \file
/// The lights of a scene behind one interface (docs/physics.md): the sun (a point source or a
/// uniform disc), an isotropic sky, or a tabulated sky map. The integrator asks two things:
///  - next-event estimation: for strategy k (the sun, then the sky map), a direction towards
///    the light and what an unoccluded sample carries; the sample's solid-angle pdf is given
///    when BSDF sampling can also reach that light (then the integrator weights the two by
///    multiple importance sampling, balance heuristic), and 0 when it cannot (the sun: BSDF-
///    sampled rays never hit it, so its samples need no weight);
///  - escape: the radiance a ray leaving the scene receives from the sky, MIS-weighted against
///    the sky's own samples when the sky has them.
/// The sky lights the scene from above the horizon only; the part of a solar disc below the
/// horizon sends no light (as the irradiance E_total assumes).
#include <cstddef>

#include "ararat/core/spectrum.hpp"
#include "ararat/core/vec.hpp"
#include "ararat/illumination/sky_map.hpp"
#include "ararat/illumination/sun.hpp"

namespace ararat {

/// One next-event sample: direction wi towards the light, and `value`, the per-band quantity
/// that multiplies f |cos| (the BSDF term) to give the contribution; pdf is the solid-angle
/// density of wi when BSDF sampling can reach this light too, else 0 (no MIS).
struct LightSample {
    Vec3r wi;
    SpectralBundle value;
    float pdf = 0.f;
};

class LightSet {
public:
    /// sky_on: an isotropic sky of per-path radiance l_sky; sky_map: a tabulated sky that
    /// replaces the isotropic one (nullptr for none).
    LightSet(const Sun& sun, bool sky_on, const SkyMap* sky_map)
        : sun_(sun), sun_on_(sun.enabled()), map_(sky_map && sky_map->enabled() ? sky_map : nullptr),
          sky_on_(sky_on || map_ != nullptr), sun_weight_(float(sun.sample_weight())) {
        if (sun_on_) strategy_[n_++] = Strategy::sun;
        if (map_) strategy_[n_++] = Strategy::sky_map;
    }

    bool sky_on() const { return sky_on_; }
    /// Number of next-event strategies (0, 1 or 2); each consumes two random numbers.
    int strategies() const { return n_; }

    /// Strategy k's sample from (u1, u2); e_sun and l_sky are the path's per-band sun
    /// irradiance and isotropic sky radiance. False when the sample carries nothing.
    bool sample(int k, float u1, float u2, const SpectralBundle& e_sun, LightSample& s) const {
        if (strategy_[k] == Strategy::sun) {
            s.wi = sun_.sample_direction(u1, u2);
            if (!(s.wi.z > Real(0))) return false;
            s.value = e_sun * sun_weight_;
            s.pdf = 0.f;
            return true;
        }
        float ps = 0;
        s.wi = map_->sample(u1, u2, ps);
        if (!(ps > 0)) return false;
        s.value = SpectralBundle(e_sun.size(), 0.f);
        map_->eval(s.wi, s.value);
        s.value *= 1.f / ps;
        s.pdf = ps;
        return true;
    }

    /// Sky radiance received by a ray escaping in direction dir, whose direction was sampled
    /// with solid-angle density bsdf_pdf (0: not sampled, e.g. a primary ray: no MIS). False
    /// when nothing arrives (no sky, or a downward escape).
    bool escaped(const Vec3r& dir, float bsdf_pdf, const SpectralBundle& l_sky, SpectralBundle& out) const {
        if (!sky_on_ || !(dir.z > Real(0))) return false;
        if (!map_) {
            out = l_sky;
            return true;
        }
        out = SpectralBundle(l_sky.size(), 0.f);
        map_->eval(dir, out);
        if (bsdf_pdf > 0) {  // MIS against the sky-map samples of the previous vertex
            const float ps = map_->pdf(dir);
            out *= bsdf_pdf / (bsdf_pdf + ps);
        }
        return true;
    }

private:
    enum class Strategy : unsigned char { sun, sky_map };
    const Sun& sun_;
    bool sun_on_;
    const SkyMap* map_;
    bool sky_on_;
    float sun_weight_;  ///< Sun::sample_weight(): 1 for a point sun
    Strategy strategy_[2] = {Strategy::sun, Strategy::sun};
    int n_ = 0;
};

}  // namespace ararat
