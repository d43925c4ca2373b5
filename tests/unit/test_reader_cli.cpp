// `ararat info`: exit status and the one-line message on a bad file; JSON on a good one.
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <utility>

#include "catch.hpp"
#include "test_reader_util.hpp"

using reader_test::TempDir;

namespace {
const std::string kArarat = std::string(ARARAT_BINARY_DIR) + "/bin/ararat";

/// Runs `ararat ARGS` with stdout and stderr captured; returns the exit status.
int run(const std::string& args, const TempDir& dir, std::string& out, std::string& err) {
    const std::string o = dir / "stdout.txt", e = dir / "stderr.txt";
    const int rc =
        std::system(("'" + kArarat + "' " + args + " >'" + o + "' 2>'" + e + "'").c_str());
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
}  // namespace

TEST_CASE("ararat info: a bad file gives status 1 and one line 'ararat: file:line: message'",
          "[reader][cli]") {
    TempDir dir;
    const std::string bad = dir.write("bad.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n");
    std::string out, err;
    REQUIRE(run("info '" + bad + "'", dir, out, err) == 1);
    CHECK(err == "ararat: " + bad + ":4: face: vertex index 7 out of range (3 vertices so far)\n");
    CHECK(out.empty());
    // a missing file: also status 1, one line
    REQUIRE(run("info '" + (dir / "missing.obj") + "'", dir, out, err) == 1);
    CHECK(err.rfind("ararat: " + (dir / "missing.obj") + ": ", 0) == 0);
    CHECK(std::count(err.begin(), err.end(), '\n') == 1);
    // usage error: status 2
    CHECK(run("info", dir, out, err) == 2);
}

TEST_CASE("ararat info --json --materials: counts and areas", "[reader][cli]") {
    TempDir dir;
    const std::string lib = dir.write("m.matlib", "srm leaf 0.4\n");
    const std::string obj =
        dir.write("s.obj",
                  "v 0 0 0\nv 2 0 0\nv 0 2 0\n!{\n#define\ng p\nusemtl leaf\nf 1 2 3\n!}\n"
                  "clone 0 0 0 p\nclone 5 0 0 Rz 45 p\nclone 0 5 0 p\n");
    std::string out, err;
    REQUIRE(run("info --json --materials '" + lib + "' '" + obj + "'", dir, out, err) == 0);
    const auto j = nlohmann::json::parse(out);
    CHECK(j["stored"]["triangles"] == 1);
    CHECK(j["rendered"]["triangles"] == 3);
    CHECK(j["clones"] == 3);
    REQUIRE(j["materials"].size() == 1);
    CHECK(j["materials"][0]["name"] == "leaf");
    CHECK(j["materials"][0]["area"].get<double>() == Approx(3 * 2.0));
    CHECK(j["bounds"]["max"][1].get<double>() == Approx(7.0));
}

TEST_CASE("ararat info: a DEM's bounds and area are those of its raster's surface", "[reader][cli]") {
#if ARARAT_HAVE_HEAVY
    TempDir dir;
    const std::string lib = dir.write("m.matlib", "srm soil 0.2\n");
    const std::string obj = dir.write("s.obj", "usemtl soil\ndem -filename g.asc\n");
    // 9 x 5 pixels of 10 m from (1000, 2000): the pixel centres span 80 x 40 m
    auto grid = [&](double a, double b) {
        std::ostringstream o;
        o << "ncols 9\nnrows 5\nxllcorner 1000\nyllcorner 2000\ncellsize 10\nNODATA_value -9999\n";
        for (int r = 0; r < 5; ++r)
            for (int i = 0; i < 9; ++i)
                o << 50 + a * (5 + 10 * i) + b * (5 + 10 * (4 - r)) << (i == 8 ? "\n" : " ");
        dir.write("g.asc", o.str());
    };
    for (const auto& [a, b] : {std::pair{0.0, 0.0}, std::pair{0.5, -0.25}}) {
        INFO("z = 50 + " << a << " (x - 1000) + " << b << " (y - 2000)");
        grid(a, b);
        std::string out, err;
        REQUIRE(run("info --json --materials '" + lib + "' '" + obj + "'", dir, out, err) == 0);
        const auto j = nlohmann::json::parse(out);
        const double area = 80.0 * 40.0 * std::sqrt(1 + a * a + b * b);
        CHECK(j["materials"][0]["area"].get<double>() == Approx(area).epsilon(1e-12));
        CHECK(j["total_area"].get<double>() == Approx(area).epsilon(1e-12));
        CHECK(j["bounds"]["min"][0].get<double>() == 1005.0);
        CHECK(j["bounds"]["max"][0].get<double>() == 1085.0);
        CHECK(j["bounds"]["min"][1].get<double>() == 2005.0);
        CHECK(j["bounds"]["max"][1].get<double>() == 2045.0);
        CHECK(j["bounds"]["min"][2].get<double>() == Approx(50 + std::min(0.0, a) * 80 + std::min(0.0, b) * 40 + 5 * (a + b)));
        CHECK(j["bounds"]["max"][2].get<double>() == Approx(50 + std::max(0.0, a) * 80 + std::max(0.0, b) * 40 + 5 * (a + b)));
        CHECK(j["notes"].empty());
    }
#endif
}

TEST_CASE("ararat info: a dem object's raster, its geotransform, CRS and pixel convention", "[reader][cli]") {
#if ARARAT_HAVE_HEAVY
    TempDir dir;
    dir.write("g.asc", "ncols 4\nnrows 3\nxllcenter 500012.5\nyllcenter 4600012.5\ncellsize 25.0\n"
                       "NODATA_value -9999\n1 2 3 4\n5 -9999 7 8\n9 10 11 12\n");
    const std::string lib = dir.write("m.matlib", "srm soil 0.2\n");
    const std::string obj = dir.write("s.obj", "usemtl soil\ndem -filename g.asc\n");
    std::string out, err;
    REQUIRE(run("info --json --materials '" + lib + "' '" + obj + "'", dir, out, err) == 0);
    const auto j = nlohmann::json::parse(out);
    REQUIRE(j["dem_rasters"].size() == 1);
    const auto& r = j["dem_rasters"][0];
    CHECK(r["driver"] == "AAIGrid");
    CHECK(r["cols"] == 4);
    CHECK(r["rows"] == 3);
    // centre-registered grid: GDAL's corner-based transform, not shifted a second time
    CHECK(r["geotransform"][0].get<double>() == 500000.0);
    CHECK(r["geotransform"][3].get<double>() == 4600075.0);
    CHECK(r["geotransform"][5].get<double>() == -25.0);
    CHECK(r["nodata_cells"] == 1);
    CHECK(r["area_or_point"] == "Point");  // GDAL marks a centre-registered grid pixel-is-point
    REQUIRE(run("info --materials '" + lib + "' '" + obj + "'", dir, out, err) == 0);
    CHECK(out.find("AAIGrid, 4 x 3 pixels of 25 x 25") != std::string::npos);
    // an unreadable raster: status 1, one line naming it
    dir.write("g.asc", "this is not a raster\n");
    REQUIRE(run("info --materials '" + lib + "' '" + obj + "'", dir, out, err) == 1);
    CHECK(err.find("g.asc") != std::string::npos);
    CHECK(std::count(err.begin(), err.end(), '\n') == 1);
#endif
}
