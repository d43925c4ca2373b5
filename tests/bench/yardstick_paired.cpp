// Paired throughput ratio of ararat's SceneGeometry to Embree 3 on one core (tests/bench/README.md).
// Both tracers are built from the same file in one process, and the rays are timed in chunks, one
// tracer after the other on the same chunk (who goes first alternates), in thread CPU time. The
// ratio ours / Embree is taken per chunk, and the median over all chunks of all rounds is reported
// with its quartiles. On a shared machine whose speed drifts by tens of percent from one second to
// the next, the two tracers of a pair see the same conditions; separate runs do not.
//
//   yardstick_paired SCENE.obj --load-rays DIR [--raysets incoherent,shadow,nadir] [--rounds 9]
//                    [--chunk 32768] [--quality low|medium|high]
// stdout: one JSON line per ray set:
//   {"type":"paired","scene":…,"rayset":…,"query":"closest"|"occluded","n_rays":…,"chunk":…,
//    "pairs":…,"ratio_median":…,"ratio_q1":…,"ratio_q3":…,"ours_mrays_cpu_s":…,
//    "embree_mrays_cpu_s":…,"agree":…}
// where the two rates are medians over the chunks and "agree" is the fraction of rays on which
// the tracers agree (same primitive, or t within 1e-4 relative; for occlusion the same answer).
#include <algorithm>
#include <cstdio>
#include <ctime>
#include <string>
#include <vector>

#include "ararat/io/scene_reader.hpp"
#include "ararat/scene/build_geometry.hpp"
#include "bench/bench_util.hpp"
#include "bench/trace_file_rays.hpp"
#include "embree_scene.hpp"
#include "parallel/parallel_tbb.hpp"

namespace {

using namespace yardstick;

using ararat::bench::quantile;
using ararat::bench::thread_cpu_seconds;

bool agree(const FileHit& a, const FileHit& b, bool occlusion) {
    if (occlusion) return a.prim == b.prim;
    if (a.prim == b.prim) return true;
    if (a.prim == 0xFFFFFFFFu || b.prim == 0xFFFFFFFFu) return false;
    return std::abs(a.t - b.t) <= 1e-4f * std::max(std::abs(a.t), std::abs(b.t));
}

}  // namespace

int main(int argc, char** argv) {
    std::string obj, load_rays, raysets = "incoherent,shadow,nadir";
    int rounds = 9;
    std::size_t chunk = 32768;
    RTCBuildQuality quality = RTC_BUILD_QUALITY_HIGH;
    for (Args a(argc, argv); a.next();) {
        if (a.is("--load-rays")) load_rays = a.value();
        else if (a.is("--raysets")) raysets = a.value();
        else if (a.is("--rounds")) rounds = a.count(1);
        else if (a.is("--chunk")) chunk = std::size_t(a.count(1));
        else if (a.is("--quality")) quality = parse_quality(a.value());
        else if (a.is("--obj")) obj = a.value();
        else if (!a.arg().empty() && a.arg()[0] != '-' && obj.empty()) obj = a.arg();
        else fail("unknown option " + a.arg());
    }
    if (obj.empty() || load_rays.empty())
        fail("usage: yardstick_paired SCENE.obj --load-rays DIR [--raysets a,b] [--rounds N] [--chunk N]");

    // Ours: the scene as `ararat bench --obj` reads and builds it.
    ararat::SceneGeometry geom;
    try {
        ararat::io::ReadOptions ro;
        ro.require_materials = false;
        const auto d = ararat::io::read_scene(obj, ro);
        geom = ararat::build_scene_geometry(d, {}, ararat::TbbExecutor{});
    } catch (const std::exception& e) {
        fail(e.what());
    }
    // Embree: the same file as yardstick_embree reads it.
    const Mesh mesh = read_obj(obj);
    RTCDevice dev = rtcNewDevice(device_config(1).c_str());
    if (!dev) fail("rtcNewDevice failed");
    RTCScene scene = build_scene(dev, mesh, quality);

    for (const std::string& name : ararat::bench::split_list(raysets)) {
        std::uint32_t query = 0;
        std::vector<FileRay> frays;
        if (!ararat::tools::read_ray_file(load_rays + "/rays_" + name + ".bin", query, frays)) continue;
        const bool occlusion = query == 1;
        const std::vector<ararat::Ray> rays = ararat::bench::traced_rays(geom, frays);
        std::vector<FileHit> ours(rays.size()), theirs(rays.size());
        RTCIntersectContext ctx;
        rtcInitIntersectContext(&ctx);
        auto run_ours = [&](std::size_t b, std::size_t e) {
            for (std::size_t i = b; i < e; ++i) ours[i] = ararat::bench::trace_file_ray(geom, rays[i], occlusion);
        };
        auto run_embree = [&](std::size_t b, std::size_t e) {
            for (std::size_t i = b; i < e; ++i) theirs[i] = trace_one(scene, ctx, mesh, frays[i], query);
        };
        run_ours(0, rays.size());  // warm-up pass, untimed
        run_embree(0, rays.size());
        std::vector<double> ratio, rate_ours, rate_embree;
        std::size_t k = 0;
        for (int r = 0; r < rounds; ++r) {
            for (std::size_t b = 0; b < rays.size(); b += chunk, ++k) {
                const std::size_t e = std::min(rays.size(), b + chunk);
                double t_ours, t_embree;
                const bool ours_first = k % 2 == 0;
                for (int pass = 0; pass < 2; ++pass) {
                    const double c0 = thread_cpu_seconds();
                    if ((pass == 0) == ours_first) {
                        run_ours(b, e);
                        t_ours = thread_cpu_seconds() - c0;
                    } else {
                        run_embree(b, e);
                        t_embree = thread_cpu_seconds() - c0;
                    }
                }
                if (t_ours <= 0 || t_embree <= 0) continue;  // below the clock's resolution
                ratio.push_back(t_embree / t_ours);
                rate_ours.push_back(double(e - b) / t_ours * 1e-6);
                rate_embree.push_back(double(e - b) / t_embree * 1e-6);
            }
        }
        std::size_t n_agree = 0;
        for (std::size_t i = 0; i < rays.size(); ++i) n_agree += agree(ours[i], theirs[i], occlusion);
        std::printf("{\"type\":\"paired\",\"scene\":\"%s\",\"rayset\":\"%s\",\"query\":\"%s\",\"n_rays\":%zu,"
                    "\"chunk\":%zu,\"pairs\":%zu,\"ratio_median\":%.4f,\"ratio_q1\":%.4f,\"ratio_q3\":%.4f,"
                    "\"ours_mrays_cpu_s\":%.4f,\"embree_mrays_cpu_s\":%.4f,\"agree\":%.6f}\n",
                    obj.c_str(), name.c_str(), occlusion ? "occluded" : "closest", rays.size(), chunk, ratio.size(),
                    quantile(ratio, 0.5), quantile(ratio, 0.25), quantile(ratio, 0.75), quantile(rate_ours, 0.5),
                    quantile(rate_embree, 0.5), rays.empty() ? 1.0 : double(n_agree) / double(rays.size()));
        std::fflush(stdout);
    }
    rtcReleaseScene(scene);
    rtcReleaseDevice(dev);
    return 0;
}
