// Acceleration throughput as a google-benchmark program (tests/bench/README.md; `ararat bench`
// prints the same measurements as JSON lines for scripts, this one is for google-benchmark's
// tooling: --benchmark_filter, --benchmark_repetitions, --benchmark_format=json, ...):
//   build/bench/bench_accel [SCENE | --obj FILE | --synthetic triangles|discs] [--n N]
//                           [--load-rays DIR] [--rays N] [--raysets nadir,incoherent,shadow]
//                           [--benchmark_...]
// Default: the synthetic triangle canopy of 100 000 leaves (LAI 3, 2 m layer, spherical leaf
// angles, r = 5 cm) and 200 000 generated rays per set. Benchmarks:
//   build/T             SceneGeometry build with T oneTBB threads (counters: bytes per primitive)
//   SET/QUERY/T         closest-hit or any-hit over every ray of the set with T threads;
//                       the "rays" counter is the rate (rays per second, wall clock)
// Bad arguments and unreadable files: one line on stderr, exit status 2.
#include <benchmark/benchmark.h>
#include <tbb/task_arena.h>

#include <cstdint>
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "ararat/core/error.hpp"
#include "ararat/io/scene_reader.hpp"
#include "ararat/scene/build_geometry.hpp"
#include "ararat/scene/synthetic.hpp"
#include "ararat/scene/traceable.hpp"
#include "ararat/tools/ray_file.hpp"
#include "bench/bench_util.hpp"
#include "bench/ray_sets.hpp"
#include "bench/trace_file_rays.hpp"
#include "parallel/parallel_tbb.hpp"

using namespace ararat;

namespace {

struct Options {
    std::string scene, synthetic = "triangles", load_rays, raysets = "nadir,incoherent,shadow";
    std::size_t n = 100000, rays = 200000;
};

Options parse(int argc, char** argv) {
    Options o;
    auto value = [&](int& i) -> std::string {
        if (i + 1 >= argc) throw Error(std::string("bench_accel: ") + argv[i] + " needs a value");
        return argv[++i];
    };
    auto count = [&](int& i) -> std::size_t {
        const std::string flag = argv[i], v = value(i);
        const std::vector<int> x = bench::int_list(v, flag, 0);  // (0 and below become 0)
        if (x.size() != 1 || x[0] == 0) throw Error("bench_accel: " + flag + " needs one positive integer");
        return std::size_t(x[0]);
    };
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        if (a == "--obj") o.scene = value(i), o.synthetic.clear();
        else if (a == "--synthetic") o.synthetic = value(i);
        else if (a == "--n") o.n = count(i);
        else if (a == "--rays") o.rays = count(i);
        else if (a == "--load-rays") o.load_rays = value(i);
        else if (a == "--raysets") o.raysets = value(i);
        else if (!a.empty() && a[0] != '-') o.scene = a, o.synthetic.clear();
        else throw Error("bench_accel: unknown option " + a);
    }
    if (!o.synthetic.empty() && o.synthetic != "triangles" && o.synthetic != "discs")
        throw Error("bench_accel: --synthetic must be triangles or discs");
    return o;
}

struct Case {
    io::SceneDescription description;
    SceneGeometry geometry;
    std::vector<bench::RaySet> sets;
    std::vector<std::vector<Ray>> traced;  ///< per set, in traced coordinates
};

Case& the_case() {
    static Case c;
    return c;
}

void load(const Options& o) {
    Case& c = the_case();
    if (o.synthetic.empty()) {
        io::ReadOptions ro;
        ro.require_materials = false;  // a plain OBJ has none
        c.description = io::read_scene(o.scene, ro);
    } else {
        synthetic::add_poisson_canopy(c.description, synthetic::bench_canopy(o.n, o.synthetic == "triangles"));
    }
    c.geometry = build_scene_geometry(c.description, {}, TbbExecutor{});
    c.sets = bench::ray_sets(o.raysets, o.load_rays, bench::file_box(c.geometry), o.rays, 1);
    for (const bench::RaySet& s : c.sets) c.traced.push_back(bench::traced_rays(c.geometry, s.rays));
}

void bm_build(benchmark::State& state) {
    const Case& c = the_case();
    tbb::task_arena arena(int(state.range(0)));
    std::size_t bytes = 0, prims = 0;
    for (auto _ : state) {
        SceneGeometry g;
        arena.execute([&] { g = build_scene_geometry(c.description, {}, TbbExecutor{}); });
        bytes = g.memory_bytes();
        prims = g.instanced_primitive_count();
        benchmark::DoNotOptimize(bytes);
    }
    state.counters["prims"] = double(prims);
    state.counters["bytes_per_prim"] = prims ? double(bytes) / double(prims) : 0.0;
}

void bm_trace(benchmark::State& state, std::size_t set) {
    const Case& c = the_case();
    const std::vector<Ray>& rays = c.traced[set];
    const bool occlusion = c.sets[set].query == 1;
    tbb::task_arena arena(int(state.range(0)));
    std::size_t hits = 0;
    for (auto _ : state) arena.execute([&] { hits = bench::trace_all(c.geometry, rays, occlusion); });
    state.counters["rays"] =
        benchmark::Counter(double(rays.size()), benchmark::Counter::kIsIterationInvariantRate);
    state.counters["hit_frac"] = rays.empty() ? 0.0 : double(hits) / double(rays.size());
}

}  // namespace

static void print_help() {
    std::printf(
        "bench_accel: acceleration build and ray throughput (google-benchmark)\n"
        "  bench_accel [SCENE | --obj FILE | --synthetic triangles|discs] [--n N]\n"
        "              [--load-rays DIR] [--rays N] [--raysets nadir,incoherent,shadow] [--benchmark_...]\n"
        "  default: --synthetic triangles --n 100000 --rays 200000 (generated ray sets)\n"
        "  benchmarks: build/T (bytes_per_prim), SET/QUERY/T (rays = rays per second), T = 1, 2 threads\n"
        "google-benchmark's options:\n");
    benchmark::PrintDefaultHelp();
}

int main(int argc, char** argv) {
    benchmark::Initialize(&argc, argv, print_help);  // removes the --benchmark_* flags
    try {
        const Options o = parse(argc, argv);
        load(o);
    } catch (const std::exception& e) {
        const std::string msg = e.what();
        std::fprintf(stderr, "%s%s\n", msg.rfind("bench_accel:", 0) == 0 ? "" : "bench_accel: ", msg.c_str());
        return 2;
    }
    const Case& c = the_case();
    benchmark::RegisterBenchmark("build", bm_build)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
    for (std::size_t s = 0; s < c.sets.size(); ++s) {
        const std::string name = c.sets[s].name + (c.sets[s].query == 1 ? "/occluded" : "/closest");
        benchmark::RegisterBenchmark(name.c_str(), [s](benchmark::State& st) { bm_trace(st, s); })
            ->Arg(1)
            ->Arg(2)
            ->Unit(benchmark::kMillisecond)
            ->UseRealTime();
    }
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    return 0;
}
