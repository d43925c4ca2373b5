#pragma once
/// \file
/// File rays (ararat/tools/ray_file.hpp) through a SceneGeometry: conversion to traced
/// coordinates and one query per ray, as `ararat bench` and the paired Embree yardstick
/// (tests/bench/yardstick_paired.cpp) time them.
#include <limits>
#include <vector>

#include "ararat/scene/traceable.hpp"
#include "ararat/tools/ray_file.hpp"

namespace ararat::tools {

/// The rays in the geometry's traced coordinates (file coordinates minus geom.offset()).
inline std::vector<Ray> traced_rays(const SceneGeometry& geom, const std::vector<FileRay>& in) {
    const Vec3d off = geom.offset();
    std::vector<Ray> out(in.size());
    for (std::size_t i = 0; i < in.size(); ++i) {
        const FileRay& f = in[i];
        out[i].org = Vec3r(Vec3d(f.ox, f.oy, f.oz) - off);
        out[i].dir = Vec3r(Real(f.dx), Real(f.dy), Real(f.dz));
        out[i].t_min = Real(f.tnear);
        out[i].t_max = Real(f.tfar);
    }
    return out;
}

/// One query: the closest hit (t, primitive, barycentrics; a miss is t = inf and prim
/// 0xFFFFFFFF), or with occlusion whether the segment is blocked (t = 0, prim 0; else
/// t = t_max, prim 0xFFFFFFFF), as the hit files record them.
inline FileHit trace_file_ray(const SceneGeometry& geom, const Ray& r, bool occlusion) {
    if (occlusion) {
        const bool occ = geom.occluded(r);
        return {occ ? 0.f : float(r.t_max), occ ? 0u : 0xFFFFFFFFu, 0.f, 0.f};
    }
    Ray ray = r;
    TraceHit h;
    if (geom.intersect(ray, h)) return {float(ray.t_max), h.prim, float(h.prim_hit.b0), float(h.prim_hit.b1)};
    return {std::numeric_limits<float>::infinity(), 0xFFFFFFFFu, 0.f, 0.f};
}

/// Whether a hit-file record is a hit (closest) or a blocked segment (occlusion).
inline bool is_hit(const FileHit& h, bool occlusion) { return occlusion ? h.prim == 0 : h.prim != 0xFFFFFFFFu; }

}  // namespace ararat::tools
