#pragma once
/// \file
/// Synthetic test canopies (docs/validation.md): leaves placed independently and uniformly in a
/// box (a Poisson canopy; overlaps allowed), with a chosen leaf-angle distribution, as discs or
/// triangles, into a SceneDescription (so they can be built directly or written to a file).
#include <cmath>
#include <cstdint>
#include <ostream>
#include <string>

#include "ararat/core/frame.hpp"
#include "ararat/core/math.hpp"
#include "ararat/core/rng.hpp"
#include "ararat/scene/scene_description.hpp"

namespace ararat::synthetic {

enum class LeafAngles { spherical, planophile, erectophile, horizontal };

/// Leaf normal (upper hemisphere) with inclination density g(theta_L) (Ross 1981;
/// docs/validation.md): spherical sin(theta_L); planophile (2/pi)(1 + cos 2 theta_L);
/// erectophile (2/pi)(1 - cos 2 theta_L); azimuth uniform.
inline Vec3d sample_leaf_normal(LeafAngles d, RngStream& rng) {
    double cos_t = 1.0;
    switch (d) {
        case LeafAngles::spherical: cos_t = rng.next_double(); break;  // uniform over the hemisphere
        case LeafAngles::horizontal: cos_t = 1.0; break;
        case LeafAngles::planophile:
        case LeafAngles::erectophile: {
            const double s = d == LeafAngles::planophile ? 1.0 : -1.0;
            for (;;) {  // rejection from uniform theta in [0, pi/2]; envelope 2
                const double t = rng.next_double() * kPi / 2;
                if (rng.next_double() * 2.0 < 1.0 + s * std::cos(2 * t)) { cos_t = std::cos(t); break; }
            }
            break;
        }
    }
    const double sin_t = std::sqrt(std::max(0.0, 1 - cos_t * cos_t));
    const double phi = kTwoPi * rng.next_double();
    return {sin_t * std::cos(phi), sin_t * std::sin(phi), cos_t};
}

struct CanopyParams {
    double lai = 3.0;                   ///< one-sided leaf area per unit ground area
    double tile_x = 20.0, tile_y = 20.0;  ///< tile [0, tile_x] x [0, tile_y]
    double z_bottom = 0.0, z_top = 2.0;  ///< leaf centres uniform in this layer
    double leaf_radius = 0.05;          ///< disc radius; triangles get the same area
    LeafAngles angles = LeafAngles::spherical;
    bool triangles = false;             ///< equilateral triangles instead of discs
    bool ground = true;                 ///< add a ground plane z = 0 with material "soil"
    std::uint64_t seed = 1;
};

/// The benchmark canopy of `ararat bench --synthetic` (tests/bench/README.md): about n leaves
/// (discs, or triangles of the same area), LAI 3, 2 m layer, spherical leaf angles, r = 5 cm,
/// no ground, on the square tile that LAI 3 needs.
inline CanopyParams bench_canopy(std::size_t n, bool triangles, std::uint64_t seed = 1) {
    CanopyParams p;
    p.triangles = triangles;
    p.ground = false;
    p.seed = seed;
    const double area = double(n) * kPi * p.leaf_radius * p.leaf_radius / p.lai;
    p.tile_x = p.tile_y = std::sqrt(area);
    return p;
}

/// Number of leaves for the parameters: round(LAI * tile area / leaf area).
inline std::size_t leaf_count(const CanopyParams& p) {
    return std::size_t(std::llround(p.lai * p.tile_x * p.tile_y / (kPi * p.leaf_radius * p.leaf_radius)));
}

/// Appends a Poisson canopy to `d`: materials "leaf" (and "soil") must be defined by the caller's
/// material library; they are created here as undefined names (MaterialDesc::defined = false)
/// when missing. Returns the number of leaves added.
inline std::size_t add_poisson_canopy(SceneDescription& d, const CanopyParams& p) {
    auto material = [&](const std::string& name) {
        for (std::uint32_t i = 0; i < d.materials.size(); ++i)
            if (d.materials[i].name == name) return i;
        MaterialDesc m;
        m.name = name;
        m.defined = false;
        d.materials.push_back(m);
        return std::uint32_t(d.materials.size() - 1);
    };
    const std::uint32_t leaf = material("leaf");
    if (d.files.empty()) d.files.push_back("<synthetic>");
    if (p.ground) {
        const std::uint32_t soil = material("soil");
        d.vertices.push_back({0, 0, 1});
        d.vertices.push_back({0, 0, 0});
        d.planes.push_back({std::uint32_t(d.vertices.size() - 2), std::uint32_t(d.vertices.size() - 1), {soil, 0}});
    }
    const std::size_t n = leaf_count(p);
    // Equilateral triangle of the disc's area: side s with (sqrt 3 / 4) s^2 = pi r^2.
    const double side = std::sqrt(4.0 * kPi / std::sqrt(3.0)) * p.leaf_radius;
    const double circum = side / std::sqrt(3.0);
    for (std::size_t i = 0; i < n; ++i) {
        RngStream rng(p.seed, i, 0, 0);
        const Vec3d c{rng.next_double() * p.tile_x, rng.next_double() * p.tile_y,
                      p.z_bottom + rng.next_double() * (p.z_top - p.z_bottom)};
        const Vec3d nrm = sample_leaf_normal(p.angles, rng);
        if (!p.triangles) {
            d.vertices.push_back(c);
            d.vertices.push_back(nrm);
            const auto k = std::uint32_t(d.vertices.size());
            d.discs.push_back({k - 2, k - 1, p.leaf_radius, {leaf, 0}});
        } else {
            const Frame<double> f = Frame<double>::from_normal(nrm);
            const double a0 = kTwoPi * rng.next_double();
            const auto k = std::uint32_t(d.vertices.size());
            for (int j = 0; j < 3; ++j) {
                const double a = a0 + j * kTwoPi / 3;
                d.vertices.push_back(c + (f.s * std::cos(a) + f.t * std::sin(a)) * circum);
            }
            d.triangles.push_back({{k, k + 1, k + 2}, {leaf, 0}});
        }
    }
    return n;
}

/// Writes discs, triangles and planes of group 0 as extended Wavefront text (no clones).
/// mtllib is written when non-empty.
inline void write_wavefront(const SceneDescription& d, std::ostream& os, const std::string& mtllib = "") {
    os.precision(9);
    if (!mtllib.empty()) os << "mtllib " << mtllib << "\n";
    for (const Vec3d& v : d.vertices) os << "v " << v.x << ' ' << v.y << ' ' << v.z << "\n";
    std::uint32_t current = kNone;
    auto use = [&](std::uint32_t m) {
        if (m != current) { os << "usemtl " << d.materials[m].name << "\n"; current = m; }
    };
    // absolute (1-based) indices
    for (const auto& pl : d.planes) { use(pl.tag.material); os << "plane " << pl.normal + 1 << ' ' << pl.point + 1 << "\n"; }
    for (const auto& t : d.triangles) { use(t.tag.material); os << "f " << t.v[0] + 1 << ' ' << t.v[1] + 1 << ' ' << t.v[2] + 1 << "\n"; }
    for (const auto& c : d.discs) { use(c.tag.material); os << "disc " << c.centre + 1 << ' ' << c.normal + 1 << ' ' << c.radius << "\n"; }
}

}  // namespace ararat::synthetic
