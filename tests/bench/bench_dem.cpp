// bench_dem: DEM terrain end to end (a benchmark, not a test; tests/bench/README.md).
//
// For DEMs of N x N samples (10 m pixels; flat, fractal terrain, white noise), written as
// GeoTIFFs through the GDAL adapter: the time to load (GDAL) and build the height field, and
// the render rate through run_job (a brf job, all scattering orders: nadir and oblique camera
// rays, shadow rays to the sun, incoherent secondary rays), on one thread. Yardsticks in the
// same process: a flat DEM of the same size, an infinite plane, and (at the mesh size) the same
// triangles as an explicit mesh in our own hierarchy.
//
//   build/bench/bench_dem [SIZES...] [--rays N] [--mesh N]
//   (defaults: sizes 1024 4096 8192, 40000 camera paths per view, mesh 1024)
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "ararat/core/rng.hpp"
#include "ararat/geometry/height_field.hpp"
#include "ararat/io/dem_source.hpp"
#include "ararat/io/geotiff.hpp"
#include "ararat/io/job.hpp"
#include "ararat/io/results.hpp"

using namespace ararat;
namespace fs = std::filesystem;

namespace {

/// Fractal relief (sum of bilinear value-noise octaves, amplitude ~ relief) plus white noise.
std::vector<float> fbm(std::size_t n, double relief, double noise, std::uint64_t seed) {
    RngStream g(seed, 19, 0, 0);
    std::vector<double> h(n * n, 0.0);
    for (int o = 1; (n >> o) >= 2; ++o) {
        const std::size_t cells = std::size_t(1) << o, m = cells + 1;
        std::vector<double> lat(m * m);
        for (double& v : lat) v = 2 * g.next_double() - 1;
        const double amp = relief * std::pow(0.5, 0.8 * o), scale = double(cells) / double(n);
        for (std::size_t j = 0; j < n; ++j) {
            const double fy = double(j) * scale;
            const std::size_t ly = std::min(std::size_t(fy), cells - 1);
            const double wy = fy - double(ly);
            for (std::size_t i = 0; i < n; ++i) {
                const double fx = double(i) * scale;
                const std::size_t lx = std::min(std::size_t(fx), cells - 1);
                const double wx = fx - double(lx);
                const double* l0 = &lat[ly * m + lx];
                const double* l1 = l0 + m;
                h[j * n + i] += amp * ((l0[0] * (1 - wx) + l0[1] * wx) * (1 - wy) + (l1[0] * (1 - wx) + l1[1] * wx) * wy);
            }
        }
    }
    std::vector<float> out(n * n);
    for (std::size_t k = 0; k < n * n; ++k) out[k] = float(h[k] + noise * (2 * g.next_double() - 1));
    return out;
}

std::vector<float> heights(const std::string& kind, std::size_t n) {
    if (kind == "flat") return std::vector<float>(n * n, 100.0f);
    if (kind == "fractal") return fbm(n, 1500.0, 1.0, 8);  // ~1 km of relief, 1 m of noise
    RngStream g(5, 3, 0, 0);  // white noise: +-30 m per 10 m pixel (slopes up to 6:1), the worst case
    std::vector<float> h(n * n);
    for (auto& v : h) v = float(100 + 30 * (2 * g.next_double() - 1));
    return h;
}

struct Rate {
    double paths_per_cpu_s = 0, rays_per_cpu_s = 0, build_s = 0;
};

Rate render(const fs::path& dir, const std::string& obj, double half, std::size_t rays) {
    const fs::path job = dir / "job.toml";
    std::ofstream(job) << "[scene]\nobjects = \"" << obj << "\"\nmaterials = \"m.matlib\"\n"
                       << "[spectral]\nbands_nm = [650, 860]\n[sun]\nzenith_deg = 30.0\nazimuth_deg = 40.0\n"
                       << "[sensor]\ntype = \"brf\"\nview_zenith_deg = [0, 45]\nview_azimuth_deg = [0]\n"
                       << "target = [" << -0.8 * half << ", " << -0.8 * half << ", " << 0.8 * half << ", " << 0.8 * half
                       << "]\n[sampling]\nrays_per_view = " << rays << "\nmax_order = 0\n";
    const io::JobSpec j = io::load_job(job.string(), {});
    io::RunOptions o;
    o.threads = 1;
    const io::RunResult r = io::run_job(j, o);
    Rate out;
    out.paths_per_cpu_s = double(r.stats.camera_paths) / r.stats.trace_cpu_seconds;
    out.rays_per_cpu_s = double(r.stats.rays_traced + r.stats.shadow_rays) / r.stats.trace_cpu_seconds;
    out.build_s = r.stats.build_seconds;
    return out;
}

void write_mesh(const fs::path& path, const std::vector<float>& h, std::size_t n, double x0, double y0, double d) {
    std::ofstream o(path);
    o.precision(9);
    o << "usemtl soil\n";
    for (std::size_t j = 0; j < n; ++j)
        for (std::size_t i = 0; i < n; ++i)
            o << "v " << x0 + (double(i) + 0.5) * d << ' ' << y0 - (double(j) + 0.5) * d << ' ' << h[j * n + i] << '\n';
    for (std::size_t j = 0; j + 1 < n; ++j)
        for (std::size_t i = 0; i + 1 < n; ++i) {
            const std::size_t a = j * n + i + 1, b = a + 1, c = a + n + 1, dd = a + n;
            o << "f " << a << ' ' << b << ' ' << c << "\nf " << a << ' ' << c << ' ' << dd << '\n';
        }
}

}  // namespace

