// Scene build cost of user boxes and of unused prototypes: the same N leaves (a Poisson canopy,
// bench_canopy) as extended-Wavefront text, flat and in several box layouts, parsed with
// parse_scene_text and built with build_scene_geometry; prints parse and build times (median of
// --reps runs), each layout's build time over the flat one's, and what the geometry stores.
// With --obj, the same times for scene files instead (read_scene; materials not required).
//   build/bench/bench_build [--n N] [--unused M] [--reps R] [--threads T] [--discs] [--obj FILE...]
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include "ararat/io/scene_reader.hpp"
#include "ararat/io/scene_stats.hpp"
#include "ararat/scene/build_geometry.hpp"
#include "ararat/scene/synthetic.hpp"
#include "ararat/scene/traceable.hpp"
#include "parallel/parallel_tbb.hpp"

namespace {

using namespace ararat;

/// How each leaf is written.
enum class Layout {
    flat,       ///< no boxes
    boxed,      ///< `!{ ... !}` around every leaf
    named,      ///< `!{ g leafK ... !}`
    nested,     ///< plant > branch > leaf boxes (10 leaves a branch, 10 branches a plant)
    translated, ///< every leaf's box holds `transformation_matrix translate`, the leaf around 0
    unused,     ///< flat, plus M leaves in `#define` boxes of 100 leaves that nothing clones
};
const char* name_of(Layout l) {
    switch (l) {
        case Layout::flat: return "flat";
        case Layout::boxed: return "box per leaf";
        case Layout::named: return "named box per leaf";
        case Layout::nested: return "nested boxes";
        case Layout::translated: return "translated box per leaf";
        case Layout::unused: return "flat + unused #define";
    }
    return "";
}

/// The scene text of the canopy `c` (group 0 only) in layout l; `unused` leaves of `spare` go
/// into definitions.
std::string scene_text(const SceneDescription& c, const SceneDescription& spare, Layout l) {
    std::ostringstream os;
    os.precision(9);
    os << "usemtl leaf\n";
    const bool tri = !c.triangles.empty();
    const std::size_t n = tri ? c.triangles.size() : c.discs.size();
    const std::size_t per = tri ? 3 : 2;
    auto leaf = [&](const SceneDescription& s, std::size_t i, const Vec3d& shift) {
        for (std::size_t k = 0; k < per; ++k) {
            const Vec3d v = s.vertices[per * i + k] - (k == 0 || tri ? shift : Vec3d{0, 0, 0});
            os << "v " << v.x << ' ' << v.y << ' ' << v.z << '\n';
        }
        if (tri)
            os << "f -3 -2 -1\n";
        else
            os << "disc -2 -1 " << s.discs[i].radius << '\n';
    };
    for (std::size_t i = 0; i < n; ++i) {
        switch (l) {
            case Layout::flat:
            case Layout::unused: leaf(c, i, {0, 0, 0}); break;
            case Layout::boxed:
                os << "!{\n";
                leaf(c, i, {0, 0, 0});
                os << "!}\n";
                break;
            case Layout::named:
                os << "!{\ng leaf" << i << '\n';
                leaf(c, i, {0, 0, 0});
                os << "!}\n";
                break;
            case Layout::nested:
                if (i % 100 == 0) os << "!{\ng plant" << i / 100 << '\n';
                if (i % 10 == 0) os << "!{\n";
                os << "!{\n";
                leaf(c, i, {0, 0, 0});
                os << "!}\n";
                if (i % 10 == 9 || i + 1 == n) os << "!}\n";
                if (i % 100 == 99 || i + 1 == n) os << "!}\n";
                break;
            case Layout::translated: {
                const Vec3d o = c.vertices[per * i];
                os << "!{\ntransformation_matrix translate " << o.x << ' ' << o.y << ' ' << o.z << '\n';
                leaf(c, i, o);
                os << "!}\n";
                break;
            }
        }
    }
    if (l == Layout::unused) {
        const std::size_t m = tri ? spare.triangles.size() : spare.discs.size();
        for (std::size_t i = 0; i < m; ++i) {
            if (i % 100 == 0) os << "!{\n#define\ng unused" << i / 100 << '\n';
            leaf(spare, i, {0, 0, 0});
            if (i % 100 == 99 || i + 1 == m) os << "!}\n";
        }
    }
    return os.str();
}

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
}

