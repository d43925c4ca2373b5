// Replays the fuzzers' findings (tests/fuzz/regressions/<target>/) and seed corpora: each input
// must parse or throw ararat::Error -- never crash, hang or throw anything else.
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "ararat/core/error.hpp"
#include "ararat/io/scene_reader.hpp"
#include "ararat/io/scene_stats.hpp"
#include "catch.hpp"
#include "test_reader_util.hpp"

namespace fs = std::filesystem;
using namespace ararat::io;

namespace {
std::vector<fs::path> inputs(const std::string& target) {
    std::vector<fs::path> v;
    for (const char* kind : {"regressions", "corpus"}) {
        const fs::path dir = fs::path(ARARAT_SOURCE_DIR) / "tests/fuzz" / kind / target;
        if (!fs::is_directory(dir)) continue;
        for (const auto& e : fs::directory_iterator(dir))
            if (e.is_regular_file()) v.push_back(e.path());
    }
    return v;
}
std::string slurp(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}
/// Runs in an empty current directory, as the fuzzers do, and restores it.
struct InEmptyDir {
    reader_test::TempDir dir;
    fs::path old = fs::current_path();
    InEmptyDir() { fs::current_path(dir.path); }
    ~InEmptyDir() { fs::current_path(old); }
};
}  // namespace

TEST_CASE("fuzz regressions: fuzz_scene inputs parse or throw ararat::Error", "[reader][fuzz]") {
    const auto files = inputs("fuzz_scene");
    REQUIRE(files.size() >= 4);  // at least the seed corpus
    InEmptyDir cwd;
    for (const auto& f : files) {
        const std::string text = slurp(f);
        for (bool require : {false, true}) {
            INFO(f.string() << " require_materials=" << require);
            ReadOptions o;
            o.require_materials = require;
            try {
                const SceneDescription d = parse_scene_text(text, "fuzz.obj", o);
                (void)compute_scene_stats(d, 2000);
                SUCCEED();
            } catch (const ararat::Error& e) {
                CHECK(std::string(e.what()).rfind("fuzz.obj:", 0) == 0);
            }
        }
    }
}

TEST_CASE("fuzz regressions: fuzz_matlib inputs parse or throw ararat::Error", "[reader][fuzz]") {
    const auto files = inputs("fuzz_matlib");
    REQUIRE(files.size() >= 3);
    InEmptyDir cwd;
    for (const auto& f : files) {
        INFO(f.string());
        const std::string text = slurp(f);
        SceneDescription d;
        try {
            parse_material_library_text(
                text, text.find("newmtl") != std::string::npos ? "fuzz.mtl" : "fuzz.matlib", d);
            d.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
            for (std::uint32_t k = 0; k < d.materials.size(); ++k)
                d.triangles.push_back({{0, 1, 2}, {k, 0}});
            check_surface_materials(d);
            SUCCEED();
        } catch (const ararat::Error&) {
            SUCCEED();
        }
    }
}
