// `ararat bench`: hierarchy build and ray-tracing throughput of SceneGeometry on a scene file, a
// plain OBJ or a synthetic canopy. stdout: one JSON object per line (types "scene", "build",
// "trace"); tests/bench/yardstick_embree.cpp prints the same lines for Embree on the same rays,
// and scripts/bench puts them side by side (tests/bench/README.md).
//
// Ray and hit files: ararat/tools/ray_file.hpp.
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "ararat/core/error.hpp"
#include "ararat/core/rng.hpp"
#include "ararat/io/scene_reader.hpp"
#include "ararat/scene/build_geometry.hpp"
#include "ararat/scene/synthetic.hpp"
#include "ararat/scene/traceable.hpp"
#include "ararat/tools/ray_file.hpp"
#include "bench/bench_util.hpp"
#include "bench/ray_sets.hpp"
#include "bench/trace_file_rays.hpp"
#include "commands.hpp"
#include "parallel/parallel_tbb.hpp"

namespace ararat::cli {
namespace {

using BenchTbbExecutor = TbbExecutor;  // parallel/parallel_tbb.hpp (ararat::parallel)

using tools::FileHit;
using tools::FileRay;

using bench::RaySet;

using bench::median;
using bench::process_cpu_seconds;

double seconds_since(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

struct BenchOptions {
    std::string scene, obj, synthetic, load_rays, dump_rays, dump_hits, write_scene;
    std::string raysets = "nadir,incoherent,shadow", threads = "1,2";
    std::size_t n = 100000, n_rays = 1000000;
    int reps = 5;
    std::uint64_t seed = 1;
};

int run_bench(const BenchOptions& o, const GlobalOptions& g) {
    // 1. The scene.
    io::SceneDescription d;
    std::string label;
    if (!o.synthetic.empty()) {
        if (o.synthetic != "discs" && o.synthetic != "triangles")
            throw Error("--synthetic must be discs or triangles");
        // LAI 3, 2 m layer, spherical leaf angles, r = 5 cm; no ground: the yardstick
        // traces the same leaves, nothing else
        const synthetic::CanopyParams p = synthetic::bench_canopy(o.n, o.synthetic == "triangles", o.seed);
        synthetic::add_poisson_canopy(d, p);
        label = "synthetic-" + o.synthetic + "-" + std::to_string(o.n);
    } else {
        const std::string path = !o.obj.empty() ? o.obj : o.scene;
        if (path.empty()) throw Error("bench: give a SCENE, --obj FILE or --synthetic discs|triangles");
        io::ReadOptions ro;
        ro.require_materials = false;
        d = io::read_scene(path, ro);
        label = path;
    }
    if (!o.write_scene.empty()) {
        const auto parent = std::filesystem::path(o.write_scene).parent_path();
        if (!parent.empty()) std::filesystem::create_directories(parent);
        std::ofstream os(o.write_scene);
        if (!os) throw IoError(o.write_scene, 0, "cannot write");
        synthetic::write_wavefront(d, os);
    }
    auto emit = [](const nlohmann::json& j) { std::cout << j.dump() << std::endl; };
    const std::vector<int> threads = bench::int_list(o.threads, "--threads");
    const int reps = std::max(1, o.reps);

    // 2. Build: median over reps (at most 3 for large scenes), per thread count.
    SceneGeometry geom;
    for (int t : threads) {
        tbb::task_arena arena(t);
        std::vector<double> times, cpu;
        const int build_reps = d.triangles.size() + d.discs.size() > 200000 ? std::min(reps, 3) : reps;
        for (int r = 0; r < build_reps; ++r) {
            const double c0 = process_cpu_seconds();
            const auto t0 = std::chrono::steady_clock::now();
            arena.execute([&] { geom = build_scene_geometry(d, {}, BenchTbbExecutor{}); });
            times.push_back(seconds_since(t0));
            cpu.push_back(process_cpu_seconds() - c0);
        }
        emit({{"type", "build"}, {"tracer", "ararat"}, {"scene", label}, {"threads", t},
              {"median_s", median(times)}, {"cpu_s", median(cpu)}, {"reps", build_reps}});
    }
    if (threads.empty()) geom = build_scene_geometry(d, {}, BenchTbbExecutor{});
    const std::size_t prims = geom.stored_primitive_count();
    emit({{"type", "scene"}, {"tracer", "ararat"}, {"scene", label},
          {"triangles", d.triangles.size()}, {"discs", d.discs.size()},
          {"primitives", prims}, {"instanced_primitives", geom.instanced_primitive_count()},
          {"instances", geom.instance_count()}, {"prototypes", geom.prototype_count()},
          {"bytes", geom.memory_bytes()}, {"hierarchy_bytes", geom.hierarchy_bytes()},
          {"bytes_per_prim", prims ? double(geom.memory_bytes()) / double(prims) : 0.0},
          {"hierarchy_bytes_per_prim", prims ? double(geom.hierarchy_bytes()) / double(prims) : 0.0}});

    // 3. Ray sets: loaded, or generated over the finite box (file coordinates).
    std::vector<RaySet> sets;
    try {
        sets = bench::ray_sets(o.raysets, o.load_rays, bench::file_box(geom), o.n_rays, o.seed);
    } catch (const Error& e) {
        throw Error(std::string("bench: ") + e.what());
    }
    if (!o.dump_rays.empty()) {
        std::filesystem::create_directories(o.dump_rays);
        for (const RaySet& s : sets) tools::write_ray_file(o.dump_rays + "/rays_" + s.name + ".bin", s.query, s.rays);
    }

    // 4. Trace: rays converted to traced coordinates once (not timed), then timed per thread
    //    count as the median of reps passes over all rays (chunks of 1024 through oneTBB).
    for (const RaySet& s : sets) {
        const std::vector<Ray> rays = bench::traced_rays(geom, s.rays);
        std::vector<FileHit> hits(rays.size());
        const bool occlusion = s.query == 1;
        for (int t : threads) {
            tbb::task_arena arena(t);
            std::vector<double> times, cpu;
            std::size_t n_hit = 0;
            for (int r = 0; r < reps; ++r) {
                const double c0 = process_cpu_seconds();
                const auto t0 = std::chrono::steady_clock::now();
                arena.execute([&] { n_hit = bench::trace_all(geom, rays, occlusion, hits.data()); });
                times.push_back(seconds_since(t0));
                cpu.push_back(process_cpu_seconds() - c0);
            }
            const double med = median(times);
            emit({{"type", "trace"}, {"tracer", "ararat"}, {"scene", label}, {"rayset", s.name},
                  {"query", occlusion ? "occluded" : "closest"}, {"threads", t}, {"n_rays", rays.size()},
                  {"median_s", med}, {"mrays_s", med > 0 ? double(rays.size()) / med * 1e-6 : 0.0},
                  {"cpu_s", median(cpu)}, {"mrays_cpu_s", median(cpu) > 0 ? double(rays.size()) / median(cpu) * 1e-6 : 0.0},
                  {"hit_frac", rays.empty() ? 0.0 : double(n_hit) / double(rays.size())}, {"reps", reps}});
        }
#ifdef ARARAT_BVH_STATS
        {
            auto& st = accel::bvh_stats();
            const double nr = double(rays.size()) * reps * threads.size();
            std::cerr << s.name << ": nodes/ray " << double(st.nodes) / nr << " leaves/ray "
                      << double(st.leaves) / nr << " prims/ray " << double(st.prims) / nr << "\n";
            st.nodes = st.leaves = st.prims = 0;
        }
#endif
        if (!o.dump_hits.empty()) {
            std::filesystem::create_directories(o.dump_hits);
            tools::write_hit_file(o.dump_hits + "/hits_" + s.name + ".bin", s.query, hits);
        }
    }
    if (!g.quiet && sets.empty()) std::cerr << "ararat bench: no ray sets traced\n";
    return 0;
}

}  // namespace

Action add_bench(CLI::App& app, const GlobalOptions& g) {
    auto o = std::make_shared<BenchOptions>();
    app.description(
        "Benchmark the acceleration structure: build time, memory and closest/any-hit throughput on a\n"
        "scene, a plain OBJ or a synthetic canopy. Prints one JSON object per line (scene, build,\n"
        "trace). See tests/bench/README.md and scripts/bench (side by side with Embree).");
    app.add_option("scene", o->scene, "scene file (extended Wavefront or plain OBJ)");
    app.add_option("--obj", o->obj, "plain OBJ file");
    app.add_option("--synthetic", o->synthetic, "synthetic Poisson canopy instead of a file: discs|triangles")
        ->check(CLI::IsMember({"discs", "triangles"}));
    app.add_option("--n", o->n, "leaves in the synthetic canopy (LAI 3, 2 m layer, spherical, r = 5 cm)")
        ->capture_default_str();
    app.add_option("--rays", o->n_rays, "rays per generated ray set")->capture_default_str();
    app.add_option("--load-rays", o->load_rays, "read DIR/rays_<set>.bin instead of generating rays");
    app.add_option("--dump-rays", o->dump_rays, "write the ray sets to DIR/rays_<set>.bin");
    app.add_option("--dump-hits", o->dump_hits, "write DIR/hits_<set>.bin");
    app.add_option("--write-scene", o->write_scene, "write the (synthetic) scene as extended Wavefront");
    app.add_option("--raysets", o->raysets, "comma-separated: nadir, incoherent, shadow")->capture_default_str();
    app.add_option("--threads", o->threads, "comma-separated thread counts")->capture_default_str();
    app.add_option("--reps", o->reps, "repetitions per measurement (the median is reported)")->capture_default_str();
    app.add_option("--seed", o->seed, "seed of the synthetic scene and the rays")->capture_default_str();
    return [o, &g] { return run_bench(*o, g); };
}

}  // namespace ararat::cli
