// scripts/make_valley_dem (Python standard library only) read through GDAL: its geotransform is
// the requested origin and pixel exactly, its CRS is UTM zone 31N, its pixels are areas, every
// height is the script's formula evaluated here independently (to 1 mm; float32 resolution at
// these heights is 0.06-0.12 mm; on the development machine they agree bit for bit), the
// nodata lake is where the formula puts it, the GeoTIFF tags are the documented ones, and the
// bundled data/examples/valley/valley.tif is a fresh run byte for byte. The script runs with
// python3 from PATH.
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <numbers>
#include <string>
#include <vector>

#include "ararat/core/error.hpp"
#include "ararat/io/dem_source.hpp"
#include "catch.hpp"
#include "test_reader_util.hpp"
#include "test_tiff_util.hpp"

#if ARARAT_HAVE_HEAVY  // the GDAL adapter exists only in builds with the heavy dependencies

using namespace ararat;
using reader_test::TempDir;
namespace fs = std::filesystem;

namespace {

const std::string kScript = std::string(ARARAT_SOURCE_DIR) + "/scripts/make_valley_dem";
const std::string kExample = std::string(ARARAT_SOURCE_DIR) + "/data/examples/valley/valley.tif";

/// 'p', for the shell.
std::string q(const std::string& p) {
    std::string s(1, '\'');
    s += p;
    s += '\'';
    return s;
}

/// Runs the script with `args` (already quoted); returns its exit status, output in `log`.
int run_script(const TempDir& t, const std::string& args, std::string& log) {
    const std::string log_path = t / "script.log";
    std::string cmd = "python3 ";
    cmd += q(kScript);
    cmd += ' ';
    cmd += args;
    cmd += " >";
    cmd += q(log_path);
    cmd += " 2>&1";
    const int rc = std::system(cmd.c_str());
    log = fs::exists(log_path) ? tiff_test::read_bytes(log_path) : "";
    fs::remove(log_path);
    return rc == -1 ? -1 : WIFEXITED(rc) ? WEXITSTATUS(rc) : 128;
}

struct Params {
    int size = 129;
    double pixel = 25, x0 = 500000, y0 = 4600000, depth = 300, base = 1000, slope = 0.02, shape = 1.5,
           roughness = 1;
    std::uint64_t seed = 1;
    bool hole = false;
};

// The formula of scripts/make_valley_dem (its --help), written again from the description.
std::uint64_t splitmix64(std::uint64_t z) {
    z += 0x9E3779B97F4A7C15ull;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}
double lattice(std::uint64_t k, std::int64_t i, std::int64_t j) {
    const std::uint64_t h = splitmix64(k ^ (std::uint64_t(i) << 32) ^ std::uint64_t(j));
    return 2.0 * (double(h >> 11) * 0x1p-53) - 1.0;
}
double noise(std::uint64_t k, int c, int r) {
    const double gx = c / 8.0, gy = r / 8.0;
    const auto i = std::int64_t(std::floor(gx)), j = std::int64_t(std::floor(gy));
    const double fx = gx - double(i), fy = gy - double(j);
    const double wx = fx * fx * (3.0 - 2.0 * fx), wy = fy * fy * (3.0 - 2.0 * fy);
    auto lerp = [](double p, double q, double w) { return p + (q - p) * w; };
    return lerp(lerp(lattice(k, i, j), lattice(k, i + 1, j), wx),
                lerp(lattice(k, i, j + 1), lattice(k, i + 1, j + 1), wx), wy);
}
bool in_hole(const Params& p, int c, int r) {
    const int n = p.size, rh = std::max(2, n / 20);
    return (c - n / 2) * (c - n / 2) + (r - 3 * n / 5) * (r - 3 * n / 5) <= rh * rh;
}
float expected(const Params& p, int c, int r) {
    const int n = p.size;
    const double a = double(2 * c + 1 - n) / double(n);
    const double t = (r + 0.5) / double(n);
    const double river = p.base + p.slope * p.pixel * (double(n - r) - 0.5);
    const double phi = a < 0 ? 0.0 : 0.25;
    const double crest = p.depth * (1.0 + 0.2 * std::cos(2.0 * std::numbers::pi * (2.0 * t + phi)));
    const double d = std::fabs(a);
    double side;
    if (d <= 0.7) {
        side = crest * std::pow(d / 0.7, p.shape);
    } else {
        const double u = (d - 0.7) / (1.0 - 0.7);
        side = crest * (1.0 - 0.35 * u * u);
    }
    return float(river + side + p.roughness * noise(splitmix64(p.seed), c, r));
}

/// Reads `path` and checks it against the formula for `p`.
void check_valley(const std::string& path, const Params& p) {
    const io::DemRaster d = io::read_dem_raster(path);
    CHECK(d.driver == "GTiff");
    CHECK(d.georeferenced);
    REQUIRE(d.cols == p.size);
    REQUIRE(d.rows == p.size);
    // the geotransform is the script's origin and pixel, exactly
    CHECK(d.x0 == p.x0);
    CHECK(d.y0 == p.y0);
    CHECK(d.dx == p.pixel);
    CHECK(d.dy == -p.pixel);
    CHECK(d.area_or_point == "Area");
    INFO(d.crs_wkt);
    CHECK(d.crs_wkt.find("UTM zone 31N") != std::string::npos);
    CHECK(d.crs_wkt.find("AUTHORITY[\"EPSG\",\"32631\"]]") != std::string::npos);

    // a few named pixels: the corners, the thalweg (a = 0 at the middle column of an odd
    // size), a ridge crest and the outer flank
    const int n = p.size, mid = n / 2;
    for (auto [c, r] : {std::pair{0, 0}, {n - 1, 0}, {0, n - 1}, {n - 1, n - 1}, {mid, 0}, {mid, n - 1},
                        {mid, n / 3}, {int(0.85 * n), n / 4}, {n / 10, n / 2}}) {
        if (p.hole && in_hole(p, c, r)) continue;
        INFO("pixel (" << c << ", " << r << ")");
        CHECK(std::fabs(double(d.at(c, r)) - double(expected(p, c, r))) <= 1e-3);
    }
    // and every pixel, holes included
    double worst = 0;
    std::size_t holes = 0, wrong_holes = 0;
    for (int r = 0; r < n; ++r)
        for (int c = 0; c < n; ++c) {
            const bool hole = p.hole && in_hole(p, c, r);
            holes += hole;
            if (hole != std::isnan(d.at(c, r))) ++wrong_holes;
            if (!hole) worst = std::max(worst, std::fabs(double(d.at(c, r)) - double(expected(p, c, r))));
        }
    CHECK(wrong_holes == 0);
    CHECK(d.nodata_cells == holes);
    CHECK(worst <= 1e-3);

    // the GeoTIFF tags themselves, as documented
    const auto tags = tiff_test::read_tiff_tags(path);
    CHECK(tags.at(256).values.at(0) == n);
    CHECK(tags.at(258).values.at(0) == 32);
    CHECK(tags.at(259).values.at(0) == 1);    // uncompressed
    CHECK(tags.at(339).values.at(0) == 3);    // IEEE float
    CHECK(tags.at(284).values.at(0) == 1);    // one plane
    CHECK(tags.count(322) == 0);              // strips, not tiles
    CHECK(tags.at(33550).values == std::vector<double>{p.pixel, p.pixel, 0});
    CHECK(tags.at(33922).values == std::vector<double>{0, 0, 0, p.x0, p.y0, 0});
    CHECK(tags.at(34735).values == std::vector<double>{1, 1, 0, 4, 1024, 0, 1, 1, 1025, 0, 1, 1,
                                                       3072, 0, 1, 32631, 3076, 0, 1, 9001});
    if (p.hole)
        CHECK(tags.at(42113).text == "-9999");
    else
        CHECK(tags.count(42113) == 0);
}

}  // namespace

