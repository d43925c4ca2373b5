// `ararat dem-check` (tools/dem_check.hpp, libararat/src/cgal/dem_check.cpp): the height-field
// primitive against CGAL's exact triangulation of the same grid. Flat, tilted, rough, holed,
// non-square and UTM-sized (re-centred) DEMs pass: no leak, no false, wrong or double hit, the
// areas agree within the a-priori bound. Negative controls prove the checker can fail: a
// shifted field, a single height one float ulp off, extra holes, another vertical scale, and
// plain Delaunay's own diagonals. The command line: exit status, report keys, bad input.
#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "ararat/core/error.hpp"
#include "ararat/core/rng.hpp"
#include "ararat/tools/dem_check.hpp"
#include "catch.hpp"
#include "test_reader_util.hpp"

#if ARARAT_HAVE_HEAVY  // the CGAL adapter exists only in builds with the heavy dependencies

using namespace ararat;
using tools::DemCheckReport;
using tools::DemGrid;

namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

/// nx x ny samples of spacing (dx, dy) centred on (0, 0), heights from f(i, j).
template <class F>
DemGrid grid(std::size_t nx, std::size_t ny, double dx, double dy, F f) {
    DemGrid g;
    g.nx = nx;
    g.ny = ny;
    g.dx = dx;
    g.dy = dy;
    g.x0 = -0.5 * double(nx) * dx;
    g.y0 = -0.5 * double(ny) * dy;
    g.heights.resize(nx * ny);
    for (std::size_t j = 0; j < ny; ++j)
        for (std::size_t i = 0; i < nx; ++i) g.heights[j * nx + i] = float(f(i, j));
    return g;
}

/// A rough surface: smooth relief plus white noise of amplitude `noise`.
DemGrid rough(std::size_t n, double noise, std::uint64_t seed) {
    RngStream g(seed, 7, 0, 0);
    return grid(n, n, 1.0, -1.0, [&](std::size_t i, std::size_t j) {
        return 3.0 * std::sin(0.31 * double(i)) * std::cos(0.17 * double(j)) + noise * (2 * g.next_double() - 1);
    });
}

/// Holes: each sample nodata with probability p, plus a block.
DemGrid with_holes(DemGrid g, double p, std::uint64_t seed) {
    RngStream r(seed, 8, 0, 0);
    for (float& h : g.heights)
        if (r.next_double() < p) h = kNaN;
    for (std::size_t j = g.ny / 3; j < g.ny / 3 + 8; ++j)
        for (std::size_t i = g.nx / 2; i < g.nx / 2 + 11; ++i) g.heights[j * g.nx + i] = kNaN;
    return g;
}

tools::DemCheckOptions opts(std::size_t rays, std::uint64_t seed = 1) {
    tools::DemCheckOptions o;
    o.rays = rays;
    o.seed = seed;
    return o;
}

/// Everything a passing check promises.
void require_pass(const DemCheckReport& r, const std::string& what) {
    INFO(what << "\n" << tools::format_dem_check(r, what));
    CHECK(r.passed);
    CHECK(r.failure.empty());
    CHECK(r.triangulation_mismatches == 0);
    CHECK(r.cgal_surface_faces == 2 * (r.cells - r.hole_cells));
    CHECK(std::abs(r.area_rel_error) <= r.area_tolerance);
    CHECK(r.area_tolerance < 1e-12);  // the a-priori bound of a 64 x 64 grid: ~2e-14
    CHECK(r.total.misses == 0);
    CHECK(r.total.false_hits == 0);
    CHECK(r.total.wrong_hits == 0);
    CHECK(r.total.double_hits == 0);
    // every ray is counted once, in its class; each class got its share
    CHECK(r.total.rays == r.rays + r.relaunched);
    CHECK(r.relaunched == r.classes[std::size_t(tools::RayClass::relaunch)].rays);
    for (std::size_t c = 0; c + 1 < tools::kRayClassCount; ++c) CHECK(r.classes[c].rays >= r.rays / 8);
    // the rays exercise the surface: most hit, the vertex classes pass exactly through vertices
    CHECK(r.total.hits_agree > r.rays / 2);
    CHECK(r.exact_vertex_rays > r.rays / 7);
    CHECK(r.total.max_tol_fraction <= 1.0);
}

}  // namespace

