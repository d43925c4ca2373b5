#pragma once
// Records the geometry queries of a render (for benchmarking the integrator against
// `ararat bench --load-rays` on exactly the same rays). Wraps any integrator geometry G; each
// intersect/occluded call appends the ray (file coordinates) to a per-query buffer, up to a
// cap. Single-threaded use only (the render is run with one thread when recording).
#include <string>
#include <vector>

#include "ararat/core/ray.hpp"
#include "ararat/geometry/surface.hpp"
#include "ararat/tools/ray_file.hpp"

namespace ararat::io {

struct RecordedRays {
    std::vector<tools::FileRay> closest, occluded;
    std::size_t cap = 2'000'000;
    Vec3d offset;
    void add(std::vector<tools::FileRay>& v, const Ray& r) {
        if (v.size() >= cap) return;
        v.push_back({float(double(r.org.x) + offset.x), float(double(r.org.y) + offset.y),
                     float(double(r.org.z) + offset.z), r.t_min, r.dir.x, r.dir.y, r.dir.z, r.t_max});
    }
    /// DIR/rays_render_closest.bin and DIR/rays_render_shadow.bin (tools/ray_file.hpp).
    void write(const std::string& dir) const {
        tools::write_ray_file(dir + "/rays_render_closest.bin", 0, closest);
        tools::write_ray_file(dir + "/rays_render_shadow.bin", 1, occluded);
    }
};

template <class G>
class RecordingGeometry {
public:
    using Hit = typename G::Hit;
    RecordingGeometry(const G& g, RecordedRays& rec) : g_(g), rec_(rec) {}
    bool intersect(Ray& r, Hit& h) const {
        rec_.add(rec_.closest, r);
        return g_.intersect(r, h);
    }
    bool occluded(const Ray& r) const {
        rec_.add(rec_.occluded, r);
        return g_.occluded(r);
    }
    SurfaceRecord surface(const Ray& r, const Hit& h) const { return g_.surface(r, h); }
    bool is_ground(const Hit& h) const { return g_.is_ground(h); }
    Bbox3<Real> finite_bounds() const { return g_.finite_bounds(); }

private:
    const G& g_;
    RecordedRays& rec_;
};

}  // namespace ararat::io
