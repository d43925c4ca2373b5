#pragma once
/// \file
/// The two phases of primitive intersection (Mitsuba 3 / pbrt-v4 style): a cheap PrimHit for
/// every candidate, and a full SurfaceRecord computed only for the closest hit.
#include <cstdint>

#include "ararat/core/frame.hpp"
#include "ararat/core/math.hpp"
#include "ararat/core/ray.hpp"
#include "ararat/core/vec.hpp"

namespace ararat {

/// Result of phase one. t is the ray parameter; (b0, b1) are whatever the primitive needs to
/// finish the surface record later (barycentrics for a triangle, local coordinates otherwise).
struct PrimHit {
    Real t = kInf<Real>;
    Real b0 = 0, b1 = 0;
};

/// Result of phase two, in the frame the primitive lives in (prototype space for clones).
struct SurfaceRecord {
    Vec3r p;            ///< hit point
    Vec3r p_error;      ///< per-axis absolute bound on the rounding error of p
    Vec3r ng;           ///< unit geometric normal: outward for closed shapes, the primitive's
                        ///< stated normal for discs/planes, right-hand winding for triangles
    Vec3r ns;           ///< unit shading normal (== ng unless per-vertex normals or bump maps)
    Vec2r uv;           ///< local surface coordinates in [0,1]^2, for material maps
    Vec3r dpdu{0}, dpdv{0};  ///< surface derivatives along u and v (bump maps); zero where a
                             ///< primitive type does not provide them
    std::uint32_t material = 0;
};

/// Origin for a ray leaving a surface point in direction w: p pushed along the geometric
/// normal, to w's side, by the projection of the error box on the normal, then rounded away
/// (pbrt-v4 §6.8.6). The pushed origin is guaranteed to be on w's side of the true surface,
/// so the new ray cannot re-hit it at t ~ 0, without any scene-scale epsilon.
inline Vec3r offset_ray_origin(const Vec3r& p, const Vec3r& p_error, const Vec3r& ng, const Vec3r& w) {
    const Real d = dot(abs(ng), p_error);
    Vec3r offset = ng * d;
    if (dot(w, ng) < Real(0)) offset = -offset;
    Vec3r po = p + offset;
    for (int i = 0; i < 3; ++i) {
        if (offset[i] > Real(0)) po[i] = next_float_up(po[i]);
        else if (offset[i] < Real(0)) po[i] = next_float_down(po[i]);
    }
    return po;
}

}  // namespace ararat