TEST_CASE("dem-check: flat, tilted, rough, holed, non-square DEMs agree with CGAL", "[cgal]") {
    REQUIRE(tools::cgal_available());
    SECTION("flat") {
        const DemGrid g = grid(64, 64, 1.0, -1.0, [](std::size_t, std::size_t) { return 3.25; });
        const DemCheckReport r = tools::check_dem(g, opts(7000));
        require_pass(r, "flat");
        CHECK(r.our_area == Approx(63.0 * 63.0).epsilon(1e-14));
        // horizontal grazing rays at the plane's height lie in it: CGAL's answer is a segment
        CHECK(r.classes[std::size_t(tools::RayClass::grazing)].in_plane > 0);
        CHECK(r.exact_diagonal_rays > 0);  // half-integer coordinates: the diagonals are exact
        CHECK(r.total.max_height_error < 1e-6);
    }
    SECTION("tilted plane") {
        const DemGrid g = grid(64, 64, 1.0, -1.0, [](std::size_t i, std::size_t j) {
            return 0.25 * double(i) - 0.5 * double(j) + 5.0;
        });
        const DemCheckReport r = tools::check_dem(g, opts(7000));
        require_pass(r, "tilted");
        // every triangle has the plane's slope (binary fractions: the heights are exact floats)
        CHECK(r.cgal_area == Approx(63.0 * 63.0 * std::sqrt(1 + 0.0625 + 0.25)).epsilon(1e-13));
    }
    SECTION("rough 64 x 64") {
        const DemCheckReport r = tools::check_dem(rough(64, 2.0, 3), opts(7000));
        require_pass(r, "rough");
        CHECK(r.total.max_height_error < 1e-3);
    }
    SECTION("rough with nodata holes") {
        const DemCheckReport r = tools::check_dem(with_holes(rough(64, 1.5, 4), 0.03, 5), opts(7000));
        require_pass(r, "holes");
        CHECK(r.hole_cells > 300);
        // rays into the holes go through (misses agree), some touch the holes' rims
        CHECK(r.classes[std::size_t(tools::RayClass::nadir)].cgal_hits <
              r.classes[std::size_t(tools::RayClass::nadir)].rays * 9 / 10);
    }
    SECTION("non-square cells, flipped axes") {
        DemGrid g = rough(48, 1.0, 6);
        g.dx = -0.5;
        g.dy = 0.75;
        g.x0 = -0.5 * double(g.nx) * g.dx;
        g.y0 = -0.5 * double(g.ny) * g.dy;
        require_pass(tools::check_dem(g, opts(5000)), "non-square");
    }
}

TEST_CASE("dem-check: a UTM-sized raster, re-centred in double, agrees with CGAL", "[cgal]") {
    // 25 m pixels with the corner at (500000, 4600000): re-centred on the raster's centre as
    // `ararat dem-check` does, the sample coordinates are exact multiples of 12.5 m
    const double x0 = 500000.0, y0 = 4600000.0 + 48 * 25.0, dx = 25.0, dy = -25.0;
    DemGrid g = rough(48, 20.0, 9);
    for (float& h : g.heights) h = 1200.0f + 30.0f * h;
    const double cx = x0 + 0.5 * 48 * dx, cy = y0 + 0.5 * 48 * dy;
    g.x0 = x0 - cx;
    g.y0 = y0 - cy;
    g.dx = dx;
    g.dy = dy;
    const DemCheckReport r = tools::check_dem(g, opts(5000));
    require_pass(r, "UTM");
    CHECK(r.exact_diagonal_rays > 0);
}

