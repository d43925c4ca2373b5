#pragma once
// Internal to ararat::scene_io: a line/token scanner over string_view, strict number parsing
// (std::from_chars: whole token, finite), file reading and path resolution, "did you mean".
#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "ararat/core/error.hpp"

namespace ararat::io::detail {

inline bool is_blank(char c) {
    return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v';
}

/// Splits text into lines ('\n'; a trailing '\r' is dropped); counts 1-based line numbers.
/// A UTF-8 byte-order mark at the start (Windows exports) is skipped.
class LineScanner {
public:
    explicit LineScanner(std::string_view text) : text_(text) {
        if (text_.substr(0, 3) == "\xEF\xBB\xBF") pos_ = 3;
    }
    bool next(std::string_view& line) {
        if (pos_ >= text_.size()) return false;
        const char* b = text_.data() + pos_;
        const void* nl = std::memchr(b, '\n', text_.size() - pos_);
        std::size_t len = nl ? std::size_t(static_cast<const char*>(nl) - b) : text_.size() - pos_;
        pos_ += len + (nl ? 1 : 0);
        ++line_;
        if (len > 0 && b[len - 1] == '\r') --len;
        line = std::string_view(b, len);
        return true;
    }
    std::uint32_t line_number() const { return line_; }

private:
    std::string_view text_;
    std::size_t pos_ = 0;
    std::uint32_t line_ = 0;
};

/// Whitespace-separated tokens of one statement (comments already removed).
struct Tokens {
    std::string_view rest;
    bool next(std::string_view& tok) {
        std::size_t i = 0;
        const std::size_t n = rest.size();
        while (i < n && is_blank(rest[i])) ++i;
        if (i == n) {
            rest = {};
            return false;
        }
        std::size_t j = i;
        while (j < n && !is_blank(rest[j])) ++j;
        tok = rest.substr(i, j - i);
        rest = rest.substr(j);
        return true;
    }
    bool empty() const {
        for (char c : rest)
            if (!is_blank(c)) return false;
        return true;
    }
    /// Number of remaining tokens (scans; used only for error messages and variable arity).
    std::size_t count() const {
        Tokens t{rest};
        std::string_view s;
        std::size_t k = 0;
        while (t.next(s)) ++k;
        return k;
    }
};

/// The text before the first '#' (the whole text if none).
inline std::string_view strip_comment(std::string_view s) {
    const std::size_t h = s.find('#');
    return h == std::string_view::npos ? s : s.substr(0, h);
}

/// Whole-token decimal floating-point number (a leading '+' allowed); false otherwise.
/// Non-finite values (inf, nan, overflow) are rejected.
inline bool parse_double(std::string_view t, double& out) {
    if (!t.empty() && t[0] == '+') t.remove_prefix(1);
    if (t.empty()) return false;
    const char* e = t.data() + t.size();
    const auto r = std::from_chars(t.data(), e, out, std::chars_format::general);
    return r.ec == std::errc() && r.ptr == e && std::isfinite(out);
}

/// Whole-token integer (leading '+' allowed). false on junk or overflow.
inline bool parse_int(std::string_view t, std::int64_t& out) {
    if (!t.empty() && t[0] == '+') t.remove_prefix(1);
    if (t.empty()) return false;
    const char* e = t.data() + t.size();
    const auto r = std::from_chars(t.data(), e, out);
    return r.ec == std::errc() && r.ptr == e;
}

/// Printable form of a token for messages (truncated, control bytes escaped).
inline std::string show(std::string_view t) {
    std::string s;
    const std::size_t n = std::min<std::size_t>(t.size(), 60);
    for (std::size_t i = 0; i < n; ++i) {
        const unsigned char c = static_cast<unsigned char>(t[i]);
        if (c < 0x20 || c == 0x7f) {
            static const char* hex = "0123456789abcdef";
            s += "\\x";
            s += hex[c >> 4];
            s += hex[c & 15];
        } else {
            s += char(c);
        }
    }
    if (t.size() > n) s += "...";
    return "'" + s + "'";
}

/// Levenshtein distance, capped (returns cap + 1 when larger).
inline std::size_t edit_distance(std::string_view a, std::string_view b, std::size_t cap = 3) {
    if (a.size() > b.size() + cap || b.size() > a.size() + cap) return cap + 1;
    std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
    for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
    for (std::size_t i = 1; i <= a.size(); ++i) {
        cur[0] = i;
        for (std::size_t j = 1; j <= b.size(); ++j) {
            const std::size_t sub = prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1);
            cur[j] = std::min({sub, prev[j] + 1, cur[j - 1] + 1});
        }
        std::swap(prev, cur);
    }
    return std::min(prev[b.size()], cap + 1);
}