TEST_CASE("Valley DEM script: the defaults read through GDAL as documented", "[gdal]") {
    TempDir t;
    std::string log;
    REQUIRE(run_script(t, q(t / "v.tif"), log) == 0);
    INFO(log);
    CHECK(log.find("129 x 129 pixels of 25 m, EPSG:32631, corner (500000, 4600000)") != std::string::npos);
    check_valley(t / "v.tif", Params{});
    // the valley is one: the thalweg is the lowest line across, and it falls southwards
    const io::DemRaster d = io::read_dem_raster(t / "v.tif");
    CHECK(d.at(64, 0) > d.at(64, 128) + 50);
    CHECK(d.at(64, 64) + 100 < d.at(20, 64));
    CHECK(d.at(64, 64) + 100 < d.at(108, 64));
}

TEST_CASE("Valley DEM script: other options, a nodata lake", "[gdal]") {
    TempDir t;
    Params p;
    p.size = 33;
    p.pixel = 10.5;
    p.x0 = 300000.5;
    p.y0 = 5000000.25;
    p.depth = 120;
    p.base = 200;
    p.slope = 0.05;
    p.shape = 2;
    p.roughness = 3;
    p.seed = 12345678901234567890ull;
    p.hole = true;
    std::string log;
    REQUIRE(run_script(t, "--size 33 --pixel 10.5 --origin 300000.5 5000000.25 --depth 120 --base 200 "
                          "--slope 0.05 --shape 2 --roughness 3 --seed 12345678901234567890 --nodata-hole " +
                              q(t / "h.tif"),
                       log) == 0);
    INFO(log);
    check_valley(t / "h.tif", p);
    CHECK(log.find("13 nodata pixels") != std::string::npos);

    // refused options write nothing
    CHECK(run_script(t, "--size 1 " + q(t / "bad.tif"), log) == 2);
    CHECK(log.find("--size must be") != std::string::npos);
    CHECK(run_script(t, "--pixel 0 " + q(t / "bad.tif"), log) == 2);
    CHECK(run_script(t, q(t / "missing/bad.tif"), log) == 1);
    CHECK(log.find("cannot write") != std::string::npos);
    CHECK_FALSE(fs::exists(t / "bad.tif"));
}

TEST_CASE("Valley DEM script: data/examples/valley/valley.tif is a fresh default run, byte for byte", "[gdal]") {
    TempDir t;
    std::string log;
    REQUIRE(run_script(t, q(t / "v.tif"), log) == 0);
    REQUIRE(fs::exists(kExample));
    CHECK(fs::file_size(kExample) == fs::file_size(t / "v.tif"));
    CHECK(tiff_test::read_bytes(kExample) == tiff_test::read_bytes(t / "v.tif"));
    check_valley(kExample, Params{});
}

#endif  // ARARAT_HAVE_HEAVY