TEST_CASE("dem-check: the checker fails on a field that differs from the reference", "[cgal]") {
    const DemGrid ref = rough(64, 2.0, 3);
    SECTION("shifted by 0.3 cells") {
        DemGrid t = ref;
        t.x0 += 0.3;
        const DemCheckReport r = tools::check_dem(ref, t, opts(3500));
        CHECK_FALSE(r.passed);
        CHECK(r.total.wrong_hits > 100);
        CHECK(r.total.max_height_error > 0.1);
        CHECK(!r.examples.empty());
    }
    SECTION("one height one float ulp off: the area sees it") {
        DemGrid t = ref;
        float& h = t.heights[30 * 64 + 30];
        h = std::nextafter(h, 100.0f);
        const DemCheckReport r = tools::check_dem(ref, t, opts(0));
        CHECK_FALSE(r.passed);
        CHECK(std::abs(r.area_rel_error) > r.area_tolerance);
        CHECK(r.failure.find("area") != std::string::npos);
    }
    SECTION("holes that the reference does not have: leaks") {
        DemGrid t = ref;
        for (std::size_t j = 20; j < 34; ++j)
            for (std::size_t i = 10; i < 30; ++i) t.heights[j * 64 + i] = kNaN;
        const DemCheckReport r = tools::check_dem(ref, t, opts(3500));
        CHECK_FALSE(r.passed);
        CHECK(r.total.misses > 20);
        CHECK(r.failure.find("area") != std::string::npos);  // the first criterion that fails
    }
    SECTION("another vertical scale") {
        DemGrid t = ref;
        t.vertical_scale = 1.0001;
        const DemCheckReport r = tools::check_dem(ref, t, opts(3500));
        CHECK_FALSE(r.passed);
        CHECK(r.total.wrong_hits + r.total.misses + r.total.false_hits > 0);
    }
    SECTION("plain Delaunay picks its own diagonals") {
        // The four corners of a cell are co-circular; CGAL's Delaunay decides by a symbolic
        // perturbation, which splits every cell of a north-up grid (dx > 0 > dy) along a-c like
        // ours, and every cell along b-d when x and y grow together.
        tools::DemCheckOptions o = opts(3500);
        o.constrain_diagonals = false;
        const DemCheckReport north_up = tools::check_dem(ref, o);
        CHECK(north_up.triangulation_mismatches == 0);
        CHECK(north_up.passed);
        DemGrid south_up = ref;
        south_up.dy = 1.0;
        south_up.y0 = -32.0;
        const DemCheckReport r = tools::check_dem(south_up, o);
        CHECK_FALSE(r.passed);
        CHECK(r.triangulation_mismatches == r.cells);
        CHECK(r.total.wrong_hits > 100);  // the rays see the other diagonals too
        CHECK(r.failure.find("diagonal") != std::string::npos);
        o.constrain_diagonals = true;
        CHECK(tools::check_dem(south_up, o).passed);
    }
}

TEST_CASE("dem-check: bad grids are refused with HeightField's message", "[cgal]") {
    DemGrid g = grid(4, 4, 1.0, -1.0, [](std::size_t, std::size_t) { return kNaN; });
    try {
        tools::check_dem(g);
        FAIL("no error");
    } catch (const GeometryError& e) {
        CHECK(std::string(e.what()).find("nodata") != std::string::npos);
    }
}

// ---- the command line ----------------------------------------------------------------------