/// " (did you mean 'x'?)" for the closest candidate within a small edit distance (or a
/// case-insensitive match), else "".
template <class Range>
std::string did_you_mean(std::string_view word, const Range& candidates) {
    if (word.size() > 64) return {};
    std::string best;
    std::size_t best_d = 99;
    auto lower = [](std::string_view s) {
        std::string r(s);
        for (char& c : r) c = char(std::tolower(static_cast<unsigned char>(c)));
        return r;
    };
    const std::string lw = lower(word);
    for (const auto& c : candidates) {
        const std::string_view cv(c);
        std::size_t d = lower(cv) == lw ? 0 : edit_distance(word, cv, 2);
        const std::size_t limit = cv.size() <= 3 ? 1 : 2;
        if (d <= limit && d < best_d) {
            best_d = d;
            best = std::string(cv);
        }
    }
    return best.empty() ? std::string() : " (did you mean '" + best + "'?)";
}

namespace fs = std::filesystem;

/// Directory part of a path ("" for a bare file name).
inline std::string folder_of(const std::string& path) {
    return fs::path(path).parent_path().string();
}

/// A readable regular file's path: `name` if absolute, else the first of `bases` (a base ""
/// means the current directory) under which it exists. Empty if none.
inline std::string resolve_file(std::string_view name, const std::vector<std::string>& bases,
                                std::string* tried = nullptr) {
    const fs::path p{std::string(name)};
    std::error_code ec;
    auto ok = [&](const fs::path& q) { return fs::is_regular_file(q, ec); };
    if (p.is_absolute()) {
        if (tried) *tried = p.string();
        return ok(p) ? p.lexically_normal().string() : std::string();
    }
    std::string list;
    for (const std::string& b : bases) {
        const fs::path q = b.empty() ? p : fs::path(b) / p;
        if (!list.empty()) list += ", ";
        list += q.string();
        if (ok(q)) return q.lexically_normal().string();
    }
    if (tried) *tried = list;
    return {};
}

/// Whole file contents. Throws IoError(err_file, err_line, ...) if it cannot be read.
inline std::string read_whole_file(const std::string& path, const std::string& err_file,
                                   int err_line) {
    std::error_code ec;
    if (!fs::is_regular_file(path, ec))
        throw IoError(err_file, err_line, "cannot open '" + path + "': not a readable file");
    // procfs/sysfs/devfs entries look like regular files but may block or never end
    const std::string canon = fs::weakly_canonical(path, ec).string();
    for (const char* special : {"/proc/", "/sys/", "/dev/"})
        if (canon.rfind(special, 0) == 0)
            throw IoError(err_file, err_line,
                          "refusing to read '" + path + "': not a scene or data file");
    std::ifstream in(path, std::ios::binary);
    if (!in) throw IoError(err_file, err_line, "cannot open '" + path + "'");
    std::string s;
    in.seekg(0, std::ios::end);
    const auto size = in.tellg();
    if (size > 0) {
        s.resize(std::size_t(size));
        in.seekg(0);
        in.read(s.data(), size);
        s.resize(std::size_t(in.gcount()));
    } else {  // size unknown (e.g. /proc): read in chunks
        in.clear();
        in.seekg(0);
        char buf[65536];
        while (in.read(buf, sizeof buf) || in.gcount() > 0) s.append(buf, std::size_t(in.gcount()));
    }
    if (in.bad()) throw IoError(err_file, err_line, "error reading '" + path + "'");
    return s;
}

/// Throws ParseError at the line of the first NUL byte: text files never contain one.
inline void reject_binary(std::string_view text, const std::string& display) {
    const void* z = std::memchr(text.data(), '\0', text.size());
    if (!z) return;
    const std::size_t at = std::size_t(static_cast<const char*>(z) - text.data());
    const auto line = 1 + std::count(text.begin(), text.begin() + std::ptrdiff_t(at), '\n');
    throw ParseError(display, int(line), "binary data (NUL byte): not a text file");
}

}  // namespace ararat::io::detail
