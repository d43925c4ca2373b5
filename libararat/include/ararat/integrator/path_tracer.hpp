#pragma once
/// \file
/// Reverse Monte Carlo ray tracing (Lewis & Muller 1992; docs/physics.md). From each hit: one
/// shadow ray to the sun (next-event estimation) and m diffuse rays (branching ratio; m = 1 is
/// path tracing) drawn cosine-weighted into the reflection or transmission hemisphere, chosen
/// with probability 1 - P_T / P_T and reweighted (so the choice never biases). The tree stops at
/// max_order scatterings, or (max_order = 0) by Russian roulette driven by the largest band
/// throughput. Rays escaping upwards collect the sky (none comes from below the horizon). A
/// tabulated sky is also sampled by next-event estimation at every hit, combined with the
/// cosine-sampled escapes by multiple importance sampling (balance heuristic; Veach 1997 §9.2);
/// an isotropic sky is left to the cosine sampling (which is then exact for Lambertian
/// surfaces). Geometry interface: see integrator/periodic.hpp.
#include <algorithm>
#include <cstdint>

#include "ararat/core/frame.hpp"
#include "ararat/core/math.hpp"
#include "ararat/core/ray.hpp"
#include "ararat/core/rng.hpp"
#include "ararat/core/sampling.hpp"
#include "ararat/core/spectrum.hpp"
#include "ararat/core/stats.hpp"
#include "ararat/geometry/surface.hpp"
#include "ararat/illumination/sky_map.hpp"
#include "ararat/illumination/sun.hpp"
#include "ararat/integrator/tally.hpp"
#include "ararat/materials/material_table.hpp"

namespace ararat {

struct IntegratorSettings {
    int max_order = 0;        ///< scatterings kept; 0 = unlimited with Russian roulette
    int branching = 1;        ///< diffuse rays per hit
    int rr_start_order = 2;   ///< Russian roulette from this many scatterings on (max_order = 0)
    int max_depth = 1000;     ///< safety stop for unlimited paths (counted in stats)
    int orders_tallied = 10;  ///< by-order tallies 1..K (K <= kMaxTalliedOrders)
    int max_transparent = 64; ///< transparent surfaces crossed per segment before giving up
};

/// What one primary sample carries along every branch: per-band illumination at the path's
/// wavelengths.
struct PathLight {
    SpectralBundle e_sun;  ///< E_sun(lambda_b)
    SpectralBundle l_sky;  ///< L_sky(lambda_b)
    PathWavelengths wavelengths;
};

template <class G>
class PathTracer {
public:
    /// sky_on: an isotropic sky (PathLight::l_sky) lights the scene; sky_map: a tabulated sky
    /// (replaces the isotropic one; nullptr for none).
    PathTracer(const G& geometry, const MaterialTable& materials, const Sun& sun, const IntegratorSettings& s,
               bool sky_on, const SkyMap* sky_map = nullptr)
        : g_(geometry), m_(materials), sun_(sun), s_(s), sun_on_(sun.enabled()),
          sky_on_(sky_on || (sky_map && sky_map->enabled())),
          map_(sky_map && sky_map->enabled() ? sky_map : nullptr), sun_weight_(float(sun.sample_weight())) {
        s_.orders_tallied = std::clamp(s_.orders_tallied, 0, kMaxTalliedOrders);
        s_.branching = std::max(1, s_.branching);
    }