template <class F>
double seconds(F&& f) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// One table row: parse (or read) and build times of what `parse` returns, median of reps.
struct Row {
    double parse = 0, build = 0;
    std::size_t groups = 0, stored = 0, memory = 0, description = 0;
};
Row measure(const std::function<SceneDescription()>& parse, int reps, tbb::task_arena& arena) {
    std::vector<double> tp, tb;
    Row r;
    for (int k = 0; k < reps; ++k) {
        SceneDescription d;
        tp.push_back(seconds([&] { d = parse(); }));
        SceneGeometry g;
        tb.push_back(seconds([&] { arena.execute([&] { g = build_scene_geometry(d, {}, TbbExecutor{}); }); }));
        r.groups = d.groups.size();
        r.stored = g.stored_primitive_count();
        r.memory = g.memory_bytes();
        r.description = io::description_memory_bytes(d);
    }
    r.parse = median(tp);
    r.build = median(tb);
    return r;
}

void header() {
    std::printf("%-24s %8s %8s %8s %12s %8s %10s %8s %8s\n", "layout", "MB text", "parse s", "build s",
                "build/first", "groups", "stored", "geom MB", "desc MB");
}
void print(const std::string& name, double bytes, const Row& r, double first_build) {
    std::printf("%-24s %8.1f %8.3f %8.3f %12.2f %8zu %10zu %8.1f %8.1f\n", name.c_str(), bytes / 1e6, r.parse,
                r.build, r.build / first_build, r.groups, r.stored, double(r.memory) / 1e6, double(r.description) / 1e6);
}

}  // namespace

int main(int argc, char** argv) {
    std::size_t n = 37183, unused = 1'000'000;
    int reps = 3, threads = 1;
    bool discs = false;
    std::vector<std::string> files;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        auto next = [&] {
            if (i + 1 >= argc) {
                std::fprintf(stderr, "%s needs a value\n", a.c_str());
                std::exit(2);
            }
            return std::strtoull(argv[++i], nullptr, 10);
        };
        if (a == "--n") n = next();
        else if (a == "--unused") unused = next();
        else if (a == "--reps") reps = int(next());
        else if (a == "--threads") threads = int(next());
        else if (a == "--discs") discs = true;
        else if (a == "--obj") while (i + 1 < argc && argv[i + 1][0] != '-') files.push_back(argv[++i]);
        else {
            std::fprintf(stderr, "usage: bench_build [--n N] [--unused M] [--reps R] [--threads T] [--discs] "
                                 "[--obj FILE...]\n");
            return 2;
        }
    }
    io::ReadOptions ro;
    ro.require_materials = false;  // geometry only: "leaf" may stay an undefined name
    tbb::task_arena arena(threads);
    if (!files.empty()) {
        std::printf("%d thread(s), median of %d (MB text: the file)\n", threads, reps);
        header();
        double first = 0;
        for (const auto& f : files) {
            const Row r = measure([&] { return io::read_scene(f, ro); }, reps, arena);
            if (first == 0) first = r.build;
            print(f, double(std::filesystem::file_size(f)), r, first);
        }
        return 0;
    }
    SceneDescription canopy, spare;
    synthetic::add_poisson_canopy(canopy, synthetic::bench_canopy(n, !discs, 1));
    synthetic::add_poisson_canopy(spare, synthetic::bench_canopy(unused, !discs, 2));
    std::printf("%zu %s, %d thread(s), median of %d\n", discs ? canopy.discs.size() : canopy.triangles.size(),
                discs ? "discs" : "triangles", threads, reps);
    header();
    double flat = 0;
    for (Layout l : {Layout::flat, Layout::boxed, Layout::named, Layout::nested, Layout::translated, Layout::unused}) {
        const std::string text = scene_text(canopy, spare, l);
        const Row r = measure([&] { return io::parse_scene_text(text, "bench.obj", ro); }, reps, arena);
        if (l == Layout::flat) flat = r.build;
        print(name_of(l), double(text.size()), r, flat);
    }
    return 0;
}
