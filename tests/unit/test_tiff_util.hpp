#pragma once
// A minimal reader of the first IFD of a little-endian classic TIFF, for tests that check the
// tags a writer put in a file without going through GDAL (test_gdal_geotiff.cpp,
// test_gdal_valley.cpp).
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <map>
#include <string>
#include <vector>

#include "catch.hpp"

namespace tiff_test {

struct Tag {
    int type = 0;                ///< TIFF field type (2 ASCII, 3 SHORT, 4 LONG, 12 DOUBLE, ...)
    std::vector<double> values;  ///< numeric values (RATIONAL as num/den)
    std::string text;            ///< ASCII value, without the terminating NUL
};

inline std::string read_bytes(const std::string& path) {
    std::ifstream f(path, std::ios::binary);
    REQUIRE(f);
    return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

/// The tags of the first IFD, by tag number. REQUIREs a little-endian classic TIFF.
inline std::map<int, Tag> read_tiff_tags(const std::string& path) {
    const std::string b = read_bytes(path);
    REQUIRE(b.size() >= 8);
    REQUIRE(b.compare(0, 4, std::string("II*\0", 4)) == 0);
    auto u = [&](std::size_t off, int n) {
        REQUIRE(off + std::size_t(n) <= b.size());
        std::uint64_t v = 0;
        for (int i = n - 1; i >= 0; --i) v = (v << 8) | static_cast<unsigned char>(b[off + std::size_t(i)]);
        return v;
    };
    const std::size_t ifd = u(4, 4);
    const std::size_t n = u(ifd, 2);
    std::map<int, Tag> tags;
    for (std::size_t e = 0; e < n; ++e) {
        const std::size_t at = ifd + 2 + 12 * e;
        Tag t;
        const int id = int(u(at, 2));
        t.type = int(u(at + 2, 2));
        const std::size_t count = u(at + 4, 4);
        const int size = t.type == 3 || t.type == 8 ? 2 : t.type == 4 || t.type == 9 || t.type == 11 ? 4
                         : t.type == 5 || t.type == 10 || t.type == 12                              ? 8
                                                                                                    : 1;
        const std::size_t off = count * std::size_t(size) <= 4 ? at + 8 : u(at + 8, 4);
        for (std::size_t i = 0; i < count; ++i) {
            const std::size_t p = off + i * std::size_t(size);
            switch (t.type) {
                case 2: t.text += b[p]; break;
                case 3: case 4: case 1: case 7: t.values.push_back(double(u(p, size))); break;
                case 8: t.values.push_back(double(std::int16_t(u(p, 2)))); break;
                case 9: t.values.push_back(double(std::int32_t(u(p, 4)))); break;
                case 5: t.values.push_back(double(u(p, 4)) / double(u(p + 4, 4))); break;
                case 11: { const std::uint32_t w = std::uint32_t(u(p, 4)); float f; std::memcpy(&f, &w, 4); t.values.push_back(f); break; }
                case 12: { const std::uint64_t w = u(p, 8); double d; std::memcpy(&d, &w, 8); t.values.push_back(d); break; }
                default: break;
            }
        }
        if (!t.text.empty() && t.text.back() == '\0') t.text.pop_back();
        tags[id] = t;
    }
    return tags;
}

}  // namespace tiff_test
