#pragma once
// Shared by the Embree yardsticks (tests/bench/README.md): the OBJ subset they read (faces
// fan-triangulated; ararat's `disc` lines as 16-triangle fans), the Embree scene they build, and
// one traced ray. Embree is used only in tests/bench, never in the library.
#include <embree3/rtcore.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "ararat/tools/ray_file.hpp"

namespace yardstick {

using ararat::tools::FileHit;
using ararat::tools::FileRay;

/// Prints "yardstick: message" and exits with status 1 (the yardsticks' only error path).
[[noreturn]] inline void fail(const std::string& m) {
    std::fprintf(stderr, "yardstick: %s\n", m.c_str());
    std::exit(1);
}

/// The yardsticks' command line: `for (Args a(argc, argv); a.next();)`, then a.is("--x") and
/// a.value() / a.count(lo) for its value; bad or missing values fail with a one-line message.
class Args {
public:
    Args(int argc, char** argv) : argc_(argc), argv_(argv) {}
    bool next() { return ++i_ < argc_ && (arg_ = argv_[i_], true); }
    const std::string& arg() const { return arg_; }
    bool is(const char* name) const { return arg_ == name; }
    std::string value() {
        if (i_ + 1 >= argc_) fail("missing value after " + arg_);
        return argv_[++i_];
    }
    /// An integer value, at least lo.
    int count(int lo) {
        const std::string v = value();
        try {
            std::size_t used = 0;
            const int n = std::stoi(v, &used);
            if (used == v.size()) return n < lo ? lo : n;
        } catch (const std::exception&) {
        }
        fail(arg_ + ": expected an integer, got '" + v + "'");
    }

private:
    int argc_;
    char** argv_;
    int i_ = 0;
    std::string arg_;
};

/// rtcNewDevice configuration: `threads`, plus ARARAT_EMBREE_ISA (e.g. avx2) as isa= and
/// ARARAT_EMBREE_CONFIG (any further Embree settings, e.g. verbose=2) from the environment.
inline std::string device_config(int threads) {
    std::string cfg = "threads=" + std::to_string(threads);
    if (const char* isa = std::getenv("ARARAT_EMBREE_ISA")) cfg += std::string(",isa=") + isa;
    if (const char* x = std::getenv("ARARAT_EMBREE_CONFIG")) cfg += std::string(",") + x;
    return cfg;
}

struct Mesh {
    std::vector<float> v;                // xyz
    std::vector<std::uint32_t> idx;      // 3 per triangle
    std::vector<std::uint32_t> source;   // per triangle: face / disc number
    std::size_t faces = 0, discs = 0;
};

inline Mesh read_obj(const std::string& path) {
    std::ifstream is(path);
    if (!is) fail("cannot open " + path);
    Mesh m;
    std::vector<double> verts;  // every `v` (positions and disc normal directions)
    std::vector<std::uint32_t> vmap;  // `v` index -> mesh vertex (or none yet)
    auto mesh_vertex = [&](std::size_t i) {
        if (vmap[i] == 0xFFFFFFFFu) {
            vmap[i] = std::uint32_t(m.v.size() / 3);
            for (int k = 0; k < 3; ++k) m.v.push_back(float(verts[3 * i + std::size_t(k)]));
        }
        return vmap[i];
    };
    auto resolve = [&](long k) -> std::size_t {
        const long n = long(verts.size() / 3);
        const long i = k < 0 ? n + k : k - 1;
        if (i < 0 || i >= n) fail("vertex index out of range in " + path);
        return std::size_t(i);
    };
    std::string line;
    std::uint32_t source = 0;
    while (std::getline(is, line)) {
        std::istringstream ls(line);
        std::string kw;
        ls >> kw;
        if (kw == "v") {
            double x, y, z;
            ls >> x >> y >> z;
            verts.insert(verts.end(), {x, y, z});
            vmap.push_back(0xFFFFFFFFu);
        } else if (kw == "f" || kw == "fo") {
            std::vector<std::uint32_t> poly;
            std::string tok;
            while (ls >> tok) poly.push_back(mesh_vertex(resolve(std::stol(tok))));
            for (std::size_t k = 2; k < poly.size(); ++k) {
                m.idx.insert(m.idx.end(), {poly[0], poly[k - 1], poly[k]});
                m.source.push_back(source);
            }
            ++source;
            ++m.faces;
        } else if (kw == "disc") {
            long ic, in;
            double r;
            ls >> ic >> in >> r;
            const std::size_t c = resolve(ic), nn = resolve(in);
            double n[3] = {verts[3 * nn], verts[3 * nn + 1], verts[3 * nn + 2]};
            const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
            for (double& x : n) x /= len;
            // orthonormal frame (Duff et al. 2017)
            const double sign = std::copysign(1.0, n[2]);
            const double a = -1.0 / (sign + n[2]), b = n[0] * n[1] * a;
            const double s[3] = {1 + sign * n[0] * n[0] * a, sign * b, -sign * n[0]};
            const double t[3] = {b, sign + n[1] * n[1] * a, -n[1]};
            const auto centre = std::uint32_t(m.v.size() / 3);
            for (int k = 0; k < 3; ++k) m.v.push_back(float(verts[3 * c + std::size_t(k)]));
            const int kFan = 16;
            for (int j = 0; j < kFan; ++j) {
                const double phi = 2 * M_PI * j / kFan;
                for (int k = 0; k < 3; ++k)
                    m.v.push_back(float(verts[3 * c + std::size_t(k)] + r * (std::cos(phi) * s[k] + std::sin(phi) * t[k])));
            }
            for (int j = 0; j < kFan; ++j) {
                m.idx.insert(m.idx.end(), {centre, centre + 1 + std::uint32_t(j), centre + 1 + std::uint32_t((j + 1) % kFan)});
                m.source.push_back(source);
            }
            ++source;
            ++m.discs;
        }
    }
    return m;
}

/// The scene for rtcIntersect1 / rtcOccluded1 at the given build quality (HIGH = spatial splits,
/// the yardstick's default).
inline RTCScene build_scene(RTCDevice dev, const Mesh& m, RTCBuildQuality quality = RTC_BUILD_QUALITY_HIGH) {
    RTCScene scene = rtcNewScene(dev);
    rtcSetSceneBuildQuality(scene, quality);
    RTCGeometry geom = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
    rtcSetGeometryBuildQuality(geom, quality);
    auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                           3 * sizeof(float), m.v.size() / 3));
    std::memcpy(vb, m.v.data(), m.v.size() * sizeof(float));
    auto* ib = static_cast<std::uint32_t*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                                   3 * sizeof(std::uint32_t), m.idx.size() / 3));
    std::memcpy(ib, m.idx.data(), m.idx.size() * sizeof(std::uint32_t));
    rtcCommitGeometry(geom);
    rtcAttachGeometry(scene, geom);
    rtcReleaseGeometry(geom);
    rtcCommitScene(scene);
    return scene;
}

