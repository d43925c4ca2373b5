// DEM rasters through the GDAL adapter (io/dem_source.hpp): GDAL's corner-based geotransform,
// heights at pixel centres, nodata as NaN, pixel-is-point never shifted twice, rotated
// transforms refused, legacy HIPL DEMs without GDAL. Rasters are written as text (ESRI ASCII
// grids and GDAL VRTs), so the tests need no GDAL writer.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "ararat/core/error.hpp"
#include "ararat/io/dem_source.hpp"
#include "catch.hpp"
#include "test_reader_util.hpp"

#if ARARAT_HAVE_HEAVY  // the GDAL adapter exists only in builds with the heavy dependencies

using namespace ararat;
using reader_test::TempDir;

namespace {
// 4 columns x 3 rows, UTM-sized corner; row 0 is the northern row
const char* kGrid = "ncols 4\nnrows 3\nxllcorner 500000.0\nyllcorner 4600000.0\ncellsize 25.0\nNODATA_value -9999\n"
                    "1 2 3 4\n5 -9999 7 8\n9 10 11 12\n";
std::string vrt(const std::string& source, const std::string& geotransform, const std::string& extra = "") {
    return "<VRTDataset rasterXSize=\"4\" rasterYSize=\"3\">\n  <GeoTransform>" + geotransform +
           "</GeoTransform>\n" + extra +
           "  <VRTRasterBand dataType=\"Float32\" band=\"1\">\n    <NoDataValue>-9999</NoDataValue>\n    <SimpleSource>\n      <SourceFilename "
           "relativeToVRT=\"1\">" + source + "</SourceFilename>\n      <SourceBand>1</SourceBand>\n"
           "    </SimpleSource>\n  </VRTRasterBand>\n</VRTDataset>\n";
}
std::string error_of(const std::string& path) {
    try {
        io::read_dem_raster(path);
    } catch (const Error& e) {
        return e.what();
    }
    return "";
}
}  // namespace

TEST_CASE("DEM raster: an ESRI ASCII grid with its corner, pixel centres and nodata", "[gdal]") {
    TempDir t;
    const auto r = io::read_dem_raster(t.write("g.asc", kGrid));
    CHECK(r.cols == 4);
    CHECK(r.rows == 3);
    CHECK(r.georeferenced);
    // xllcorner is the outer corner of the south-west pixel: the first row's north edge is
    // 3 cells above it
    CHECK(r.x0 == 500000.0);
    CHECK(r.y0 == 4600000.0 + 3 * 25.0);
    CHECK(r.dx == 25.0);
    CHECK(r.dy == -25.0);
    CHECK(r.centre_x(0) == 500012.5);
    CHECK(r.centre_y(2) == 4600012.5);  // the last row is the southern one
    CHECK(r.at(0, 0) == 1.0f);
    CHECK(r.at(3, 2) == 12.0f);
    CHECK(std::isnan(r.at(1, 1)));
    CHECK(r.nodata_cells == 1);
    CHECK(r.driver == "AAIGrid");
}

TEST_CASE("DEM raster: a grid given by its centre is not shifted twice", "[gdal]") {
    TempDir t;
    std::string g = kGrid;
    g.replace(g.find("xllcorner 500000.0"), 18, "xllcenter 500012.5");
    g.replace(g.find("yllcorner 4600000.0"), 19, "yllcenter 4600012.5");
    const auto r = io::read_dem_raster(t.write("c.asc", g));
    CHECK(r.x0 == 500000.0);  // GDAL turns the centre into the corner once; we keep it
    CHECK(r.y0 == 4600075.0);
    CHECK(r.centre_x(0) == 500012.5);
}

TEST_CASE("DEM raster: VRT geotransforms: north-up read exactly, pixel-is-point reported, rotation refused", "[gdal]") {
    TempDir t;
    t.write("g.asc", kGrid);
    const auto r = io::read_dem_raster(
        t.write("n.vrt", vrt("g.asc", "1000.0, 2.0, 0.0, 2000.0, 0.0, -3.0",
                           "  <Metadata>\n    <MDI key=\"AREA_OR_POINT\">Point</MDI>\n  </Metadata>\n")));
    CHECK(r.x0 == 1000.0);
    CHECK(r.y0 == 2000.0);
    CHECK(r.dx == 2.0);
    CHECK(r.dy == -3.0);
    CHECK(r.area_or_point == "Point");
    CHECK(r.driver == "VRT");
    CHECK(std::isnan(r.at(1, 1)));  // the VRT band's own nodata value
    const std::string e = error_of(t.write("r.vrt", vrt("g.asc", "1000.0, 2.0, 0.5, 2000.0, 0.25, -3.0")));
    CHECK(e.find("r.vrt") != std::string::npos);
    CHECK(e.find("rotated") != std::string::npos);
}

TEST_CASE("DEM raster: bad input is refused with the file's name", "[gdal]") {
    TempDir t;
    CHECK(error_of(t.write("x.tif", "not a raster")).find("x.tif") != std::string::npos);
    CHECK(error_of(t.path.string() + "/missing.asc").find("missing.asc") != std::string::npos);
    const std::string all = "ncols 2\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\nNODATA_value -1\n-1 -1\n-1 -1\n";
    CHECK(error_of(t.write("a.asc", all)).find("every pixel of the DEM is nodata") != std::string::npos);
    const std::string tiny = "ncols 1\nnrows 1\nxllcorner 0\nyllcorner 0\ncellsize 1\n5\n";
    CHECK(error_of(t.write("t.asc", tiny)).find("2 x 2") != std::string::npos);
    CHECK_THROWS_AS(io::read_dem_raster(t.write("g.asc", kGrid), 2), IoError);
}

TEST_CASE("DEM raster: the legacy HIPL DEM (flat, every height 1.0) without GDAL", "[gdal]") {
    const auto r = io::read_dem_raster(std::string(ARARAT_SOURCE_DIR) + "/data/legacy/hipl/dem.hips");
    CHECK(r.cols == 100);
    CHECK(r.rows == 100);
    CHECK(r.driver == "HIPL");
    CHECK_FALSE(r.georeferenced);
    for (float h : r.heights) REQUIRE(h == 1.0f);
}

#endif  // ARARAT_HAVE_HEAVY
