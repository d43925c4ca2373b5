#include "spectra_files.hpp"

#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>

#include "ararat/core/error.hpp"

namespace ararat::io {
namespace {

std::vector<std::string> fields(const std::string& line) {
    std::vector<std::string> out;
    std::string cur;
    for (char c : line) {
        if (c == '#') break;
        if (c == ',' || c == ' ' || c == '\t' || c == '\r' || c == ';') {
            if (!cur.empty()) out.push_back(cur), cur.clear();
        } else {
            cur += c;
        }
    }
    if (!cur.empty()) out.push_back(cur);
    return out;
}

bool to_double(const std::string& s, double& v) {
    const char* e = s.data() + s.size();
    auto r = std::from_chars(s.data(), e, v);
    return r.ec == std::errc() && r.ptr == e && std::isfinite(v);
}

std::ifstream open(const std::string& path) {
    std::ifstream in(path);
    if (!in) throw IoError(path, 0, "cannot open file");
    return in;
}

}  // namespace

Tabulated read_spectrum_file(const std::string& path) {
    std::ifstream in = open(path);
    Tabulated t;
    std::string line;
    int n = 0;
    while (std::getline(in, line)) {
        ++n;
        const auto f = fields(line);
        if (f.empty()) continue;
        double x, y;
        if (f.size() < 2 || !to_double(f[0], x) || !to_double(f[1], y))
            throw ParseError(path, n, "expected 'wavelength_nm value'");
        if (!t.x.empty() && !(x > t.x.back())) throw ParseError(path, n, "wavelengths must increase");
        if (y < 0) throw ParseError(path, n, "negative value");
        t.x.push_back(x);
        t.y.push_back(y);
    }
    if (t.x.empty()) throw ParseError(path, n, "no data rows");
    return t;
}

WavebandSet read_rsr_file(const std::string& path) {
    std::ifstream in = open(path);
    WavebandSet set;
    std::vector<std::string> names;
    std::string line;
    int n = 0;
    std::size_t columns = 0;
    while (std::getline(in, line)) {
        ++n;
        const auto f = fields(line);
        if (f.empty()) continue;
        double x;
        if (!to_double(f[0], x)) {
            if (columns || !names.empty()) throw ParseError(path, n, "expected numbers");
            names.assign(f.begin() + 1, f.end());  // header row
            continue;
        }
        if (!columns) {
            columns = f.size();
            if (columns < 2) throw ParseError(path, n, "expected wavelength_nm and at least one band column");
            if (columns - 1 > kMaxBands) throw ParseError(path, n, "more than " + std::to_string(kMaxBands) + " bands");
            set.bands.resize(columns - 1);
            for (std::size_t b = 0; b + 1 < columns; ++b)
                set.bands[b].name = b < names.size() ? names[b] : "band" + std::to_string(b + 1);
        }
        if (f.size() != columns) throw ParseError(path, n, "expected " + std::to_string(columns) + " columns");
        for (std::size_t b = 0; b + 1 < columns; ++b) {
            double v;
            if (!to_double(f[b + 1], v)) throw ParseError(path, n, "bad number '" + f[b + 1] + "'");
            auto& w = set.bands[b];
            if (!w.rsr.x.empty() && !(x > w.rsr.x.back())) throw ParseError(path, n, "wavelengths must increase");
            w.rsr.x.push_back(x);
            w.rsr.y.push_back(v);
        }
    }
    if (set.bands.empty()) throw ParseError(path, n, "no data rows");
    for (auto& b : set.bands) b.finalize(path);
    return set;
}

}  // namespace ararat::io
