// The GeoTIFF writer of the GDAL adapter (io/geotiff.hpp): a multi-band UTM raster read back
// through GDAL (read_geo_raster, read_dem_raster) with its geotransform bit for bit, CRS,
// bands, nodata and metadata; the TIFF's own tags (compression, predictor, tiles); refused
// input; and failed writes (unwritable folder, a file-size limit hit mid-write, a target that
// is a folder) that throw and leave the good file there untouched, with no temporary behind.
#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "ararat/core/error.hpp"
#include "ararat/io/dem_source.hpp"
#include "ararat/io/geotiff.hpp"
#include "catch.hpp"
#include "test_reader_util.hpp"
#include "test_tiff_util.hpp"

#if ARARAT_HAVE_HEAVY  // the GDAL adapter exists only in builds with the heavy dependencies

using namespace ararat;
using reader_test::TempDir;
namespace fs = std::filesystem;

namespace {

const float kNaN = std::numeric_limits<float>::quiet_NaN();

/// cols x rows, `bands` bands; value 1000 b + 10 r + c + 0.25, NaN at (band 1, col 2, row 1).
io::GeoRaster utm_raster(int cols, int rows, int bands) {
    io::GeoRaster g;
    g.cols = cols;
    g.rows = rows;
    for (int b = 0; b < bands; ++b) g.band_names.push_back("band " + std::to_string(b) + " (BRF)");
    g.data.resize(std::size_t(cols) * std::size_t(rows) * std::size_t(bands));
    for (int b = 0; b < bands; ++b)
        for (int r = 0; r < rows; ++r)
            for (int c = 0; c < cols; ++c) g.data[g.index(b, c, r)] = float(1000 * b + 10 * r + c) + 0.25f;
    if (bands > 1 && cols > 2 && rows > 1) g.data[g.index(1, 2, 1)] = kNaN;
    g.geotransform = {500000.0, 25.0, 0.0, 4600000.0, 0.0, -25.0};
    g.crs_wkt = io::crs_wkt_from_epsg(32631);
    g.metadata = {{"UNITS", "1 (reflectance factor)"}, {"PROVENANCE", "libararat test <&> \"quoted\""}};
    return g;
}

bool same_bits(const std::array<double, 6>& a, const std::array<double, 6>& b) {
    for (std::size_t i = 0; i < 6; ++i)
        if (std::bit_cast<std::uint64_t>(a[i]) != std::bit_cast<std::uint64_t>(b[i])) return false;
    return true;
}

bool same_values(const std::vector<float>& a, const std::vector<float>& b) {
    if (a.size() != b.size()) return false;
    for (std::size_t i = 0; i < a.size(); ++i)
        if (!(a[i] == b[i] || (std::isnan(a[i]) && std::isnan(b[i])))) return false;
    return true;
}

std::vector<std::string> listing(const fs::path& dir) {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
}

std::string write_error(const std::string& path, const io::GeoRaster& g) {
    try {
        io::write_geotiff(path, g);
    } catch (const IoError& e) {
        CHECK(e.file() == path);
        return e.what();
    }
    return "";
}

}  // namespace

TEST_CASE("GeoTIFF: a 3-band UTM raster reads back through GDAL exactly", "[gdal]") {
    TempDir t;
    const std::string path = t / "brf.tif";
    const io::GeoRaster g = utm_raster(7, 5, 3);
    io::write_geotiff(path, g);
    CHECK(listing(t.path) == std::vector<std::string>{"brf.tif"});  // no temporary, no .aux.xml

    const io::GeoRaster back = io::read_geo_raster(path);
    CHECK(back.cols == 7);
    CHECK(back.rows == 5);
    CHECK(same_bits(back.geotransform, g.geotransform));
    CHECK(back.band_names == g.band_names);
    CHECK(same_values(back.data, g.data));
    REQUIRE(back.nodata.has_value());
    CHECK(std::isnan(*back.nodata));
    CHECK(back.area_or_point == "Area");
    const std::map<std::string, std::string> md(back.metadata.begin(), back.metadata.end());
    CHECK(md == std::map<std::string, std::string>(g.metadata.begin(), g.metadata.end()));
    INFO(back.crs_wkt);
    CHECK(back.crs_wkt.rfind("PROJCS[\"WGS 84 / UTM zone 31N\"", 0) == 0);
    CHECK(back.crs_wkt.find("AUTHORITY[\"EPSG\",\"32631\"]]") != std::string::npos);

    // the DEM reader sees each band with the same corner, pixel size, CRS and holes
    for (int b = 1; b <= 3; ++b) {
        const io::DemRaster d = io::read_dem_raster(path, b);
        CHECK(d.driver == "GTiff");
        CHECK(d.georeferenced);
        CHECK(d.x0 == 500000.0);
        CHECK(d.y0 == 4600000.0);
        CHECK(d.dx == 25.0);
        CHECK(d.dy == -25.0);
        CHECK(d.crs_wkt == back.crs_wkt);
        CHECK(d.area_or_point == "Area");
        CHECK(d.nodata_cells == (b == 2 ? 1u : 0u));
        CHECK(d.at(4, 3) == float(1000 * (b - 1) + 34) + 0.25f);
    }
    CHECK(std::isnan(io::read_dem_raster(path, 2).at(2, 1)));

    // the TIFF itself: Float32, DEFLATE (8) with the floating-point predictor (3), one plane
    // per band, strips for a small raster, nodata "nan", the band names in GDAL_METADATA
    const auto tags = tiff_test::read_tiff_tags(path);
    CHECK(tags.at(258).values.at(0) == 32);
    CHECK(tags.at(339).values.at(0) == 3);
    CHECK(tags.at(259).values.at(0) == 8);
    CHECK(tags.at(317).values.at(0) == 3);
    CHECK(tags.at(284).values.at(0) == 2);
    CHECK(tags.count(322) == 0);
    CHECK(tags.at(42113).text == "nan");
    CHECK(tags.at(42112).text.find("band 2 (BRF)") != std::string::npos);
}

