// The Embree 3 yardstick for `ararat bench` (tests/bench/README.md): the same triangles and rays,
// rtcIntersect1 / rtcOccluded1 with RTC_BUILD_QUALITY_HIGH (--quality low|medium|high to change;
// ARARAT_EMBREE_ISA=avx2 etc. forces an ISA), the same JSON lines on stdout.
// Embree is used only here, never in the library.
//
//   yardstick_embree SCENE.obj --load-rays DIR [--dump-hits DIR] [--raysets a,b] [--threads 1,2]
//                    [--reps N] [--quality high]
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
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "bench/bench_util.hpp"
#include "embree_scene.hpp"

namespace {

using namespace yardstick;

using ararat::bench::median;
using ararat::bench::process_cpu_seconds;
using ararat::bench::split_list;

std::atomic<long long> g_bytes{0};
bool monitor(void*, ssize_t bytes, bool) {
    g_bytes += bytes;
    return true;
}

}  // namespace

int main(int argc, char** argv) {
    std::string obj, load_rays, dump_hits, raysets = "nadir,incoherent,shadow", threads_s = "1,2";
    int reps = 5;
    RTCBuildQuality quality = RTC_BUILD_QUALITY_HIGH;
    for (Args a(argc, argv); a.next();) {
        if (a.is("--load-rays")) load_rays = a.value();
        else if (a.is("--dump-hits")) dump_hits = a.value();
        else if (a.is("--raysets")) raysets = a.value();
        else if (a.is("--threads")) threads_s = a.value();
        else if (a.is("--reps")) reps = a.count(1);
        else if (a.is("--obj")) obj = a.value();
        else if (a.is("--quality")) quality = parse_quality(a.value());
        else if (!a.arg().empty() && a.arg()[0] != '-') obj = a.arg();
        else fail("unknown option " + a.arg());
    }
    if (obj.empty() || load_rays.empty()) fail("usage: yardstick_embree SCENE.obj --load-rays DIR [...]");
    const Mesh mesh = read_obj(obj);
    const std::size_t n_tri = mesh.idx.size() / 3;
    std::vector<int> threads;
    try {
        threads = ararat::bench::int_list(threads_s, "--threads");
    } catch (const std::invalid_argument& e) {
        fail(e.what());
    }

    // Build time per thread count (device limited to that many threads), median over reps.
    RTCScene scene = nullptr;
    RTCDevice dev = nullptr;
    long long scene_bytes = 0;
    for (int t : threads) {
        if (scene) rtcReleaseScene(scene);
        scene = nullptr;
        if (dev) rtcReleaseDevice(dev);
        dev = rtcNewDevice(device_config(t).c_str());
        if (!dev) fail("rtcNewDevice failed");
        rtcSetDeviceMemoryMonitorFunction(dev, monitor, nullptr);
        tbb::task_arena arena(t);
        std::vector<double> times, cpu;
        const int build_reps = n_tri > 400000 ? std::min(reps, 3) : reps;
        for (int r = 0; r < build_reps; ++r) {
            if (scene) rtcReleaseScene(scene);
            scene = nullptr;
            const long long before = g_bytes;
            const double c0 = process_cpu_seconds();
            const auto t0 = std::chrono::steady_clock::now();
            arena.execute([&] { scene = build_scene(dev, mesh, quality); });
            times.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
            cpu.push_back(process_cpu_seconds() - c0);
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

    for (const auto& name : split_list(raysets)) {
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
                const double c0 = process_cpu_seconds();
                const auto t0 = std::chrono::steady_clock::now();
                arena.execute([&] {
                    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, rays.size(), 1024), [&](const tbb::blocked_range<std::size_t>& br) {
                        RTCIntersectContext ctx;
                        rtcInitIntersectContext(&ctx);
                        std::size_t local = 0;
                        for (std::size_t i = br.begin(); i < br.end(); ++i) {
                            hits[i] = trace_one(scene, ctx, mesh, rays[i], query);
                            local += query == 1 ? hits[i].prim == 0 : hits[i].prim != 0xFFFFFFFFu;
                        }
                        hit_count += local;
                    });
                });
                times.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
                cpu.push_back(process_cpu_seconds() - c0);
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
