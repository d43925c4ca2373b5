#pragma once
/// \file
/// The benchmark ray sets, generated over a scene's finite box in file coordinates: nadir =
/// orthographic grid looking down; incoherent = uniform origins in the box, uniform directions;
/// shadow = uniform origins towards a sun at zenith 30 deg, azimuth 45 deg, for the occlusion
/// query. Used by `ararat bench` and tests/bench/bench_accel.cpp.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "ararat/core/bbox.hpp"
#include "ararat/core/error.hpp"
#include "ararat/core/math.hpp"
#include "ararat/core/rng.hpp"
#include "ararat/core/vec.hpp"
#include "ararat/tools/ray_file.hpp"
#include "bench/bench_util.hpp"

namespace ararat::bench {

using tools::FileRay;

struct RaySet {
    std::string name;
    std::uint32_t query = 0;  ///< 0 closest, 1 occlusion
    std::vector<FileRay> rays;
};

/// n rays of the set `name` (nadir, incoherent or shadow) over the box b; throws Error for
/// another name. Deterministic in (name, b, n, seed).
inline RaySet make_ray_set(const std::string& name, const Bbox3<double>& b, std::size_t n, std::uint64_t seed) {
    RaySet s;
    s.name = name;
    s.rays.reserve(n);
    const Vec3d lo = b.lo, ext = b.diagonal();
    const float inf = std::numeric_limits<float>::infinity();
    if (name == "nadir") {
        const auto side = std::size_t(std::ceil(std::sqrt(double(n))));
        for (std::size_t j = 0; j < side; ++j)
            for (std::size_t i = 0; i < side && s.rays.size() < n; ++i) {
                const double x = lo.x + ext.x * (double(i) + 0.5) / double(side);
                const double y = lo.y + ext.y * (double(j) + 0.5) / double(side);
                s.rays.push_back({float(x), float(y), float(b.hi.z + 1.0), 0.f, 0.f, 0.f, -1.f, inf});
            }
    } else if (name == "incoherent" || name == "shadow") {
        s.query = name == "shadow" ? 1 : 0;
        const Vec3d sun = direction_from_angles(radians(30), radians(45));
        for (std::size_t i = 0; i < n; ++i) {
            RngStream rng(seed, i, name == "shadow" ? 1u : 0u, 0);
            const Vec3d o = lo + Vec3d(ext.x * rng.next_double(), ext.y * rng.next_double(), ext.z * rng.next_double());
            Vec3d d = sun;
            if (s.query == 0) {
                const double z = 2 * rng.next_double() - 1, phi = kTwoPi * rng.next_double();
                const double r = std::sqrt(std::max(0.0, 1 - z * z));
                d = {r * std::cos(phi), r * std::sin(phi), z};
            }
            s.rays.push_back({float(o.x), float(o.y), float(o.z), 0.f, float(d.x), float(d.y), float(d.z), inf});
        }
    } else {
        throw Error("unknown ray set '" + name + "' (nadir, incoherent, shadow)");
    }
    return s;
}

/// The ray sets named in the comma list `names`: read from load_dir/rays_NAME.bin when
/// load_dir is given (a set whose file is missing is skipped), else generated over the box b
/// (file coordinates) with n rays each. Throws Error for an unknown name, an unreadable file
/// or an empty box.
inline std::vector<RaySet> ray_sets(const std::string& names, const std::string& load_dir, const Bbox3<double>& b,
                                    std::size_t n, std::uint64_t seed) {
    std::vector<RaySet> out;
    for (const std::string& name : split_list(names)) {
        RaySet s;
        if (!load_dir.empty()) {
            if (!tools::read_ray_file(load_dir + "/rays_" + name + ".bin", s.query, s.rays)) continue;
            s.name = name;
        } else {
            if (b.empty()) throw Error("the scene has no finite geometry to aim rays at");
            s = make_ray_set(name, b, n, seed);
        }
        out.push_back(std::move(s));
    }
    return out;
}

}  // namespace ararat::bench
