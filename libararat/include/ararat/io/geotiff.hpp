#pragma once
/// \file
/// Georeferenced multi-band rasters in std types, written as Float32 GeoTIFF (and read back) by
/// the GDAL adapter (libararat/src/gdal/geotiff_writer.cpp; docs/terrain.md). The geotransform
/// is GDAL's, corner-based, as in io/dem_source.hpp: pixel (col, row) covers
/// [gt[0] + col gt[1], gt[0] + (col + 1) gt[1]] x [gt[3] + row gt[5], gt[3] + (row + 1) gt[5]]
/// for a north-up raster (gt[2] = gt[4] = 0, gt[5] < 0).
#include <array>
#include <cstddef>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace ararat::io {

struct GeoRaster {
    int cols = 0, rows = 0;
    /// One entry per band (the band count), written as the band descriptions.
    std::vector<std::string> band_names;
    /// Band-major: band b, row r, column c at (b * rows + r) * cols + c; first row first.
    std::vector<float> data;
    /// GDAL's geotransform: x0, dx, row rotation, y0, column rotation, dy (corner-based).
    std::array<double, 6> geotransform = {0, 1, 0, 0, 0, -1};
    std::string crs_wkt;                 ///< "" writes no CRS
    std::string area_or_point = "Area";  ///< GDAL's AREA_OR_POINT: "Area" or "Point"
    /// Dataset metadata (units, provenance, ...), GDAL's default domain. Keys: non-empty, no
    /// '=' or white space, not AREA_OR_POINT, each once. Read back in GDAL's order (sorted).
    std::vector<std::pair<std::string, std::string>> metadata;
    /// The nodata value of every band (NaN by default); std::nullopt writes none.
    std::optional<float> nodata = std::numeric_limits<float>::quiet_NaN();

    int bands() const { return int(band_names.size()); }
    std::size_t index(int band, int col, int row) const {
        return (std::size_t(band) * std::size_t(rows) + std::size_t(row)) * std::size_t(cols) +
               std::size_t(col);
    }
    float at(int band, int col, int row) const { return data[index(band, col, row)]; }
};

/// Writes `raster` to `path` as a Float32 GeoTIFF: one band per name (descriptions set), the
/// nodata value, the geotransform, the CRS, AREA_OR_POINT and the metadata; DEFLATE with the
/// floating-point predictor (3); 256 x 256 tiles when both sides exceed 256 pixels, strips
/// otherwise; BigTIFF when the data might pass 4 GB. Nothing goes to a side-car (.aux.xml).
/// Atomic: the file is written to a temporary in the same folder, checked, flushed to disk
/// and renamed over `path` only when complete; on any failure the temporary is removed, an
/// existing `path` is left as it was, and IoError(path, 0, message) is thrown with GDAL's
/// message. Invalid input (sizes, data length, band names, non-finite geotransform, zero
/// pixel size, unknown AREA_OR_POINT, bad metadata keys, unparsable CRS) is refused first.
void write_geotiff(const std::string& path, const GeoRaster& raster);

/// Reads every band of any raster GDAL reads into a GeoRaster as Float32: band descriptions,
/// geotransform (GDAL's default {0, 1, 0, 0, 0, 1} if the file has none), CRS WKT,
/// AREA_OR_POINT, default-domain metadata (AREA_OR_POINT excluded) and band 1's nodata value.
/// Values are returned as stored (nodata is not replaced). Throws IoError naming the file:
/// unreadable, no bands, bands with different nodata values.
GeoRaster read_geo_raster(const std::string& path);

/// The WKT (GDAL's default, WKT1) of the CRS with this EPSG code, e.g. 32631 for
/// "WGS 84 / UTM zone 31N". Throws Error for an unknown code.
std::string crs_wkt_from_epsg(int epsg);

}  // namespace ararat::io
