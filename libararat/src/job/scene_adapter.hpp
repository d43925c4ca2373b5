#pragma once
// The traced scene as the integrator sees it (integrator/periodic.hpp interface): the
// SceneGeometry built from a parsed description, plus what the job needs to place sensors.
#include <cmath>
#include <optional>

#include "ararat/io/scene_description.hpp"
#include "ararat/scene/build_geometry.hpp"
#include "ararat/scene/traceable.hpp"
#include "parallel/parallel_tbb.hpp"

namespace ararat::io {

class SceneAdapter {
public:
    using Hit = TraceHit;
    explicit SceneAdapter(const SceneDescription& d, const BuildSceneOptions& o = {})
        : g_(build_scene_geometry(d, o, TbbExecutor{})) {}

    bool intersect(Ray& ray, Hit& hit) const { return g_.intersect(ray, hit); }
    bool occluded(const Ray& ray) const { return g_.occluded(ray); }
    [[gnu::always_inline]] SurfaceRecord surface(const Ray& ray, const Hit& hit) const { return g_.surface(ray, hit); }
    /// Infinite planes and DEMs are the ground: light scattered once by them and by nothing else
    /// is "single uncollided".
    bool is_ground(const Hit& hit) const { return g_.is_ground(hit); }
    Bbox3<Real> finite_bounds() const { return g_.finite_bounds(); }
    /// world = traced + offset (re-centring, docs/architecture.md).
    Vec3d offset() const { return g_.offset(); }

    /// A plane is horizontal when its normal has no x or y component at all (one test for
    /// both queries below: a normal whose z rounds to +-1 but with x or y != 0 is tilted).
    static bool is_horizontal(const Plane& p) { return p.normal.x == 0 && p.normal.y == 0; }
    /// Height (world) of the highest horizontal infinite plane, if any.
    std::optional<double> horizontal_ground_z() const {
        std::optional<double> z;
        for (const auto& p : g_.planes())
            if (is_horizontal(p)) {
                const double pz = double(p.point.z) + g_.offset().z;
                z = z ? std::max(*z, pz) : pz;
            }
        return z;
    }
    bool has_tilted_plane() const {
        for (const auto& p : g_.planes())
            if (!is_horizontal(p)) return true;
        return false;
    }
    std::size_t stored_primitives() const { return g_.stored_primitive_count(); }
    std::size_t instanced_primitives() const { return g_.instanced_primitive_count(); }
    std::size_t memory_bytes() const { return g_.memory_bytes(); }
    const SceneGeometry& geometry() const { return g_; }

private:
    SceneGeometry g_;
};

}  // namespace ararat::io
