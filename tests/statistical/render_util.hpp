#pragma once
// Shared set-up of the end-to-end render tests: a scratch folder for scene, material and job
// files that runs jobs through run_job, and small scene generators.
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "ararat/core/math.hpp"
#include "ararat/core/rng.hpp"
#include "ararat/core/vec.hpp"
#include "ararat/io/job.hpp"
#include "ararat/io/results.hpp"

namespace ararat::test {

namespace fs = std::filesystem;

/// Runs in `dir` for its lifetime (relative paths given with --set are read from the current
/// folder, like the command line's); restores the previous folder.
struct InDir {
    fs::path old;
    explicit InDir(const fs::path& dir) : old(fs::current_path()) { fs::current_path(dir); }
    ~InDir() {
        std::error_code ec;
        fs::current_path(old, ec);
    }
    InDir(const InDir&) = delete;
    InDir& operator=(const InDir&) = delete;
};

/// A temporary folder for scene, material and job files; run() loads a job written there
/// (with --set overrides, relative to the folder) and renders it.
struct Scratch {
    fs::path dir;
    Scratch() {
        static int k = 0;
        dir = fs::temp_directory_path() / ("ararat_render_" + std::to_string(::getpid()) + "_" + std::to_string(k++));
        fs::create_directories(dir);
    }
    ~Scratch() {
        std::error_code ec;
        fs::remove_all(dir, ec);
    }
    std::string write(const std::string& name, const std::string& text) const {
        std::ofstream(dir / name) << text;
        return (dir / name).string();
    }
    io::RunResult run(const std::string& job_text, const std::vector<std::string>& sets = {}, int threads = 2) const {
        const InDir here(dir);
        const io::JobSpec j = io::load_job(write("job.toml", job_text), sets);
        io::RunOptions o;
        o.threads = threads;
        return io::run_job(j, o);
    }
};

/// A square ground mesh [-h, h]^2 at z = 0 of n x n cells, 2 triangles each (shared vertices).
inline std::string ground_mesh(int n, double h, const std::string& material) {
    std::ostringstream s;
    s.precision(17);
    s << "usemtl " << material << "\n";
    for (int j = 0; j <= n; ++j)
        for (int i = 0; i <= n; ++i) s << "v " << -h + 2 * h * i / n << ' ' << -h + 2 * h * j / n << " 0\n";
    auto id = [&](int i, int j) { return j * (n + 1) + i + 1; };
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
            s << "f " << id(i, j) << ' ' << id(i + 1, j) << ' ' << id(i + 1, j + 1) << "\n";
            s << "f " << id(i, j) << ' ' << id(i + 1, j + 1) << ' ' << id(i, j + 1) << "\n";
        }
    return s.str();
}

/// A periodic disc canopy for the identity tests: n discs of radius r, centres uniform over
/// the tile [0, w]^2 at heights [z0, z0 + h], normals uniform over the sphere (G = 1/2), all
/// of material `leaf`; plus a horizontal ground plane of material `soil` at z = 0 unless
/// with_ground is false. shift moves every centre by (dx, dy) modulo the tile (the same
/// infinite scene); translate moves everything (file coordinates).
struct DiscCanopy {
    int n = 600;
    double w = 4, r = 0.1, z0 = 0.2, h = 1.0;
    std::uint64_t seed = 5;
    bool with_ground = true;
    double dx = 0, dy = 0;
    Vec3d translate{0, 0, 0};

    std::string obj() const {
        std::ostringstream o;
        o.precision(17);
        const Vec3d t = translate;
        if (with_ground) o << "v 0 0 1\nv " << t.x << ' ' << t.y << ' ' << t.z << "\nusemtl soil\nplane -2 -1\n";
        o << "usemtl leaf\n";
        RngStream rng(seed, 0, 0, 0);
        auto wrap = [&](double v) { return v - w * std::floor(v / w); };
        for (int i = 0; i < n; ++i) {
            const double x = wrap(w * rng.next_double() + dx), y = wrap(w * rng.next_double() + dy);
            const double z = z0 + h * rng.next_double();
            const double cz = 2 * rng.next_double() - 1, ph = 2 * kPi * rng.next_double();
            const double sz = std::sqrt(std::max(0.0, 1 - cz * cz));
            o << "v " << x + t.x << ' ' << y + t.y << ' ' << z + t.z << "\nv " << sz * std::cos(ph) << ' '
              << sz * std::sin(ph) << ' ' << cz << "\ndisc -2 -1 " << r << "\n";
        }
        return o.str();
    }
    /// The job keys that make it periodic with the tile as target.
    std::vector<std::string> periodic_sets() const {
        auto rect = [&](double x0, double y0, double x1, double y1) {
            std::ostringstream o;
            o.precision(17);
            o << "[" << x0 << ", " << y0 << ", " << x1 << ", " << y1 << "]";
            return o.str();
        };
        const std::string tile = rect(translate.x, translate.y, translate.x + w, translate.y + w);
        return {"scene.periodic=true", "scene.tile=" + tile, "sensor.target=" + tile};
    }
};

/// |a - b| in units of their combined standard error.
inline double z_score(double a, double se_a, double b, double se_b) {
    return std::abs(a - b) / std::sqrt(se_a * se_a + se_b * se_b);
}

}  // namespace ararat::test