namespace {
const std::string kArarat = std::string(ARARAT_BINARY_DIR) + "/bin/ararat";

int run(const std::string& args, const reader_test::TempDir& dir, std::string& out, std::string& err) {
    const std::string o = dir / "stdout.txt", e = dir / "stderr.txt";
    const int rc = std::system(("'" + kArarat + "' " + args + " >'" + o + "' 2>'" + e + "'").c_str());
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

TEST_CASE("ararat dem-check: exit status, report keys, bad input", "[cgal][cli]") {
    reader_test::TempDir dir;
    std::string out, err;
    // the 200 x 200 HIPL raster of tests/data (a radiance image read as heights: spiky)
    const std::string hips = std::string(ARARAT_SOURCE_DIR) + "/tests/data/hipl/out.hips";
    REQUIRE(run("dem-check --json --rays 2100 '" + hips + "'", dir, out, err) == 0);
    CHECK(err.empty());
    const auto j = nlohmann::json::parse(out);
    for (const char* key : {"our_area", "cgal_area", "area_rel_error", "area_tolerance", "misses", "false_hits",
                            "wrong_hits", "double_hits", "max_height_error", "max_t_rel_error", "rays", "relaunched",
                            "classes", "passed", "failure", "samples", "triangulation_mismatches"})
        CHECK(j.contains(key));
    CHECK(j["rays"] == 2100);
    CHECK(j["samples"][0] == 200);
    CHECK(j["misses"] == 0);
    CHECK(j["double_hits"] == 0);
    CHECK(j["passed"] == true);
    CHECK(j["classes"]["grazing"]["rays"] == 300);
    CHECK(j["classes"]["relaunch"]["rays"] == j["relaunched"]);
    CHECK(j["origin"][0].get<double>() == 100.0);  // re-centred on the raster's centre
    // the text report
    REQUIRE(run("dem-check --rays 700 --seed 3 '" + hips + "'", dir, out, err) == 0);
    CHECK(out.find("result        PASS") != std::string::npos);
    CHECK(out.find("relaunch") != std::string::npos);
    // a UTM-sized ESRI ASCII grid with nodata, vertically exaggerated
    std::string asc = "ncols 12\nnrows 9\nxllcorner 500000.0\nyllcorner 4600000.0\ncellsize 25.0\nNODATA_value -9999\n";
    RngStream g(11, 0, 0, 0);
    for (int r = 0; r < 9; ++r) {
        for (int c = 0; c < 12; ++c)
            asc += (r == 4 && c == 5 ? std::string("-9999") : std::to_string(1500.0 + 40.0 * g.next_double())) + " ";
        asc += "\n";
    }
    const std::string grid_path = dir.write("g.asc", asc);
    REQUIRE(run("dem-check --json --rays 1400 -v 2.5 '" + grid_path + "'", dir, out, err) == 0);
    const auto k = nlohmann::json::parse(out);
    CHECK(k["hole_cells"] == 4);
    CHECK(k["vertical_scale"] == 2.5);
    CHECK(k["origin"][0].get<double>() == 500150.0);
    CHECK(k["origin"][1].get<double>() == 4600112.5);
    // a failing check: status 1, the report, and one line saying why. A south-up raster (a VRT
    // with a positive y spacing) without the diagonal constraints: CGAL's Delaunay splits its
    // cells along the other diagonal.
    dir.write("s.vrt", "<VRTDataset rasterXSize=\"12\" rasterYSize=\"9\">\n"
                       "  <GeoTransform>1000, 2, 0, 5000, 0, 2</GeoTransform>\n"
                       "  <VRTRasterBand dataType=\"Float32\" band=\"1\">\n    <NoDataValue>-9999</NoDataValue>\n"
                       "    <SimpleSource>\n"
                       "      <SourceFilename relativeToVRT=\"1\">g.asc</SourceFilename>\n"
                       "      <SourceBand>1</SourceBand>\n    </SimpleSource>\n  </VRTRasterBand>\n</VRTDataset>\n");
    const std::string vrt = dir / "s.vrt";
    REQUIRE(run("dem-check --rays 700 '" + vrt + "'", dir, out, err) == 0);
    REQUIRE(run("dem-check --unconstrained --rays 700 '" + vrt + "'", dir, out, err) == 1);
    CHECK(out.find("result        FAIL") != std::string::npos);
    CHECK(err.rfind("ararat: dem-check: " + vrt + ": ", 0) == 0);
    CHECK(err.find("diagonal") != std::string::npos);
    CHECK(std::count(err.begin(), err.end(), '\n') == 1);
    // an unreadable raster: status 1, one line naming it
    const std::string bad = dir.write("bad.asc", "this is not a raster\n");
    REQUIRE(run("dem-check '" + bad + "'", dir, out, err) == 1);
    CHECK(err.rfind("ararat: " + bad + ": ", 0) == 0);
    CHECK(std::count(err.begin(), err.end(), '\n') == 1);
    // usage errors: status 2
    CHECK(run("dem-check", dir, out, err) == 2);
    CHECK(run("dem-check --rays -5 '" + hips + "'", dir, out, err) == 2);
    CHECK(run("dem-check -v 0 '" + hips + "'", dir, out, err) == 2);
}

#endif
