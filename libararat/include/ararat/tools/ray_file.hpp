#pragma once
/// \file
/// The benchmark ray and hit files (the file interface of `ararat bench`), little-endian:
/// char[8] magic ("CBRAYS1\0" or "CBHITS1\0"), uint32 version = 1, uint32 query (0 closest,
/// 1 occlusion), uint64 count; then per ray float32 ox oy oz tnear dx dy dz tfar (file
/// coordinates), or per hit float32 t, uint32 prim (0xFFFFFFFF = miss), float32 u, v.
/// One implementation for `ararat bench`, `ararat render --dump-rays` and the Embree yardstick.
#include <cstdint>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "ararat/core/error.hpp"

namespace ararat::tools {

struct FileRay {
    float ox, oy, oz, tnear, dx, dy, dz, tfar;
};
static_assert(sizeof(FileRay) == 32);
struct FileHit {
    float t;
    std::uint32_t prim;
    float u, v;
};
static_assert(sizeof(FileHit) == 16);

namespace detail {
template <class T>
void write_records(const std::string& path, const char (&magic)[8], std::uint32_t query, const std::vector<T>& v) {
    std::ofstream os(path, std::ios::binary);
    if (!os) throw IoError(path, 0, "cannot write");
    const std::uint32_t version = 1;
    const std::uint64_t count = v.size();
    os.write(magic, 8);
    os.write(reinterpret_cast<const char*>(&version), 4);
    os.write(reinterpret_cast<const char*>(&query), 4);
    os.write(reinterpret_cast<const char*>(&count), 8);
    os.write(reinterpret_cast<const char*>(v.data()), std::streamsize(v.size() * sizeof(T)));
    if (!os) throw IoError(path, 0, "write failed");
}
}  // namespace detail

inline void write_ray_file(const std::string& path, std::uint32_t query, const std::vector<FileRay>& rays) {
    detail::write_records(path, "CBRAYS1", query, rays);
}
inline void write_hit_file(const std::string& path, std::uint32_t query, const std::vector<FileHit>& hits) {
    detail::write_records(path, "CBHITS1", query, hits);
}

/// Reads a ray file; false if it does not exist, IoError if it is not a valid CBRAYS1 v1 file.
inline bool read_ray_file(const std::string& path, std::uint32_t& query, std::vector<FileRay>& rays) {
    std::ifstream is(path, std::ios::binary);
    if (!is) return false;
    char m[8];
    std::uint32_t version = 0;
    std::uint64_t count = 0;
    is.read(m, 8);
    is.read(reinterpret_cast<char*>(&version), 4);
    is.read(reinterpret_cast<char*>(&query), 4);
    is.read(reinterpret_cast<char*>(&count), 8);
    if (!is || std::memcmp(m, "CBRAYS1", 8) != 0 || version != 1 || query > 1)
        throw IoError(path, 0, "not a CBRAYS1 version 1 ray file");
    if (count > (std::uint64_t(1) << 34)) throw IoError(path, 0, "implausible ray count");
    rays.resize(count);
    is.read(reinterpret_cast<char*>(rays.data()), std::streamsize(count * sizeof(FileRay)));
    if (!is) throw IoError(path, 0, "truncated ray file");
    return true;
}

}  // namespace ararat::tools
