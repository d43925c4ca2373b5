#pragma once
// Poisson canopies traced through the real hierarchy (SceneGeometry), periodic, and the
// "realized" turbid-medium quantities of the exact leaf normals drawn (docs/validation.md).
#include <cmath>
#include <vector>

#include "ararat/integrator/periodic.hpp"
#include "ararat/integrator/render.hpp"
#include "ararat/io/scene_description.hpp"
#include "ararat/scene/build_geometry.hpp"
#include "ararat/scene/synthetic.hpp"
#include "parallel/parallel_tbb.hpp"

namespace ararat::test {

struct TracedScene {
    using Hit = TraceHit;
    SceneGeometry g;
    bool intersect(Ray& r, Hit& h) const { return g.intersect(r, h); }
    bool occluded(const Ray& r) const { return g.occluded(r); }
    SurfaceRecord surface(const Ray& r, const Hit& h) const { return g.surface(r, h); }
    bool is_ground(const Hit& h) const { return g.is_ground(h); }
    Bbox3<Real> finite_bounds() const { return g.finite_bounds(); }
};

inline void tbb_for(std::size_t n, const std::function<void(std::size_t)>& body) { tbb_parallel_for(n, body); }

/// A periodic Poisson canopy with its leaf normals kept for the realized G and Gamma.
struct Canopy {
    io::SceneDescription d;
    synthetic::CanopyParams p;
    std::vector<Vec3d> normals;
    TracedScene scene;
    Tile tile;
    Vec3d offset;
    TargetArea target;
    double lai = 0;  ///< realized: N leaf area / tile area

    explicit Canopy(const synthetic::CanopyParams& params) : p(params) {
        const std::size_t n = synthetic::add_poisson_canopy(d, p);
        for (const auto& k : d.discs) normals.push_back(normalize(d.vertices[k.normal]));
        lai = double(n) * kPi * p.leaf_radius * p.leaf_radius / (p.tile_x * p.tile_y);
        scene.g = build_scene_geometry(d);
        offset = scene.g.offset();
        const Bbox3<Real> b = scene.g.finite_bounds();
        tile = {Real(0 - offset.x), Real(0 - offset.y), Real(p.tile_x - offset.x), Real(p.tile_y - offset.y),
                Real(0 - offset.z), b.hi.z};
        target = {0 - offset.x, 0 - offset.y, p.tile_x - offset.x, p.tile_y - offset.y, 0 - offset.z, double(b.hi.z)};
    }
    std::uint32_t material(const std::string& name) const { return io_find(name); }
    std::uint32_t io_find(const std::string& name) const {
        for (std::uint32_t i = 0; i < d.materials.size(); ++i)
            if (d.materials[i].name == name) return i;
        return io::kNone;
    }
    /// Realized projection function G(omega) = mean |n . omega|.
    double G(const Vec3d& w) const {
        double s = 0;
        for (const auto& n : normals) s += std::abs(dot(n, w));
        return s / double(normals.size());
    }
    /// Realized area scattering phase function (normalised as docs/validation.md's Gamma, whose
    /// integral over all exit directions is pi omega G): mean |w0.n||w.n| f, f = rho when the
    /// propagation directions w0 (in) and w (out) are on opposite sides of the leaf, tau else.
    double Gamma(const Vec3d& w0, const Vec3d& w, double rho, double tau) const {
        double s = 0;
        for (const auto& n : normals) {
            const double a = dot(w0, n), b = dot(w, n);
            s += std::abs(a) * std::abs(b) * ((a > 0) == (b > 0) ? tau : rho);
        }
        return s / double(normals.size());
    }
};

}  // namespace ararat::test
