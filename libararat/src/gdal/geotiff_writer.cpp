// GDAL adapter: Float32 GeoTIFF writing and reading of io::GeoRaster (io/geotiff.hpp). GDAL
// stays inside this file. The write is atomic: a temporary in the target's folder, renamed
// over the target once it is complete, checked and on disk.
#include <cpl_conv.h>
#include <cpl_error.h>
#include <cpl_string.h>
#include <fcntl.h>
#include <gdal_priv.h>
#include <ogr_spatialref.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "ararat/core/error.hpp"
#include "ararat/io/geotiff.hpp"
#include "gdal_util.hpp"

namespace ararat::io {
namespace {

namespace fs = std::filesystem;

constexpr int kTile = 256;  // tile side, used when both sides of the raster exceed it

std::string num(double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.17g", v);
    return buf;
}

void validate(const std::string& path, const GeoRaster& r) {
    auto bad = [&](const std::string& m) { throw IoError(path, 0, m); };
    if (path.empty()) throw IoError("", 0, "write_geotiff: empty output path");
    if (r.cols < 1 || r.rows < 1)
        bad("a GeoTIFF needs at least 1 x 1 pixels, the raster is " + std::to_string(r.cols) +
            " x " + std::to_string(r.rows));
    if (r.band_names.empty()) bad("the raster has no bands (band_names is empty)");
    if (r.band_names.size() > 65535)
        bad("a GeoTIFF holds at most 65535 bands, the raster has " +
            std::to_string(r.band_names.size()));
    const std::size_t plane = std::size_t(r.cols) * std::size_t(r.rows);
    if (plane > SIZE_MAX / r.band_names.size()) bad("the raster is too large to address");
    const std::size_t want = plane * r.band_names.size();
    if (r.data.size() != want)
        bad("data holds " + std::to_string(r.data.size()) + " values, but " +
            std::to_string(r.cols) + " columns x " + std::to_string(r.rows) + " rows x " +
            std::to_string(r.band_names.size()) + " band(s) need " + std::to_string(want));
    const auto& g = r.geotransform;
    for (int i = 0; i < 6; ++i)
        if (!std::isfinite(g[std::size_t(i)]))
            bad("geotransform[" + std::to_string(i) + "] is not finite (" + num(g[std::size_t(i)]) +
                ")");
    // the pixel's two edge vectors (dx, column rotation) and (row rotation, dy) must span an
    // area; for a north-up raster this is dx != 0 and dy != 0
    if (g[1] * g[5] - g[2] * g[4] == 0)
        bad("zero pixel size: the geotransform's pixel (dx " + num(g[1]) + ", dy " + num(g[5]) +
            ", rotation terms " + num(g[2]) + ", " + num(g[4]) + ") has no area");
    if (r.area_or_point != "Area" && r.area_or_point != "Point")
        bad("area_or_point must be \"Area\" or \"Point\", not \"" + r.area_or_point + "\"");
    std::set<std::string> keys;
    for (const auto& [k, v] : r.metadata) {
        if (k.empty()) bad("a metadata key is empty");
        for (char c : k)
            if (c == '=' || std::isspace(static_cast<unsigned char>(c)) || c < 0x20)
                bad("metadata key \"" + k + "\" contains '=', white space or a control character");
        if (k == "AREA_OR_POINT") bad("AREA_OR_POINT is set by area_or_point, not by metadata");
        if (!keys.insert(k).second) bad("metadata key \"" + k + "\" is given twice");
    }
}

/// Collects the failure messages GDAL raises on this thread while it is alive (the last error
/// alone is often the least informative one of a cascade).
class ErrorCollector {
public:
    ErrorCollector() {
        CPLErrorReset();
        CPLPushErrorHandlerEx(&ErrorCollector::handler, this);
    }
    ~ErrorCollector() { CPLPopErrorHandler(); }
    ErrorCollector(const ErrorCollector&) = delete;
    ErrorCollector& operator=(const ErrorCollector&) = delete;
    bool failed() const { return !messages_.empty(); }
    /// ": first message; second ..." (at most three), or "" if none.
    std::string text() const {
        std::string s;
        for (std::size_t i = 0; i < messages_.size() && i < 3; ++i)
            s += (i ? "; " : ": ") + messages_[i];
        if (messages_.size() > 3) s += " (and " + std::to_string(messages_.size() - 3) + " more)";
        return s;
    }

private:
    static void CPL_STDCALL handler(CPLErr cls, CPLErrorNum, const char* msg) {
        auto* self = static_cast<ErrorCollector*>(CPLGetErrorHandlerUserData());
        if (self && (cls == CE_Failure || cls == CE_Fatal)) {
            std::string m = msg ? msg : "unknown GDAL error";
            for (const auto& old : self->messages_)
                if (old == m) return;
            self->messages_.push_back(std::move(m));
        }
    }
    std::vector<std::string> messages_;
};

/// Sets a GDAL configuration option on this thread for its lifetime.
class ThreadConfig {
public:
    ThreadConfig(const char* key, const char* value) : key_(key) {
        if (const char* old = CPLGetThreadLocalConfigOption(key, nullptr)) old_ = old;
        CPLSetThreadLocalConfigOption(key, value);
    }
    ~ThreadConfig() { CPLSetThreadLocalConfigOption(key_, old_ ? old_->c_str() : nullptr); }
    ThreadConfig(const ThreadConfig&) = delete;
    ThreadConfig& operator=(const ThreadConfig&) = delete;

private:
    const char* key_;
    std::optional<std::string> old_;
};

/// Removes the temporary file (and any side-car GDAL might have made for it) unless committed.
struct TempFile {
    std::string path;
    bool committed = false;
    ~TempFile() {
        if (committed) return;
        std::error_code ec;
        fs::remove(path, ec);
        fs::remove(path + ".aux.xml", ec);
    }
};

std::string temp_name_for(const fs::path& target) {
    static std::atomic<unsigned> counter{0};
    const fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
    std::string name(1, '.');  // hidden: .NAME.tmp-PID-N
    name += target.filename().string();
    name += ".tmp-";
    name += std::to_string(::getpid());
    name += '-';
    name += std::to_string(counter++);
    return (dir / name).string();
}

struct DatasetCloser {
    void operator()(GDALDataset* d) const { GDALClose(GDALDataset::ToHandle(d)); }
};
using DatasetPtr = std::unique_ptr<GDALDataset, DatasetCloser>;

/// fsync of a file or folder; returns errno, 0 on success.
int sync_path(const std::string& p, bool directory) {
    const int fd = ::open(p.c_str(), directory ? (O_RDONLY | O_DIRECTORY) : O_RDONLY);
    if (fd < 0) return errno;
    const int rc = ::fsync(fd) == 0 ? 0 : errno;
    ::close(fd);
    return rc;
}

}  // namespace

void write_geotiff(const std::string& path, const GeoRaster& r) {
    validate(path, r);
    gdal_util::register_once();
    const fs::path target(path);
    if (target.filename().empty() || target.filename() == "." || target.filename() == "..")
        throw IoError(path, 0, "the output path names no file");

    ErrorCollector errors;
    auto fail = [&](const std::string& what) {
        throw IoError(path, 0,
                      what + (errors.failed() ? errors.text() : gdal_util::last_message()));
    };

    OGRSpatialReference srs;
    srs.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
    if (!r.crs_wkt.empty() && srs.importFromWkt(r.crs_wkt.c_str()) != OGRERR_NONE)
        fail("the CRS (crs_wkt) is not a WKT that GDAL can read");

    GDALDriver* driver = GetGDALDriverManager()->GetDriverByName("GTiff");
    if (!driver) fail("GDAL has no GTiff driver");

    CPLStringList options;
    options.SetNameValue("COMPRESS", "DEFLATE");
    options.SetNameValue("PREDICTOR", "3");  // floating-point predictor
    options.SetNameValue("INTERLEAVE", "BAND");
    options.SetNameValue("BIGTIFF", "IF_SAFER");
    if (r.cols > kTile && r.rows > kTile) {
        options.SetNameValue("TILED", "YES");
        options.SetNameValue("BLOCKXSIZE", std::to_string(kTile).c_str());
        options.SetNameValue("BLOCKYSIZE", std::to_string(kTile).c_str());
    }
    const int nbands = r.bands();
    const ThreadConfig no_pam("GDAL_PAM_ENABLED", "NO");  // everything goes into the TIFF

    TempFile tmp{temp_name_for(target)};
    {
        DatasetPtr ds(
            driver->Create(tmp.path.c_str(), r.cols, r.rows, nbands, GDT_Float32, options.List()));
        if (!ds) fail("cannot create the GeoTIFF");
        if (ds->SetMetadataItem("AREA_OR_POINT", r.area_or_point.c_str()) != CE_None)
            fail("cannot set AREA_OR_POINT");
        for (const auto& [k, v] : r.metadata)
            if (ds->SetMetadataItem(k.c_str(), v.c_str()) != CE_None)
                fail("cannot set metadata item " + k);
        std::array<double, 6> gt = r.geotransform;
        if (ds->SetGeoTransform(gt.data()) != CE_None) fail("cannot set the geotransform");
        if (!r.crs_wkt.empty() && ds->SetSpatialRef(&srs) != CE_None) fail("cannot set the CRS");
        for (int b = 0; b < nbands; ++b) {
            GDALRasterBand* band = ds->GetRasterBand(b + 1);
            band->SetDescription(r.band_names[std::size_t(b)].c_str());
            if (r.nodata && band->SetNoDataValue(double(*r.nodata)) != CE_None)
                fail("cannot set the nodata value of band " + std::to_string(b + 1));
        }
        if (ds->RasterIO(GF_Write, 0, 0, r.cols, r.rows, const_cast<float*>(r.data.data()), r.cols,
                         r.rows, GDT_Float32, nbands, nullptr, 0, 0, 0, nullptr) != CE_None)
            fail("cannot write the pixels");
        ds->FlushCache(true);
        if (errors.failed()) fail("cannot write the GeoTIFF");
    }  // closed here: the last blocks and the directory are written
    if (errors.failed()) fail("cannot finish the GeoTIFF");

    {  // re-open: the file must be a complete GeoTIFF of the expected shape
        DatasetPtr check(GDALDataset::FromHandle(GDALOpenEx(
            tmp.path.c_str(), GDAL_OF_RASTER | GDAL_OF_READONLY, nullptr, nullptr, nullptr)));
        if (!check) fail("the written GeoTIFF cannot be read back");
        if (check->GetRasterXSize() != r.cols || check->GetRasterYSize() != r.rows ||
            check->GetRasterCount() != nbands)
            fail("the written GeoTIFF reads back with another size or band count");
    }
    if (const int e = sync_path(tmp.path, false))
        throw IoError(path, 0,
                      "cannot flush the GeoTIFF to disk: " + std::string(std::strerror(e)));
    if (std::rename(tmp.path.c_str(), path.c_str()) != 0) {
        const int e = errno;
        throw IoError(path, 0,
                      "cannot replace the file with the written GeoTIFF (" + tmp.path +
                          "): " + std::strerror(e));
    }
    tmp.committed = true;
    // best effort: the rename itself on disk (the file is complete either way)
    sync_path(target.has_parent_path() ? target.parent_path().string() : ".", true);
}

GeoRaster read_geo_raster(const std::string& path) {
    gdal_util::register_once();
    ErrorCollector errors;
    auto fail = [&](const std::string& what) {
        throw IoError(path, 0,
                      what + (errors.failed() ? errors.text() : gdal_util::last_message()));
    };
    DatasetPtr ds(GDALDataset::FromHandle(
        GDALOpenEx(path.c_str(), GDAL_OF_RASTER | GDAL_OF_READONLY, nullptr, nullptr, nullptr)));
    if (!ds) fail("cannot read the raster");
    GeoRaster r;
    r.cols = ds->GetRasterXSize();
    r.rows = ds->GetRasterYSize();
    const int nbands = ds->GetRasterCount();
    if (nbands < 1) fail("the raster has no bands");
    r.geotransform = {0, 1, 0, 0, 0, 1};  // GDAL's default when the file has none
    ds->GetGeoTransform(r.geotransform.data());
    if (const char* wkt = ds->GetProjectionRef()) r.crs_wkt = wkt;
    if (const char* aop = ds->GetMetadataItem("AREA_OR_POINT")) r.area_or_point = aop;
    if (char** md = ds->GetMetadata())
        for (; *md; ++md) {
            const std::string item = *md;
            const auto eq = item.find('=');
            const std::string key = item.substr(0, eq);
            if (key == "AREA_OR_POINT") continue;
            r.metadata.emplace_back(key, eq == std::string::npos ? "" : item.substr(eq + 1));
        }
    for (int b = 1; b <= nbands; ++b) {
        GDALRasterBand* band = ds->GetRasterBand(b);
        r.band_names.emplace_back(band->GetDescription());
        int has = 0;
        const float nd = float(band->GetNoDataValue(&has));
        const std::optional<float> this_nodata = has ? std::optional<float>(nd) : std::nullopt;
        if (b == 1) {
            r.nodata = this_nodata;
        } else {
            const bool same = this_nodata.has_value() == r.nodata.has_value() &&
                              (!this_nodata || *this_nodata == *r.nodata ||
                               (std::isnan(*this_nodata) && std::isnan(*r.nodata)));
            if (!same)
                throw IoError(path, 0,
                              "band " + std::to_string(b) +
                                  " has another nodata value than band 1 (a GeoRaster "
                                  "has one for all bands)");
        }
    }
    r.data.resize(std::size_t(r.cols) * std::size_t(r.rows) * std::size_t(nbands));
    if (ds->RasterIO(GF_Read, 0, 0, r.cols, r.rows, r.data.data(), r.cols, r.rows, GDT_Float32,
                     nbands, nullptr, 0, 0, 0, nullptr) != CE_None)
        fail("cannot read the pixels");
    return r;
}

std::string crs_wkt_from_epsg(int epsg) {
    gdal_util::register_once();
    ErrorCollector errors;
    OGRSpatialReference srs;
    if (srs.importFromEPSG(epsg) != OGRERR_NONE)
        throw Error("unknown EPSG code " + std::to_string(epsg) +
                    (errors.failed() ? errors.text() : gdal_util::last_message()));
    char* wkt = nullptr;
    if (srs.exportToWkt(&wkt) != OGRERR_NONE || !wkt) {
        CPLFree(wkt);
        throw Error("cannot express EPSG:" + std::to_string(epsg) + " as WKT" + errors.text());
    }
    std::string s = wkt;
    CPLFree(wkt);
    return s;
}

}  // namespace ararat::io
