// GDAL adapter: height rasters for DEMs (io/dem_source.hpp). GDAL stays inside this file.
#include <gdal_priv.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include "ararat/core/error.hpp"
#include "ararat/image/hipl.hpp"
#include "ararat/io/dem_source.hpp"
#include "gdal_util.hpp"

namespace ararat::io {
namespace {

using gdal_util::register_once;
std::string gdal_message() { return gdal_util::last_message(); }

/// NaN for nodata, non-finite values and masked pixels; counts them.
void finish(DemRaster& r, const std::string& path) {
    std::size_t bad = 0;
    for (float& h : r.heights)
        if (!std::isfinite(h)) {
            h = std::numeric_limits<float>::quiet_NaN();
            ++bad;
        }
    r.nodata_cells = bad;
    if (bad == r.heights.size()) throw IoError(path, 0, "every pixel of the DEM is nodata");
}

DemRaster read_hipl_dem(const std::string& path) {
    const image::HiplImage h = image::read_hipl(path);
    DemRaster r;
    r.cols = h.cols;
    r.rows = h.rows;
    r.driver = "HIPL";
    r.heights.resize(std::size_t(h.rows) * std::size_t(h.cols));
    for (std::size_t i = 0; i < r.heights.size(); ++i) r.heights[i] = float(h.values[i]);
    r.x0 = 0;
    r.y0 = double(h.rows);  // unit pixels, first row north, origin at the south-west corner
    r.dx = 1;
    r.dy = -1;
    finish(r, path);
    return r;
}

}  // namespace

bool gdal_available() { return true; }

DemRaster read_dem_raster(const std::string& path, int band) {
    if (image::is_hipl_file(path)) {
        if (band != 1) throw IoError(path, 0, "a HIPL DEM has one height band (frame), not band " + std::to_string(band));
        return read_hipl_dem(path);
    }
    register_once();
    CPLErrorReset();
    std::unique_ptr<GDALDataset> ds(GDALDataset::Open(path.c_str(), GDAL_OF_RASTER | GDAL_OF_READONLY));
    if (!ds) throw IoError(path, 0, "cannot read the raster" + gdal_message());
    if (band < 1 || band > ds->GetRasterCount())
        throw IoError(path, 0, "the raster has " + std::to_string(ds->GetRasterCount()) + " band(s), no band " +
                                   std::to_string(band));
    DemRaster r;
    r.cols = ds->GetRasterXSize();
    r.rows = ds->GetRasterYSize();
    if (r.cols < 2 || r.rows < 2)
        throw IoError(path, 0, "a DEM needs at least 2 x 2 pixels, this raster has " + std::to_string(r.cols) + " x " +
                                   std::to_string(r.rows));
    r.driver = ds->GetDriver() ? ds->GetDriver()->GetDescription() : "";
    double gt[6] = {0, 1, 0, 0, 0, 1};
    r.georeferenced = ds->GetGeoTransform(gt) == CE_None;
    if (r.georeferenced) {
        if (gt[2] != 0 || gt[4] != 0) {
            char buf[200];
            std::snprintf(buf, sizeof buf, "rotated or sheared geotransform (row/column rotation terms %g, %g) is not "
                          "supported: warp the raster north-up first (gdalwarp)", gt[2], gt[4]);
            throw IoError(path, 0, buf);
        }
        if (!(gt[1] != 0) || !(gt[5] != 0) || !std::isfinite(gt[1]) || !std::isfinite(gt[5]))
            throw IoError(path, 0, "the geotransform has a zero or non-finite pixel size");
    } else {
        gt[0] = 0, gt[1] = 1, gt[3] = double(r.rows), gt[5] = -1;  // unit pixels, first row north
    }
    r.x0 = gt[0];
    r.dx = gt[1];
    r.y0 = gt[3];
    r.dy = gt[5];
    if (const char* wkt = ds->GetProjectionRef()) r.crs_wkt = wkt;
    if (const char* aop = ds->GetMetadataItem("AREA_OR_POINT")) r.area_or_point = aop;
    GDALRasterBand* b = ds->GetRasterBand(band);
    r.heights.resize(std::size_t(r.cols) * std::size_t(r.rows));
    if (b->RasterIO(GF_Read, 0, 0, r.cols, r.rows, r.heights.data(), r.cols, r.rows, GDT_Float32, 0, 0) != CE_None)
        throw IoError(path, 0, "cannot read band " + std::to_string(band) + gdal_message());
    int has_nodata = 0;
    const double nodata = b->GetNoDataValue(&has_nodata);
    const int mask_flags = b->GetMaskFlags();
    if (has_nodata) {
        const float nd = float(nodata);
        for (float& h : r.heights)
            if (h == nd || (std::isnan(nodata) && std::isnan(h))) h = std::numeric_limits<float>::quiet_NaN();
    } else if (!(mask_flags & GMF_ALL_VALID)) {
        // a real mask band (or alpha): pixels it marks 0 are holes
        std::vector<unsigned char> mask(r.heights.size());
        if (b->GetMaskBand()->RasterIO(GF_Read, 0, 0, r.cols, r.rows, mask.data(), r.cols, r.rows, GDT_Byte, 0, 0) !=
            CE_None)
            throw IoError(path, 0, "cannot read the mask band" + gdal_message());
        for (std::size_t i = 0; i < mask.size(); ++i)
            if (!mask[i]) r.heights[i] = std::numeric_limits<float>::quiet_NaN();
    }
    finish(r, path);
    return r;
}

}  // namespace ararat::io
