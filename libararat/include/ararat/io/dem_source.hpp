#pragma once
/// \file
/// Height rasters for DEM terrain (docs/terrain.md), in std types: the GDAL adapter
/// (libararat/src/gdal) reads any raster GDAL reads (GeoTIFF, ESRI ASCII grid, ...); legacy HIPL
/// DEMs are read without GDAL. The geotransform is GDAL's, corner-based: pixel (col, row)
/// covers [x0 + col dx, x0 + (col + 1) dx] x [y0 + row dy, y0 + (row + 1) dy] (dy < 0 for a
/// north-up raster), and its height is sampled at the pixel centre, (x0 + (col + 1/2) dx,
/// y0 + (row + 1/2) dy). For pixel-is-point rasters GDAL has already shifted the transform by
/// half a pixel; it is never shifted again (AREA_OR_POINT is only reported).
#include <cmath>
#include <cstddef>
#include <limits>
#include <string>
#include <vector>

namespace ararat::io {

struct DemRaster {
    int cols = 0, rows = 0;
    double x0 = 0, y0 = 0;   ///< outer corner of the first pixel (geotransform[0], [3])
    double dx = 1, dy = -1;  ///< pixel size along x and y (geotransform[1], [5]; dy < 0 north-up)
    std::vector<float> heights;  ///< row-major, first row first; NaN = nodata (value or mask)
    std::string crs_wkt;         ///< the raster's coordinate reference system ("" if none)
    std::string area_or_point = "Area";  ///< GDAL's AREA_OR_POINT ("Area" or "Point")
    std::string driver;          ///< GDAL driver short name, or "HIPL"
    std::size_t nodata_cells = 0;
    bool georeferenced = false;  ///< false: no geotransform in the file (unit pixels assumed)

    float at(int col, int row) const { return heights[std::size_t(row) * std::size_t(cols) + std::size_t(col)]; }
    /// Centre of pixel (col, row) in the raster's coordinates.
    double centre_x(int col) const { return x0 + (col + 0.5) * dx; }
    double centre_y(int row) const { return y0 + (row + 0.5) * dy; }
};

/// True when this build can read rasters through GDAL.
bool gdal_available();

/// Reads band `band` (1-based) of a raster as heights. HIPL files (magic `HIPS`) are read
/// directly (frame 0; unit pixels, not georeferenced); anything else through GDAL. Nodata
/// (the band's nodata value, or pixels its mask band marks invalid, or non-finite values)
/// become NaN. Throws IoError naming the file: unreadable, no such band, a rotated or
/// sheared geotransform (geotransform[2] or [4] non-zero: not supported), zero pixel size,
/// every pixel nodata.
DemRaster read_dem_raster(const std::string& path, int band = 1);

}  // namespace ararat::io
