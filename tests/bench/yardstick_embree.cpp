// The Embree 3 yardstick for `ararat bench` (tests/bench/README.md): the same triangles and rays,
// rtcIntersect1 / rtcOccluded1 with RTC_BUILD_QUALITY_HIGH, the same JSON lines on stdout.
// Embree is used only here, never in the library.
//
//   yardstick_embree SCENE.obj --load-rays DIR [--dump-hits DIR] [--raysets a,b] [--threads 1,2]
//                    [--reps N]
// SCENE.obj: `v x y z`, `f i j k ...` (fan-triangulated; negative indices relative) and
// ararat's `disc c n r` (vertex indices of centre and normal direction), which becomes a
// 16-triangle fan (the usual way to give a disc to a triangle tracer). Other lines are ignored.
// Hit files report the primitive of the scene file (face or disc number), not the triangle.
#include <embree3/rtcore.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "ararat/tools/ray_file.hpp"

namespace {

using ararat::tools::FileHit;
using ararat::tools::FileRay;

struct Mesh {
    std::vector<float> v;                // xyz
    std::vector<std::uint32_t> idx;      // 3 per triangle
    std::vector<std::uint32_t> source;   // per triangle: face / disc number
    std::size_t faces = 0, discs = 0;
};

void fail(const std::string& m) {
    std::fprintf(stderr, "yardstick_embree: %s\n", m.c_str());
    std::exit(1);
}

Mesh read_obj(const std::string& path) {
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

std::vector<std::string> split(const std::string& s) {
    std::vector<std::string> out;
    std::stringstream ss(s);
    std::string item;
    while (std::getline(ss, item, ','))
        if (!item.empty()) out.push_back(item);
    return out;
}

/// Process CPU seconds (all threads): robust against other load on a shared machine.
double cpu_seconds() {
    timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

std::atomic<long long> g_bytes{0};
bool monitor(void*, ssize_t bytes, bool) {
    g_bytes += bytes;
    return true;
}

RTCScene build(RTCDevice dev, const Mesh& m) {
    RTCScene scene = rtcNewScene(dev);
    rtcSetSceneBuildQuality(scene, RTC_BUILD_QUALITY_HIGH);
    RTCGeometry geom = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
    rtcSetGeometryBuildQuality(geom, RTC_BUILD_QUALITY_HIGH);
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

}  // namespace

int main(int argc, char** argv) {
    std::string obj, load_rays, dump_hits, raysets = "nadir,incoherent,shadow", threads_s = "1,2";
    int reps = 5;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        auto next = [&]() -> std::string {
            if (i + 1 >= argc) fail("missing value after " + a);
            return argv[++i];
        };
        if (a == "--load-rays") load_rays = next();
        else if (a == "--dump-hits") dump_hits = next();
        else if (a == "--raysets") raysets = next();
        else if (a == "--threads") threads_s = next();
        else if (a == "--reps") reps = std::max(1, std::stoi(next()));
        else if (a == "--obj") obj = next();
        else if (!a.empty() && a[0] != '-') obj = a;
        else fail("unknown option " + a);
    }
    if (obj.empty() || load_rays.empty()) fail("usage: yardstick_embree SCENE.obj --load-rays DIR [...]");
    const Mesh mesh = read_obj(obj);
    const std::size_t n_tri = mesh.idx.size() / 3;
    std::vector<int> threads;
    for (const auto& t : split(threads_s)) threads.push_back(std::max(1, std::stoi(t)));

    // Build time per thread count (device limited to that many threads), median over reps.
    RTCScene scene = nullptr;
    RTCDevice dev = nullptr;
    long long scene_bytes = 0;
    for (int t : threads) {
        if (scene) rtcReleaseScene(scene);
        scene = nullptr;
        if (dev) rtcReleaseDevice(dev);
        const std::string cfg = "threads=" + std::to_string(t);
        dev = rtcNewDevice(cfg.c_str());
        if (!dev) fail("rtcNewDevice failed");
        rtcSetDeviceMemoryMonitorFunction(dev, monitor, nullptr);
        tbb::task_arena arena(t);
        std::vector<double> times, cpu;
        const int build_reps = n_tri > 400000 ? std::min(reps, 3) : reps;
        for (int r = 0; r < build_reps; ++r) {
            if (scene) rtcReleaseScene(scene);
            scene = nullptr;
            const long long before = g_bytes;
            const double c0 = cpu_seconds();
            const auto t0 = std::chrono::steady_clock::now();
            arena.execute([&] { scene = build(dev, mesh); });
            times.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
            cpu.push_back(cpu_seconds() - c0);
            scene_bytes = g_bytes - before;
        }
        std::printf("{\"type\":\"build\",\"tracer\":\"embree\",\"scene\":\"%s\",\"threads\":%d,\"median_s\":%.6g,\"cpu_s\":%.6g,\"reps\":%d}\n",
                    obj.c_str(), t, median(times), median(cpu), build_reps);
    }
    // Geometry buffers Embree was given (vertices 12 B, index triples 12 B) vs the rest.
    const long long buffer_bytes = (long long)(mesh.v.size() * sizeof(float) + mesh.idx.size() * sizeof(std::uint32_t));
    const std::size_t prims = mesh.faces + mesh.discs;
    std::printf("{\"type\":\"scene\",\"tracer\":\"embree\",\"scene\":\"%s\",\"triangles\":%zu,\"faces\":%zu,\"discs\":%zu,"
                "\"primitives\":%zu,\"bytes\":%lld,\"buffer_bytes\":%lld,\"hierarchy_bytes\":%lld,"
                "\"bytes_per_prim\":%.6g,\"hierarchy_bytes_per_prim\":%.6g,\"bytes_per_triangle\":%.6g}\n",
                obj.c_str(), n_tri, mesh.faces, mesh.discs, prims, scene_bytes, buffer_bytes, scene_bytes - buffer_bytes,
                double(scene_bytes) / double(std::max<std::size_t>(prims, 1)),
                double(scene_bytes - buffer_bytes) / double(std::max<std::size_t>(prims, 1)),
                double(scene_bytes) / double(std::max<std::size_t>(n_tri, 1)));
    std::fflush(stdout);

    for (const auto& name : split(raysets)) {
        std::uint32_t query = 0;
        std::vector<FileRay> rays;
        if (!ararat::tools::read_ray_file(load_rays + "/rays_" + name + ".bin", query, rays)) continue;
        std::vector<FileHit> hits(rays.size());
        for (int t : threads) {
            tbb::task_arena arena(t);
            std::vector<double> times, cpu;
            std::size_t n_hit = 0;
            for (int r = 0; r < reps; ++r) {
                std::atomic<std::size_t> hit_count{0};
                const double c0 = cpu_seconds();
                const auto t0 = std::chrono::steady_clock::now();
                arena.execute([&] {
                    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, rays.size(), 1024), [&](const tbb::blocked_range<std::size_t>& br) {
                        RTCIntersectContext ctx;
                        rtcInitIntersectContext(&ctx);
                        std::size_t local = 0;
                        for (std::size_t i = br.begin(); i < br.end(); ++i) {
                            const FileRay& f = rays[i];
                            RTCRayHit rh;
                            rh.ray.org_x = f.ox; rh.ray.org_y = f.oy; rh.ray.org_z = f.oz;
                            rh.ray.dir_x = f.dx; rh.ray.dir_y = f.dy; rh.ray.dir_z = f.dz;
                            rh.ray.tnear = f.tnear; rh.ray.tfar = f.tfar;
                            rh.ray.mask = 0xFFFFFFFFu; rh.ray.flags = 0; rh.ray.time = 0;
                            if (query == 1) {
                                rtcOccluded1(scene, &ctx, &rh.ray);
                                const bool occ = rh.ray.tfar < 0;
                                local += occ;
                                hits[i] = {occ ? 0.f : f.tfar, occ ? 0u : 0xFFFFFFFFu, 0.f, 0.f};
                            } else {
                                rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
                                rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
                                rtcIntersect1(scene, &ctx, &rh);
                                if (rh.hit.geomID != RTC_INVALID_GEOMETRY_ID) {
                                    ++local;
                                    hits[i] = {rh.ray.tfar, mesh.source[rh.hit.primID], rh.hit.u, rh.hit.v};
                                } else {
                                    hits[i] = {std::numeric_limits<float>::infinity(), 0xFFFFFFFFu, 0.f, 0.f};
                                }
                            }
                        }
                        hit_count += local;
                    });
                });
                times.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
                cpu.push_back(cpu_seconds() - c0);
                n_hit = hit_count;
            }
            const double med = median(times);
            std::printf("{\"type\":\"trace\",\"tracer\":\"embree\",\"scene\":\"%s\",\"rayset\":\"%s\",\"query\":\"%s\","
                        "\"threads\":%d,\"n_rays\":%zu,\"median_s\":%.6g,\"mrays_s\":%.6g,\"cpu_s\":%.6g,"
                        "\"mrays_cpu_s\":%.6g,\"hit_frac\":%.6g,\"reps\":%d}\n",
                        obj.c_str(), name.c_str(), query == 1 ? "occluded" : "closest", t, rays.size(), med,
                        double(rays.size()) / med * 1e-6, median(cpu), double(rays.size()) / median(cpu) * 1e-6, double(n_hit) / double(std::max<std::size_t>(rays.size(), 1)), reps);
            std::fflush(stdout);
        }
        if (!dump_hits.empty()) {
            ararat::tools::write_hit_file(dump_hits + "/hits_" + name + ".bin", query, hits);
        }
    }
    rtcReleaseScene(scene);
    rtcReleaseDevice(dev);
    return 0;
}
