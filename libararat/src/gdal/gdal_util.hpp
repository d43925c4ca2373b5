#pragma once
// Private to the GDAL adapter (libararat/src/gdal): driver registration and GDAL's error text,
// shared by dem_source.cpp and geotiff_writer.cpp.
#include <cpl_error.h>
#include <gdal_priv.h>

#include <mutex>
#include <string>

namespace ararat::io::gdal_util {

/// Registers GDAL's drivers once per process, and silences GDAL's printing: its errors are
/// reported through IoError by the callers.
inline void register_once() {
    static std::once_flag once;
    std::call_once(once, [] {
        GDALAllRegister();
        CPLSetErrorHandler(CPLQuietErrorHandler);
    });
}

/// ": <GDAL's last error message>" on this thread, or "" if there is none.
inline std::string last_message() {
    const char* m = CPLGetLastErrorMsg();
    return m && *m ? std::string(": ") + m : std::string();
}

}  // namespace ararat::io::gdal_util
