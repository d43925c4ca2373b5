#pragma once
/// \file
/// What a material model sees at a surface point (docs/physics.md, "Materials"): the direction
/// towards the viewer, the geometric normal and the shading frame, all on the viewer's side.
/// Conventions shared by every model:
///  - wo points from the surface towards the viewer (minus the traced ray's direction), wi
///    from the surface towards the light (the shadow-ray or sampled direction); both unit.
///  - Reflection versus transmission is decided by the geometric normal alone (Lewis & Muller
///    1992, eq. 8): wi on wo's side of the surface is reflection, else transmission. A shading
///    normal (interpolated vertex normals, bump maps) only changes the cosines: a direction on
///    the reflection side of the surface but below the shading hemisphere carries nothing, and
///    a sampled direction whose two sides disagree is discarded (weight 0), so a shading normal
///    can lose energy but never create it.
///  - eval returns f(wi, wo) |cos_s(wi)| per band (the cosine to the shading normal included);
///    a sample's weight is that over its pdf; pdfs are solid-angle densities over the sphere.
///  - Reverse tracing estimates radiance (the sensor's side of the transport): the BSDF is used
///    as it is, f(wi -> wo), with the shading cosine on the light's side (Veach 1997, §5.3: the
///    adjoint shading-normal correction belongs to transport from the lights).
#include <cmath>

#include "ararat/core/frame.hpp"
#include "ararat/core/math.hpp"
#include "ararat/core/sampling.hpp"
#include "ararat/core/spectrum.hpp"
#include "ararat/core/vec.hpp"

namespace ararat {

/// The local geometry of one scattering event.
struct Shading {
    Vec3r wo;           ///< towards the viewer
    Vec3r ng;           ///< unit geometric normal on wo's side
    Frame<Real> frame;  ///< shading frame; frame.n is the shading normal on wo's side
    Vec2r uv{};         ///< surface coordinates (for models that vary over the surface)

    /// ng, ns: the surface's geometric and shading normals (either orientation).
    static Shading make(const Vec3r& wo, const Vec3r& ng, const Vec3r& ns, const Vec2r& uv = {}) {
        Shading s;
        s.wo = wo;
        s.uv = uv;
        s.ng = dot(wo, ng) >= Real(0) ? ng : -ng;
        s.frame = Frame<Real>::from_normal(dot(ns, s.ng) >= Real(0) ? ns : -ns);
        return s;
    }
    /// True when wi leaves on the transmission side (through the surface).
    bool transmits(const Vec3r& wi) const { return dot(wi, ng) < Real(0); }
};

/// A direction drawn by a model: weight = f |cos_s| / pdf per band, pdf its solid-angle
/// density (of the whole model, all lobes).
struct BsdfSample {
    Vec3r wi;
    SpectralBundle weight;
    float pdf = 0.f;
};

namespace lobe {

/// |cos| of wi to the shading normal when wi's shading side agrees with its geometric side
/// (reflection: both above, transmission: both below), else 0.
inline Real consistent_cos(const Shading& sh, const Vec3r& wi, bool transmit) {
    const Real c = dot(wi, sh.frame.n);
    return transmit ? (c < Real(0) ? -c : Real(0)) : (c > Real(0) ? c : Real(0));
}

/// A cosine-weighted direction about the shading normal, into the reflection (transmit =
/// false) or transmission hemisphere; |cos_s| / pi is its density. False when the geometric
/// side disagrees (the sample is then void).
inline bool sample_cosine(const Shading& sh, bool transmit, float u1, float u2, Vec3r& wi, Real& cos_s) {
    Vec3r local = sample_cosine_hemisphere<Real>(Real(u1), Real(u2));
    if (transmit) local.z = -local.z;
    wi = normalize(sh.frame.to_world(local));
    cos_s = std::abs(local.z);
    return sh.transmits(wi) == transmit && cos_s > Real(0);
}

}  // namespace lobe
}  // namespace ararat
