#pragma once
/// \file
/// File rays (ararat/tools/ray_file.hpp) through a SceneGeometry: conversion to traced
/// coordinates and one query per ray, as `ararat bench` and the paired Embree yardstick
/// (tests/bench/yardstick_paired.cpp) time them. Benchmark code (internal library ararat::bench);
/// trace_all runs on oneTBB.
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <atomic>
#include <cstddef>
#include <limits>
#include <vector>

#include "ararat/scene/traceable.hpp"
#include "ararat/tools/ray_file.hpp"

namespace ararat::bench {

using tools::FileHit;
using tools::FileRay;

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

/// The finite geometry's box in file coordinates (empty if there is none): where generated
/// ray sets are aimed.
inline Bbox3<double> file_box(const SceneGeometry& geom) {
    if (geom.bounds().empty()) return {};
    return {Vec3d(geom.bounds().lo) + geom.offset(), Vec3d(geom.bounds().hi) + geom.offset()};
}

/// Every ray through geom, in chunks of 1024 through oneTBB (in the caller's task arena, so
/// with its thread count), as `ararat bench` and tests/bench/bench_accel.cpp time them;
/// hits[i] is written when hits is not null. Returns the number of hits (blocked segments).
inline std::size_t trace_all(const SceneGeometry& geom, const std::vector<Ray>& rays, bool occlusion,
                             FileHit* hits = nullptr) {
    std::atomic<std::size_t> n_hit{0};
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, rays.size(), 1024),
                      [&](const tbb::blocked_range<std::size_t>& br) {
                          std::size_t local = 0;
                          for (std::size_t i = br.begin(); i < br.end(); ++i) {
                              const FileHit h = trace_file_ray(geom, rays[i], occlusion);
                              if (hits) hits[i] = h;
                              local += is_hit(h, occlusion);
                          }
                          n_hit += local;
                      });
    return n_hit;
}

}  // namespace ararat::bench