    /// Traces one primary ray and everything it spawns; adds radiance to `tally`.
    void trace(const Ray& primary, const PathLight& light, RngStream& rng, SampleTally& tally,
               TraceCounters& counters) const {
        SpectralBundle throughput(light.e_sun.size(), 1.f);
        trace_from(primary, throughput, 0, false, 0, 0.f, light, rng, tally, counters);
    }

private:
    /// Follows one branch: `ray` has been scattered `order` times so far (the last time by the
    /// ground when last_ground), carrying `throughput`; bsdf_pdf is the solid-angle density with
    /// which its direction was sampled (0 for a primary ray: no MIS).
    void trace_from(Ray ray, SpectralBundle throughput, int order, bool last_ground, int depth, float bsdf_pdf,
                    const PathLight& light, RngStream& rng, SampleTally& tally, TraceCounters& counters) const {
        for (;;) {
            // 1. Closest hit, passing through transparent surfaces. A ray that meets more than
            //    max_transparent of them in a row is absorbed (counted), as a shadow ray in the
            //    same case is blocked: one rule for both, so the cap never adds light.
            typename G::Hit hit;
            SurfaceRecord sr;
            bool found = false, escaped = false;
            for (int crossed = 0; crossed <= s_.max_transparent; ++crossed) {
                ++counters.rays;
                if (!g_.intersect(ray, hit)) { escaped = true; break; }
                sr = g_.surface(ray, hit);
                if (m_.entry(sr.material).kind != MaterialKind::transparent) { found = true; break; }
                ray.org = offset_ray_origin(sr.p, sr.p_error, sr.ng, ray.dir);
                ray.t_min = 0;
                ray.t_max = kInf<Real>;
            }
            if (!found && !escaped) { ++counters.transparent_limited; return; }
            if (escaped) {
                // The sky lights the scene from above the horizon only: a ray escaping
                // downwards (no ground below it) sees black.
                if (!sky_on_ || !(ray.dir.z > Real(0))) return;
                if (!map_) {
                    tally.add(order, last_ground, throughput * light.l_sky);
                    return;
                }
                SpectralBundle l(light.l_sky.size(), 0.f);
                map_->eval(ray.dir, l);
                float w = 1.f;
                if (bsdf_pdf > 0) {  // MIS against the sky samples of the previous vertex
                    const float ps = map_->pdf(ray.dir);
                    w = bsdf_pdf / (bsdf_pdf + ps);
                }
                tally.add(order, last_ground, throughput * l * w);
                return;
            }
            const int k = order + 1;  // this hit is scattering event k
            if (s_.max_order > 0 && k > s_.max_order) return;
            // ground: geometry that is ground by kind (infinite planes) or by material
            const bool ground = g_.is_ground(hit) || m_.entry(sr.material).ground;
            // 2. Orient: n_side is the normal on the side the ray came from (Lewis & Muller 1992,
            //    eq. 8).
            const Vec3r wo = -ray.dir;
            const Vec3r n_side = dot(wo, sr.ng) >= Real(0) ? sr.ng : -sr.ng;

            // 3. Next-event estimation towards the sun.
            if (sun_on_) {
                const Vec3r ws = sun_.sample_direction(rng.next_float(), rng.next_float());
                const Real cos_s = dot(ws, n_side);
                const bool transmit = cos_s < Real(0);
                // the part of a solar disc below the horizon sends no light (as E_total assumes)
                const SpectralBundle f = ws.z > Real(0) ? m_.eval(sr.material, transmit, light.wavelengths)
                                                        : SpectralBundle(light.e_sun.size(), 0.f);
                if (!f.is_black() && cos_s != Real(0)) {
                    Ray shadow{offset_ray_origin(sr.p, sr.p_error, sr.ng, ws), ws, Real(0), kInf<Real>};
                    if (!shadow_blocked(shadow, counters)) {
                        const float w = float(std::abs(cos_s) * Real(kInvPi)) * sun_weight_;
                        tally.add(k, ground, throughput * f * light.e_sun * w);
                    }
                }
            }

            // 3b. Next-event estimation towards a tabulated sky (MIS with cosine sampling).
            const float p_t = m_.entry(sr.material).p_transmit;
            if (map_) {
                float ps = 0;
                const Vec3r wl = map_->sample(rng.next_float(), rng.next_float(), ps);
                const Real cos_l = dot(wl, n_side);
                const bool transmit = cos_l < Real(0);
                const SpectralBundle f = m_.eval(sr.material, transmit, light.wavelengths);
                if (ps > 0 && !f.is_black() && cos_l != Real(0)) {
                    Ray shadow{offset_ray_origin(sr.p, sr.p_error, sr.ng, wl), wl, Real(0), kInf<Real>};
                    if (!shadow_blocked(shadow, counters)) {
                        const float c = float(std::abs(cos_l));
                        const float pb = (transmit ? p_t : 1.f - p_t) * c * float(kInvPi);
                        SpectralBundle l(light.l_sky.size(), 0.f);
                        map_->eval(wl, l);
                        const float w = ps / (ps + pb);
                        tally.add(k, ground, throughput * f * l * (c * float(kInvPi) * w / ps));
                    }
                }
            }

            // 4. Continue: stop when no band can contribute any more. After the last kept
            //    scattering only sky light can still arrive at this order (step 1 counts it as
            //    order k; the next hit, order k + 1, is dropped there), so the path goes on one
            //    segment when a sky is on: the isotropic sky has no other estimator, and a sky
            //    map's sampling above is weighted by MIS against this one.
            if (s_.max_order > 0 && k >= s_.max_order && !sky_on_) return;
            if (depth >= s_.max_depth) { ++counters.depth_limited; return; }
            if (s_.max_order == 0 && k >= s_.rr_start_order) {
                const float q = std::min(1.f, throughput.max_value());
                if (!(rng.next_float() < q)) return;
                throughput *= 1.f / q;
            }
            const int m = s_.branching;
            float next_pdf = 0.f;
            bool continued = false;
            for (int branch = 0; branch < m; ++branch) {
                const bool transmit = rng.next_float() < p_t;
                const SpectralBundle f = m_.eval(sr.material, transmit, light.wavelengths);
                const Vec3r local = sample_cosine_hemisphere<Real>(rng.next_float(), rng.next_float());
                // f/pi * cos / (cos/pi) = f, over the probability of picking this hemisphere
                const SpectralBundle t = throughput * f * (1.f / (float(m) * (transmit ? p_t : 1.f - p_t)));
                if (t.is_black()) continue;
                const Frame<Real> fr = Frame<Real>::from_normal(transmit ? -n_side : n_side);
                const Vec3r wi = normalize(fr.to_world(local));
                const Ray next{offset_ray_origin(sr.p, sr.p_error, sr.ng, wi), wi, Real(0), kInf<Real>};
                const float pdf = (transmit ? p_t : 1.f - p_t) * float(std::abs(local.z) * Real(kInvPi));
                if (branch + 1 < m) {
                    trace_from(next, t, k, ground, depth + 1, pdf, light, rng, tally, counters);
                } else {
                    next_pdf = pdf;
                    ray = next;
                    throughput = t;
                    continued = true;
                }
            }
            if (!continued) return;
            order = k;
            last_ground = ground;
            bsdf_pdf = next_pdf;
            ++depth;
        }
    }

    bool shadow_blocked(Ray shadow, TraceCounters& counters) const {
        ++counters.shadow_rays;
        if (!m_.any_transparent()) return g_.occluded(shadow);
        // With transparent materials, walk the hits and skip transparent surfaces.
        for (int crossed = 0; crossed <= s_.max_transparent; ++crossed) {
            typename G::Hit hit;
            if (!g_.intersect(shadow, hit)) return false;
            const SurfaceRecord sr = g_.surface(shadow, hit);
            if (m_.entry(sr.material).kind != MaterialKind::transparent) return true;
            shadow.org = offset_ray_origin(sr.p, sr.p_error, sr.ng, shadow.dir);
            shadow.t_min = 0;
            shadow.t_max = kInf<Real>;
        }
        ++counters.transparent_limited;
        return true;
    }

    const G& g_;
    const MaterialTable& m_;
    const Sun& sun_;
    IntegratorSettings s_;
    bool sun_on_, sky_on_;
    const SkyMap* map_;
    float sun_weight_;  ///< Sun::sample_weight(): 1 for a point sun
};

}  // namespace ararat
