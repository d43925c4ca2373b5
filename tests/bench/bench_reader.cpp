// Scene-reader parse speed: a 1-million-leaf Poisson canopy (discs, or triangles) written as
// extended Wavefront, then read back with read_scene (file read + parse + material check).
// Reports MB/s of object text (decimal MB) and description bytes per primitive.
//   build/bench/bench_reader [--benchmark_filter=...]
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "ararat/core/math.hpp"
#include "ararat/io/scene_reader.hpp"
#include "ararat/io/scene_stats.hpp"
#include "ararat/scene/synthetic.hpp"

namespace fs = std::filesystem;

namespace {

constexpr std::size_t kLeaves = 1'000'000;

/// Writes (once per process) the canopy file and its material library; returns the obj path.
const std::string& canopy_file(bool triangles) {
    static std::string paths[2];
    std::string& path = paths[triangles ? 1 : 0];
    if (!path.empty()) return path;
    const fs::path dir = fs::temp_directory_path() / "ararat_bench_reader";
    fs::create_directories(dir);
    std::ofstream(dir / "canopy.matlib") << "srm leaf 0.45\nsrm soil 0.2\n";
    ararat::synthetic::CanopyParams p;
    p.lai = 3.0;
    p.leaf_radius = 0.05;
    // tile so that round(LAI * area / (pi r^2)) = kLeaves
    p.tile_x = p.tile_y =
        std::sqrt(double(kLeaves) * ararat::kPi * p.leaf_radius * p.leaf_radius / p.lai);
    p.triangles = triangles;
    ararat::io::SceneDescription d;
    ararat::synthetic::add_poisson_canopy(d, p);
    path = (dir / (triangles ? "canopy_triangles.obj" : "canopy_discs.obj")).string();
    std::ofstream os(path);
    ararat::synthetic::write_wavefront(d, os, "canopy.matlib");
    return path;
}

void read_canopy(benchmark::State& state, bool triangles) {
    const std::string& path = canopy_file(triangles);
    const double bytes = double(fs::file_size(path));
    std::size_t prims = 0, memory = 0;
    for (auto _ : state) {
        const ararat::io::SceneDescription d = ararat::io::read_scene(path);
        prims = d.triangles.size() + d.discs.size() + d.planes.size();
        memory = ararat::io::description_memory_bytes(d);
        benchmark::DoNotOptimize(d.vertices.data());
    }
    state.SetBytesProcessed(std::int64_t(bytes) * std::int64_t(state.iterations()));
    state.counters["MB/s"] =
        benchmark::Counter(bytes / 1e6 * double(state.iterations()), benchmark::Counter::kIsRate);
    state.counters["file_MB"] = bytes / 1e6;
    state.counters["primitives"] = double(prims);
    state.counters["bytes/prim"] = prims ? double(memory) / double(prims) : 0.0;
}

void BM_read_discs(benchmark::State& state) { read_canopy(state, false); }
void BM_read_triangles(benchmark::State& state) { read_canopy(state, true); }

}  // namespace

BENCHMARK(BM_read_discs)->Unit(benchmark::kMillisecond)->Iterations(3)->UseRealTime();
BENCHMARK(BM_read_triangles)->Unit(benchmark::kMillisecond)->Iterations(3)->UseRealTime();

int main(int argc, char** argv) {
    benchmark::Initialize(&argc, argv);
    if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    std::error_code ec;
    fs::remove_all(fs::temp_directory_path() / "ararat_bench_reader", ec);  // ~230 MB of text
    return 0;
}
