#pragma once
// Records the geometry queries of a render (for benchmarking the integrator against
// `ararat bench --load-rays` on exactly the same rays). Wraps any integrator geometry G; each
// intersect/occluded call appends the ray (file coordinates) to a per-query buffer, up to a
// cap. Single-threaded use only (the render is run with one thread when recording).
#include <cstdint>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "ararat/core/error.hpp"
#include "ararat/core/ray.hpp"

namespace ararat::io {

struct RecordedRays {
    std::vector<float> closest, occluded;  ///< 8 floats per ray: ox oy oz tnear dx dy dz tfar
    std::size_t cap = 2'000'000;
    Vec3d offset;
    void add(std::vector<float>& v, const Ray& r) {
        if (v.size() / 8 >= cap) return;
        const float f[8] = {float(double(r.org.x) + offset.x), float(double(r.org.y) + offset.y),
                            float(double(r.org.z) + offset.z), r.t_min, r.dir.x, r.dir.y, r.dir.z, r.t_max};
        v.insert(v.end(), f, f + 8);
    }
    /// CBRAYS1 files (the `ararat bench` ray format): DIR/rays_render_closest.bin and
    /// DIR/rays_render_shadow.bin.
    void write(const std::string& dir) const {
        auto one = [&](const std::string& name, const std::vector<float>& v, std::uint32_t query) {
            const std::string path = dir + "/rays_" + name + ".bin";
            std::ofstream os(path, std::ios::binary);
            if (!os) throw IoError(path, 0, "cannot write ray file");
            char magic[8] = {'C', 'B', 'R', 'A', 'Y', 'S', '1', '\0'};
            const std::uint32_t version = 1;
            const std::uint64_t count = v.size() / 8;
            os.write(magic, 8);
            os.write(reinterpret_cast<const char*>(&version), 4);
            os.write(reinterpret_cast<const char*>(&query), 4);
            os.write(reinterpret_cast<const char*>(&count), 8);
            os.write(reinterpret_cast<const char*>(v.data()), std::streamsize(v.size() * sizeof(float)));
            if (!os) throw IoError(path, 0, "write failed");
        };
        one("render_closest", closest, 0);
        one("render_shadow", occluded, 1);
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