TEST_CASE("GeoTIFF: geotransforms that are not round numbers survive bit for bit", "[gdal]") {
    TempDir t;
    io::GeoRaster g = utm_raster(4, 3, 1);
    g.geotransform = {500000.123456789, 0.1, 0.0, 4600000.987654321, 0.0, -0.3};  // 0.1, 0.3 inexact
    io::write_geotiff(t / "a.tif", g);
    CHECK(same_bits(io::read_geo_raster(t / "a.tif").geotransform, g.geotransform));

    // pixel-is-point: GDAL stores the centre tie point and shifts back on reading; the corner
    // transform returned is the one written (exact here, the half pixel being exact)
    g.geotransform = {300000.0, 10.0, 0.0, 5000000.0, 0.0, -10.0};
    g.area_or_point = "Point";
    g.nodata = -9999.0f;
    g.crs_wkt.clear();
    io::write_geotiff(t / "p.tif", g);
    const io::GeoRaster p = io::read_geo_raster(t / "p.tif");
    CHECK(p.area_or_point == "Point");
    CHECK(same_bits(p.geotransform, g.geotransform));
    // no CRS: the pixel-is-point key needs a GeoKey directory, which GDAL reads back as an
    // unnamed local CRS
    CHECK(p.crs_wkt.rfind("LOCAL_CS[\"unnamed\"", 0) == 0);
    REQUIRE(p.nodata.has_value());
    CHECK(*p.nodata == -9999.0f);
    const auto tags = tiff_test::read_tiff_tags(t / "p.tif");
    CHECK(tags.at(33922).values.at(3) == 300005.0);  // the tie point is the first pixel's centre

    // no nodata at all, no CRS, pixel is area
    g.nodata.reset();
    g.area_or_point = "Area";
    io::write_geotiff(t / "n.tif", g);
    const io::GeoRaster n = io::read_geo_raster(t / "n.tif");
    CHECK_FALSE(n.nodata.has_value());
    INFO(n.crs_wkt);
    CHECK(n.crs_wkt.empty());
    CHECK(tiff_test::read_tiff_tags(t / "n.tif").count(42113) == 0);
}

TEST_CASE("GeoTIFF: a large raster is tiled 256 x 256 and compressed", "[gdal]") {
    TempDir t;
    io::GeoRaster g = utm_raster(300, 260, 2);
    for (std::size_t i = 0; i < g.data.size(); ++i) g.data[i] = float(std::sin(double(i) * 1e-3));
    io::write_geotiff(t / "big.tif", g);
    const auto tags = tiff_test::read_tiff_tags(t / "big.tif");
    CHECK(tags.at(322).values.at(0) == 256);  // TileWidth
    CHECK(tags.at(323).values.at(0) == 256);  // TileLength
    CHECK(tags.at(324).values.size() == 2 * 2 * 2);  // 2 x 2 tiles per band, 2 bands
    CHECK(fs::file_size(t / "big.tif") < g.data.size() * sizeof(float) / 2);  // smooth: compresses
    CHECK(same_values(io::read_geo_raster(t / "big.tif").data, g.data));
}

