// `ararat lai`, `ararat export`, `ararat preview` run as programs: exit statuses, the JSON keys,
// the one-line message of a bad scene, the files they write.
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "ararat/image/image_io.hpp"
#include "ararat/tools/scene_vtk.hpp"
#include "catch.hpp"
#include "test_reader_util.hpp"

using reader_test::TempDir;

namespace {
const std::string kArarat = std::string(ARARAT_BINARY_DIR) + "/bin/ararat";

/// Runs `[env] ararat ARGS` with stdout and stderr captured; returns the exit status.
int run(const std::string& args, const TempDir& dir, std::string& out, std::string& err, const std::string& env = "") {
    const std::string o = dir / "stdout.txt", e = dir / "stderr.txt";
    const int rc = std::system((env + " '" + kArarat + "' " + args + " >'" + o + "' 2>'" + e + "'").c_str());
    auto slurp = [](const std::string& p) {
        std::ifstream in(p);
        std::ostringstream s;
        s << in.rdbuf();
        return s.str();
    };
    out = slurp(o);
    err = slurp(e);
    return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

/// A small cloned canopy over a soil quad: 4 instances of a plant of 3 discs (r = 0.5) and a
/// facet (area 0.5), on 16 m2 of ground.
std::string write_scene(const TempDir& dir) {
    dir.write("m.matlib", "srm leaf rho=0.45 tau=0.4\nsrm soil 0.15\nground soil\n");
    return dir.write("s.obj",
                     "mtllib m.matlib\nusemtl soil\nv 0 0 0\nv 4 0 0\nv 4 4 0\nv 0 4 0\nf 1 2 3 4\n"
                     "!{\n#define\ng plant\nusemtl leaf\n"
                     "v 0 0 1\nv 0 0 1\ndisc -2 -1 0.5\nv 0 0 1.5\nv 1 0 1\ndisc -2 -1 0.5\nv 0 0 2\nv 0 1 1\ndisc -2 -1 0.5\n"
                     "v 0 0 0.5\nv 1 0 0.5\nv 0 1 0.5\nf -3 -2 -1\n!}\n"
                     "clone 1 1 0 plant\nclone 3 1 0 plant\nclone 1 3 0 Rz 90 plant\nclone 3 3 0 plant\n");
}
}  // namespace

TEST_CASE("ararat lai: status 0, the JSON keys and values, and a bad scene gives one line and status 1", "[vtk][cli]") {
    TempDir dir;
    const std::string obj = write_scene(dir);
    std::string out, err;
    REQUIRE(run("lai '" + obj + "' --json --bins 9 --layers 5", dir, out, err) == 0);
    const auto j = nlohmann::json::parse(out);
    for (const char* k : {"scene", "ground", "lai", "leaf_area", "materials", "instances", "leaves", "ground_primitives",
                          "profile", "leaf_angles", "notes", "warnings"})
        CHECK(j.contains(k));
    const double pi = std::acos(-1.0), leaf = 4 * (3 * pi * 0.25 + 0.5);
    CHECK(j["ground"]["area"].get<double>() == 16.0);
    CHECK(j["ground"]["from"] == "footprint");
    CHECK(j["lai"].get<double>() == Approx(leaf / 16).epsilon(1e-12));
    CHECK(j["instances"] == 4);
    CHECK(j["leaves"] == 16);
    CHECK(j["profile"]["lad"].size() == 5);
    CHECK(j["leaf_angles"]["fraction"].size() == 9);
    CHECK(j["leaf_angles"]["bin_width_deg"].get<double>() == 10.0);
    double integral = 0;
    for (const auto& v : j["profile"]["lad"]) integral += v.get<double>() * j["profile"]["dz"].get<double>();
    CHECK(integral == Approx(leaf / 16).epsilon(1e-12));
    bool soil_ground = false;
    for (const auto& m : j["materials"])
        if (m["name"] == "soil") soil_ground = m["ground"].get<bool>();
    CHECK(soil_ground);
    // --tile changes the ground area only
    REQUIRE(run("lai '" + obj + "' --json --tile 0 0 8 8", dir, out, err) == 0);
    CHECK(nlohmann::json::parse(out)["lai"].get<double>() == Approx(leaf / 64).epsilon(1e-12));
    // the text form
    REQUIRE(run("lai '" + obj + "'", dir, out, err) == 0);
    CHECK(out.find("LAI          ") != std::string::npos);
    CHECK(out.find("ground (left out)") != std::string::npos);
    // a bad scene: one line "ararat: file:line: message", status 1
    const std::string bad = dir.write("bad.obj", "v 0 0 0\nv 0 0 1\ndisc 1 2 -0.5\n");
    REQUIRE(run("lai '" + bad + "'", dir, out, err) == 1);
    CHECK(err.rfind("ararat: " + bad + ":3: ", 0) == 0);
    CHECK(std::count(err.begin(), err.end(), '\n') == 1);
    CHECK(out.empty());
    // an unknown --leaf material: status 1 naming it; a usage error: status 2
    REQUIRE(run("lai '" + obj + "' --leaf lef", dir, out, err) == 1);
    CHECK(err.find("no material called 'lef'") != std::string::npos);
    CHECK(run("lai '" + obj + "' --bins 0", dir, out, err) == 2);
    CHECK(run("lai", dir, out, err) == 2);
}

TEST_CASE("ararat export: .vtp and .vtm that VTK reads back, and errors", "[vtk][cli]") {
    TempDir dir;
    const std::string obj = write_scene(dir);
    std::string out, err;
    const std::string vtp = dir / "s.vtp";
    REQUIRE(run("export '" + obj + "' '" + vtp + "' --segments 12", dir, out, err) == 0);
    // soil: 4 points, 2 cells; each of 4 plants: 3 discs of 12 points + a facet of 3
    CHECK(out.find("wrote " + vtp + ": 160 points, 18 cells (4 clone instances expanded)") == 0);
    const auto b = ararat::tools::read_vtk_summary(vtp).at(0);
    CHECK(b.points == 160);
    CHECK(b.cells == 18);
    CHECK(b.material_names.size() == 4);  // WHITE, TRANSPARENT, leaf, soil
    CHECK(std::count(b.material.begin(), b.material.end(), 2) == 16);
    const std::string vtm = dir / "s.vtm";
    REQUIRE(run("export '" + obj + "' '" + vtm + "' --instances keep", dir, out, err) == 0);
    CHECK(out.find("in 3 blocks (world, instances: 4 of 1 prototype; 4 clone instances in all), 3 block files") !=
          std::string::npos);
    const auto blocks = ararat::tools::read_vtk_summary(vtm);
    REQUIRE(blocks.size() == 3);
    CHECK(blocks[2].name == "prototype plant");
    CHECK(blocks[2].cells == 4);
    // errors: a bad scene (one line, status 1), the wrong extension (status 1), a bad option (2)
    const std::string bad = dir.write("bad.obj", "v 0 0 0\nf 1 1 1\n");
    REQUIRE(run("export '" + bad + "' '" + vtp + "'", dir, out, err) == 1);
    CHECK(err.rfind("ararat: " + bad + ":2: ", 0) == 0);
    CHECK(std::count(err.begin(), err.end(), '\n') == 1);
    REQUIRE(run("export '" + obj + "' '" + (dir / "s.vtk") + "'", dir, out, err) == 1);
    CHECK(err.find("must end in .vtp") != std::string::npos);
    CHECK(run("export '" + obj + "' '" + vtp + "' --instances copy", dir, out, err) == 2);
    // the earlier file is still whole
    CHECK(ararat::tools::read_vtk_summary(vtp).at(0).cells == 18);
}

TEST_CASE("ararat preview: a PNG of the requested size with non-background pixels (xvfb-run without a display)",
          "[vtk][cli]") {
    TempDir dir;
    const std::string obj = write_scene(dir);
    std::string out, err;
    const std::string png = dir / "p.png";
    // no DISPLAY: the command runs itself under xvfb-run. Under AddressSanitizer its leak check is
    // off for this process only: Mesa's GL driver, dlopen'ed by VTK and unloaded at exit, leaves
    // 240 bytes that LeakSanitizer reports from an "<unknown module>" (no suppression can name it)
    const int rc = run("preview '" + obj + "' '" + png + "' --size 300 200 --view top", dir, out, err,
                       "env -u DISPLAY ASAN_OPTIONS=detect_leaks=0:abort_on_error=1");
    if (rc == 1 && err.find("no xvfb-run") != std::string::npos) {
        WARN("no offscreen rendering here: " << err);
        return;
    }
    INFO("stderr: " << err);
    REQUIRE(rc == 0);
    CHECK(out.find("wrote " + png + ": 300 x 200 pixels") == 0);
    CHECK(out.find("  leaf            #") != std::string::npos);
    const auto img = ararat::image::read_image(png);
    CHECK(img.width == 300);
    CHECK(img.height == 200);
    REQUIRE(img.channels.size() >= 3);
    // the background is (0.97, 0.97, 0.99); from the top the soil fills the frame's middle and
    // the leaves are green
    std::size_t other = 0, green = 0;
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x) {
            const float r = img.at(x, y, 0), g = img.at(x, y, 1), bl = img.at(x, y, 2);
            if (std::abs(r - 0.97f) > 0.02f || std::abs(bl - 0.99f) > 0.02f) ++other;
            if (g > r + 0.15f && g > bl + 0.15f) ++green;
        }
    CHECK(other > 300 * 200 / 4);
    CHECK(green > 300 * 200 / 50);
    // a bad scene: one line, status 1, no file
    const std::string bad = dir.write("bad.obj", "v 0 0 0\nf 1 1 1\n");
    REQUIRE(run("preview '" + bad + "' '" + (dir / "q.png") + "'", dir, out, err, "env -u DISPLAY") == 1);
    CHECK(err.rfind("ararat: " + bad + ":2: ", 0) == 0);
    CHECK(!std::filesystem::exists(dir / "q.png"));
    // a display that cannot be opened: a clear error, status 1
    REQUIRE(run("preview '" + obj + "' '" + (dir / "q.png") + "'", dir, out, err, "DISPLAY=:987") == 1);
    CHECK(err == "ararat: preview: cannot open the X display ':987'\n");
}
