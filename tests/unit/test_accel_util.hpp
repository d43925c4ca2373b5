#pragma once
// Shared by the accel tests: hard ray sets, a oneTBB executor, small helpers.
#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>

#include <cmath>
#include <cstdint>
#include <span>
#include <vector>

#include "ararat/core/bbox.hpp"
#include "ararat/core/ray.hpp"
#include "ararat/core/rng.hpp"
#include "ararat/geometry/disc.hpp"
#include "ararat/geometry/sphere.hpp"
#include "parallel/parallel_tbb.hpp"

namespace ararat::accel_test {

inline constexpr std::uint32_t kNoHit = 0xFFFFFFFFu;

/// The oneTBB executor for the builders (accel/executor.hpp).
using TbbExecutor = ararat::TbbExecutor;

inline Vec3d random_unit(RngStream& rng) {
    const double z = 2 * rng.next_double() - 1, phi = kTwoPi * rng.next_double();
    const double s = std::sqrt(std::max(0.0, 1 - z * z));
    return {s * std::cos(phi), s * std::sin(phi), z};
}

inline Bbox3<Real> bounds_of(std::span<const Bbox3<Real>> boxes) {
    Bbox3<Real> b;
    for (const auto& x : boxes) b.extend(x);
    return b;
}

/// n rays of mixed difficulty in (and around) the box `scene`:
///  - 40 % random origin in the box grown by 20 %, uniform direction;
///  - 15 % axis-parallel directions (exactly +-e_i, with +0 and -0 components);
///  - 15 % directions with one zero component (+0 or -0);
///  - 15 % origins exactly on a face / corner of a primitive box (from `boxes`), random direction
///    or axis direction;
///  - 15 % origins inside a primitive box.
inline std::vector<Ray> hard_rays(std::span<const Bbox3<Real>> boxes, const Bbox3<Real>& scene,
                                  std::size_t n, std::uint64_t seed) {
    std::vector<Ray> rays;
    rays.reserve(n);
    const Vec3d lo(scene.lo), hi(scene.hi), ext = hi - lo;
    for (std::size_t i = 0; i < n; ++i) {
        RngStream rng(seed, i, 0, 0);
        const double kind = rng.next_double();
        Ray r;
        auto in_box = [&] {
            return Vec3r(Real(lo.x - 0.1 * ext.x + 1.2 * ext.x * rng.next_double()),
                         Real(lo.y - 0.1 * ext.y + 1.2 * ext.y * rng.next_double()),
                         Real(lo.z - 0.1 * ext.z + 1.2 * ext.z * rng.next_double()));
        };
        auto axis_dir = [&] {
            Vec3r d(rng.next_double() < 0.5 ? Real(0) : -Real(0), rng.next_double() < 0.5 ? Real(0) : -Real(0),
                    rng.next_double() < 0.5 ? Real(0) : -Real(0));
            d[std::size_t(rng.next_u32() % 3)] = rng.next_double() < 0.5 ? Real(1) : Real(-1);
            return d;
        };
        const auto& pb = boxes[rng.next_u32() % boxes.size()];
        if (kind < 0.40) {
            r.org = in_box();
            r.dir = Vec3r(random_unit(rng));
        } else if (kind < 0.55) {
            r.org = in_box();
            r.dir = axis_dir();
        } else if (kind < 0.70) {
            r.org = in_box();
            r.dir = Vec3r(random_unit(rng));
            r.dir[std::size_t(rng.next_u32() % 3)] = rng.next_double() < 0.5 ? Real(0) : -Real(0);
        } else if (kind < 0.85) {
            // on a face (one coordinate = lo or hi), sometimes on an edge / corner
            for (int a = 0; a < 3; ++a) {
                const double u = rng.next_double();
                r.org[std::size_t(a)] = u < 0.3 ? pb.lo[std::size_t(a)] : u < 0.6 ? pb.hi[std::size_t(a)]
                                      : Real(pb.lo[std::size_t(a)] + (pb.hi[std::size_t(a)] - pb.lo[std::size_t(a)]) * Real(rng.next_double()));
            }
            r.dir = rng.next_double() < 0.5 ? axis_dir() : Vec3r(random_unit(rng));
        } else {
            for (int a = 0; a < 3; ++a)
                r.org[std::size_t(a)] = Real(pb.lo[std::size_t(a)] + (pb.hi[std::size_t(a)] - pb.lo[std::size_t(a)]) * Real(rng.next_double()));
            r.dir = Vec3r(random_unit(rng));
        }
        // not unit length sometimes (t then is not a distance; everything must still agree)
        if (rng.next_double() < 0.2) r.dir = r.dir * Real(0.1 + 3 * rng.next_double());
        rays.push_back(r);
    }
    return rays;
}

}  // namespace ararat::accel_test