/// Parses low|medium|high.
inline RTCBuildQuality parse_quality(const std::string& q) {
    if (q == "low") return RTC_BUILD_QUALITY_LOW;
    if (q == "medium") return RTC_BUILD_QUALITY_MEDIUM;
    if (q == "high") return RTC_BUILD_QUALITY_HIGH;
    fail("--quality: expected low, medium or high, got '" + q + "'");
}

/// One ray: closest hit (query 0; prim = the scene file's face or disc number) or occlusion
/// (query 1; t = 0 and prim 0 when blocked, as ararat bench writes it).
inline FileHit trace_one(RTCScene scene, RTCIntersectContext& ctx, const Mesh& mesh, const FileRay& f,
                         std::uint32_t query) {
    RTCRayHit rh;
    rh.ray.org_x = f.ox; rh.ray.org_y = f.oy; rh.ray.org_z = f.oz;
    rh.ray.dir_x = f.dx; rh.ray.dir_y = f.dy; rh.ray.dir_z = f.dz;
    rh.ray.tnear = f.tnear; rh.ray.tfar = f.tfar;
    rh.ray.mask = 0xFFFFFFFFu; rh.ray.flags = 0; rh.ray.time = 0;
    if (query == 1) {
        rtcOccluded1(scene, &ctx, &rh.ray);
        const bool occ = rh.ray.tfar < 0;
        return {occ ? 0.f : f.tfar, occ ? 0u : 0xFFFFFFFFu, 0.f, 0.f};
    }
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(scene, &ctx, &rh);
    if (rh.hit.geomID != RTC_INVALID_GEOMETRY_ID) return {rh.ray.tfar, mesh.source[rh.hit.primID], rh.hit.u, rh.hit.v};
    return {std::numeric_limits<float>::infinity(), 0xFFFFFFFFu, 0.f, 0.f};
}

}  // namespace yardstick