TEST_CASE("GeoTIFF: invalid input is refused before anything is written", "[gdal]") {
    TempDir t;
    const std::string path = t / "x.tif";
    auto err = [&](auto edit) {
        io::GeoRaster g = utm_raster(4, 3, 2);
        edit(g);
        return write_error(path, g);
    };
    CHECK(err([](io::GeoRaster& g) { g.cols = 0; }).find("at least 1 x 1 pixels, the raster is 0 x 3") != std::string::npos);
    CHECK(err([](io::GeoRaster& g) { g.band_names.clear(); }).find("no bands") != std::string::npos);
    CHECK(err([](io::GeoRaster& g) { g.data.pop_back(); }).find("data holds 23 values, but 4 columns x 3 rows x 2 band(s) need 24") != std::string::npos);
    CHECK(err([](io::GeoRaster& g) { g.geotransform[3] = std::nan(""); }).find("geotransform[3] is not finite") != std::string::npos);
    CHECK(err([](io::GeoRaster& g) { g.geotransform[1] = INFINITY; }).find("geotransform[1] is not finite") != std::string::npos);
    CHECK(err([](io::GeoRaster& g) { g.geotransform[5] = 0; }).find("zero pixel size") != std::string::npos);
    CHECK(err([](io::GeoRaster& g) { g.area_or_point = "Centre"; }).find("\"Area\" or \"Point\"") != std::string::npos);
    CHECK(err([](io::GeoRaster& g) { g.metadata.push_back({"A=B", "1"}); }).find("metadata key \"A=B\"") != std::string::npos);
    CHECK(err([](io::GeoRaster& g) { g.metadata.push_back({"UNITS", "2"}); }).find("given twice") != std::string::npos);
    CHECK(err([](io::GeoRaster& g) { g.metadata.push_back({"AREA_OR_POINT", "Point"}); }).find("set by area_or_point") != std::string::npos);
    CHECK(err([](io::GeoRaster& g) { g.crs_wkt = "PROJCS[nonsense"; }).find("not a WKT") != std::string::npos);
    const std::string e = err([](io::GeoRaster& g) { g.cols = 5; });
    CHECK(e.rfind(path + ": ", 0) == 0);  // "file: message"
    CHECK(listing(t.path).empty());
    CHECK_THROWS_AS(io::crs_wkt_from_epsg(999999), Error);
    CHECK(io::crs_wkt_from_epsg(4326).find("WGS 84") != std::string::npos);
}

TEST_CASE("GeoTIFF: a failed write throws and leaves the good file as it was", "[gdal]") {
    TempDir t;
    const std::string good = t / "out/brf.tif";
    fs::create_directories(t.path / "out");
    io::write_geotiff(good, utm_raster(6, 4, 2));
    const std::string before = tiff_test::read_bytes(good);
    const auto unchanged = [&] {
        CHECK(tiff_test::read_bytes(good) == before);
        CHECK(listing(t.path / "out") == std::vector<std::string>{"brf.tif"});
    };
    io::GeoRaster other = utm_raster(6, 4, 2);
    other.data.assign(other.data.size(), 7.0f);

    SECTION("an unwritable folder") {
        if (::geteuid() == 0) {
            WARN("running as root: permissions do not stop the write; the file-size case covers a failed write");
        } else {
            fs::permissions(t.path / "out", fs::perms::owner_read | fs::perms::owner_exec);
            const std::string e = write_error(good, other);
            fs::permissions(t.path / "out", fs::perms::owner_all);
            CHECK(e.find("cannot create the GeoTIFF") != std::string::npos);
            CHECK(e.find("ermission denied") != std::string::npos);  // GDAL's message
            unchanged();
        }
    }
    SECTION("the disk fills up in the middle of the write (a file-size limit)") {
        // random values do not compress: the 1.6 MB of pixels must pass the 64 KB limit
        io::GeoRaster big = utm_raster(400, 500, 2);
        std::uint64_t s = 88172645463325252ull;
        for (float& v : big.data) {
            s ^= s << 13, s ^= s >> 7, s ^= s << 17;
            v = float(s >> 40);
        }
        struct rlimit old{};
        REQUIRE(::getrlimit(RLIMIT_FSIZE, &old) == 0);
        struct rlimit lim = old;
        lim.rlim_cur = 64 * 1024;
        auto* old_handler = ::signal(SIGXFSZ, SIG_IGN);  // the write fails with EFBIG instead
        REQUIRE(::setrlimit(RLIMIT_FSIZE, &lim) == 0);
        const std::string e = write_error(good, big);
        ::setrlimit(RLIMIT_FSIZE, &old);
        ::signal(SIGXFSZ, old_handler);
        INFO(e);
        CHECK(e.rfind(good + ": cannot ", 0) == 0);
        CHECK(e.find("File too large") != std::string::npos);  // GDAL's / libtiff's message
        unchanged();
    }
    SECTION("the target is a folder: the complete temporary cannot be renamed over it") {
        const std::string dir = t / "out/brf.tif.d";
        fs::create_directories(dir + "/inside");
        const std::string e = write_error(dir, other);
        CHECK(e.find("cannot replace the file") != std::string::npos);
        CHECK(fs::is_directory(dir + "/inside"));
        fs::remove_all(dir);
        unchanged();
    }
    SECTION("a folder that does not exist") {
        CHECK(write_error(t / "missing/brf.tif", other).find("cannot create the GeoTIFF") != std::string::npos);
        unchanged();
    }
    SECTION("a successful write replaces the file whole") {
        io::write_geotiff(good, other);
        CHECK(same_values(io::read_geo_raster(good).data, other.data));
        CHECK(listing(t.path / "out") == std::vector<std::string>{"brf.tif"});
    }
}

#endif  // ARARAT_HAVE_HEAVY