int main(int argc, char** argv) {
    std::vector<std::size_t> sizes;
    std::size_t rays = 40000, mesh_n = 1024;
    for (int k = 1; k < argc; ++k) {
        const std::string a = argv[k];
        if (a == "--rays" && k + 1 < argc) rays = std::strtoull(argv[++k], nullptr, 10);
        else if (a == "--mesh" && k + 1 < argc) mesh_n = std::strtoull(argv[++k], nullptr, 10);
        else sizes.push_back(std::strtoull(a.c_str(), nullptr, 10));
    }
    if (sizes.empty()) sizes = {1024, 4096, 8192};
    const fs::path dir = fs::temp_directory_path() / ("ararat_bench_dem_" + std::to_string(::getpid()));
    fs::create_directories(dir);
    std::ofstream(dir / "m.matlib") << "srm soil 0.3\n";
    std::ofstream(dir / "plane.obj") << "v 0 0 1\nv 0 0 100\nusemtl soil\nplane -2 -1\n";
    std::printf("# bench_dem: one thread, %zu camera paths per view, 2 views, all orders, rho 0.3\n", rays);
    std::printf("%-8s %-8s %10s %10s %12s %12s %8s\n", "size", "kind", "load_s", "build_s", "paths/cpu_s",
                "rays/cpu_s", "vs_flat");
    for (const std::size_t n : sizes) {
        const double d = 10.0, half = 0.5 * double(n - 1) * d;
        const double x0 = -0.5 * double(n) * d, y0 = 0.5 * double(n) * d;
        double flat_rate = 0;
        for (const std::string kind : {"flat", "fractal", "white"}) {
            const std::vector<float> h = heights(kind, n);
            io::GeoRaster g;
            g.cols = g.rows = int(n);
            g.band_names = {"height"};
            g.data = h;
            g.geotransform = {x0, d, 0, y0, 0, -d};
            const std::string tif = (dir / ("dem_" + kind + ".tif")).string();
            io::write_geotiff(tif, g);
            // load (GDAL) + build (the height field and its hierarchy), outside the render
            const auto t0 = std::chrono::steady_clock::now();
            const DemRaster r = io::read_dem_raster(tif);
            const auto t1 = std::chrono::steady_clock::now();
            const HeightField hf({r.x0, r.y0}, r.dx, r.dy, std::size_t(r.cols), std::size_t(r.rows), r.heights);
            const auto t2 = std::chrono::steady_clock::now();
            std::ofstream(dir / "dem.obj") << "usemtl soil\ndem -filename dem_" << kind << ".tif\n";
            const Rate rate = render(dir, "dem.obj", half, rays);
            if (kind == "flat") flat_rate = rate.rays_per_cpu_s;
            std::printf("%-8zu %-8s %10.3f %10.3f %12.0f %12.0f %8.2f\n", n, kind.c_str(),
                        std::chrono::duration<double>(t1 - t0).count(), std::chrono::duration<double>(t2 - t1).count(),
                        rate.paths_per_cpu_s, rate.rays_per_cpu_s, rate.rays_per_cpu_s / flat_rate);
            std::fflush(stdout);
            if (n == mesh_n && kind == "fractal") {
                write_mesh(dir / "mesh.obj", h, n, x0, y0, d);
                const Rate m = render(dir, "mesh.obj", half, rays);
                std::printf("%-8zu %-8s %10s %10.3f %12.0f %12.0f %8s  (same triangles as a mesh: dem/mesh %.2f)\n", n,
                            "mesh", "-", m.build_s, m.paths_per_cpu_s, m.rays_per_cpu_s, "-",
                            rate.rays_per_cpu_s / m.rays_per_cpu_s);
                fs::remove(dir / "mesh.obj");
            }
            fs::remove(tif);
        }
        const Rate p = render(dir, "plane.obj", half, rays);
        std::printf("%-8zu %-8s %10s %10s %12.0f %12.0f %8.2f  (infinite plane)\n", n, "plane", "-", "-", p.paths_per_cpu_s,
                    p.rays_per_cpu_s, p.rays_per_cpu_s / flat_rate);
    }
    fs::remove_all(dir);
    return 0;
}
