#pragma once
/// \file
/// Height rasters for DEM terrain (docs/terrain.md), in std types: the GDAL adapter
/// (libararat/src/gdal) reads any raster GDAL reads (GeoTIFF, ESRI ASCII grid, ...); legacy HIPL
/// DEMs are read without GDAL. The geotransform is GDAL's, corner-based: pixel (col, row)
/// covers [x0 + col dx, x0 + (col + 1) dx] x [y0 + row dy, y0 + (row + 1) dy] (dy < 0 for a
/// north-up raster), and its height is sampled at the pixel centre, (x0 + (col + 1/2) dx,
/// y0 + (row + 1/2) dy). For pixel-is-point rasters GDAL has already shifted the transform by
/// half a pixel; it is never shifted again (AREA_OR_POINT is only reported).
#include <string>

#include "ararat/scene/scene_description.hpp"

namespace ararat::io {

/// The raster of a dem object (defined with the scene description, scene_description.hpp).
using ararat::DemRaster;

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
