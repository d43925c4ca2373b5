// HIPL (HIPS-1) images: the header as UCL's libhipl and librat write it, the pixel data in
// either byte order (docs/hipl.md). Standard library only: this file is the ararat_hipl target,
// built with or without OpenImageIO.
#include "ararat/image/hipl.hpp"

#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <limits>
#include <sstream>
#include <string_view>
#include <system_error>
#include <utility>

#include "ararat/core/error.hpp"

namespace ararat::image {
namespace {

namespace fs = std::filesystem;

/// A header that has not ended after this many bytes is refused (real ones are < 4 KiB).
constexpr std::size_t kMaxHeaderBytes = std::size_t(16) << 20;
/// Float and double values whose nonzero magnitude is outside [kLow, kHigh] are implausible.
constexpr double kLow = 1e-20, kHigh = 1e20;

const char* format_name(int pf) {
    switch (pf) {
        case kHiplByte:
            return "byte";
        case kHiplShort:
            return "short";
        case kHiplInt:
            return "int";
        case kHiplFloat:
            return "float";
        case kHiplDouble:
            return "double";
        default:
            return "unsupported";
    }
}

const char* order_name(ByteOrder o) {
    return o == ByteOrder::little ? "little-endian" : "big-endian";
}

/// Header text for a message: at most 40 characters, control bytes as \xNN, in quotes.
std::string shown(std::string_view s) {
    std::string q = "'";
    const std::size_t n = std::min<std::size_t>(s.size(), 40);
    for (std::size_t i = 0; i < n; ++i) {
        const auto c = static_cast<unsigned char>(s[i]);
        if (c >= 0x20 && c < 0x7f) {
            q += char(c);
        } else {
            static const char* hex = "0123456789abcdef";
            q.append("\\x").append(1, hex[c >> 4]).append(1, hex[c & 15]);
        }
    }
    if (s.size() > n) q += "...";
    return q + "'";
}

bool ends_with_continuation(std::string_view line) { return line.ends_with("|\\"); }

/// Reads the header lines from a stream buffer, counting lines and bytes.
class HeaderReader {
public:
    HeaderReader(std::streambuf& sb, const std::string& path) : sb_(sb), path_(path) {}

    /// The next line without its '\n'. `what` names it in the truncation message.
    std::string line(const std::string& what) {
        ++line_;
        const bool started = std::exchange(in_line_, false);
        std::string s;
        for (;;) {
            const int c = sb_.sbumpc();
            if (c == std::char_traits<char>::eof())
                throw IoError(path_, line_,
                              std::string("truncated header: the file ends ") +
                                  (s.empty() && !started ? "before " : "in ") + what);
            if (++consumed_ > kMaxHeaderBytes)
                throw IoError(
                    path_, line_,
                    "header longer than 16 MiB without its end line '.': not a HIPS header");
            if (c == '\n') return s;
            s += char(c);
        }
    }
    /// Up to n bytes, not a line (the magic at the start of the first line).
    std::string take(std::size_t n) {
        std::string s;
        while (s.size() < n) {
            const int c = sb_.sbumpc();
            if (c == std::char_traits<char>::eof()) break;
            ++consumed_;
            s += char(c);
        }
        in_line_ = !s.empty();
        return s;
    }
    std::size_t consumed() const { return consumed_; }

private:
    std::streambuf& sb_;
    const std::string& path_;
    int line_ = 0;
    std::size_t consumed_ = 0;
    bool in_line_ = false;  ///< take() read the start of the next line
};

int parse_int(const std::string& text, const std::string& path, int line, const char* field) {
    std::string_view s = text;
    while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
    while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r'))
        s.remove_suffix(1);
    if (s.size() > 1 && s.front() == '+' && s[1] >= '0' && s[1] <= '9') s.remove_prefix(1);
    long long v = 0;
    const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    if (s.empty() || ec != std::errc() || end != s.data() + s.size() ||
        v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max())
        throw IoError(path, line,
                      std::string(field) + ": expected an integer, found " + shown(text));
    return int(v);
}

struct ParsedHeader {
    HiplImage image;  ///< values empty
    std::size_t data_offset = 0;
};

ParsedHeader parse_header(std::streambuf& sb, const std::string& path) {
    HeaderReader r(sb, path);
    ParsedHeader h;
    HiplImage& im = h.image;
    // Line 1: the magic and orig_name ("HIPS " + orig_name); "HIPS" alone is the HIPS-2 magic.
    {
        if (r.take(4) != "HIPS")
            throw IoError(path, 0, "not a HIPS file (it does not start with \"HIPS\")");
        const std::string first = "HIPS" + r.line("the first line (1)");
        if (first == "HIPS" || first == "HIPS\r")
            throw IoError(path, 1,
                          "HIPS-2 header (\"HIPS\" alone on the first line) is not supported; "
                          "only the HIPS-1 header that librat writes");
        im.orig_name = first.substr(first.compare(0, 5, "HIPS ") == 0 ? 5 : 4);
    }
    // Lines 2 to 9: one field each (line N is field N).
    const auto integer = [&](const char* field, int line) {
        const std::string text =
            r.line("the " + std::string(field) + " line (" + std::to_string(line) + ")");
        return parse_int(text, path, line, field);
    };
    im.seq_name = r.line("the seq_name line (2)");
    im.frames = integer("num_frame", 3);
    im.orig_date = r.line("the orig_date line (4)");
    im.rows = integer("rows", 5);
    im.cols = integer("cols", 6);
    im.bits_per_pixel = integer("bits_per_pixel", 7);
    const int packing = integer("bit_packing", 8);
    im.pixel_format = integer("pixel_format", 9);
    if (im.frames < 1)
        throw IoError(path, 3, "num_frame must be at least 1, found " + std::to_string(im.frames));
    if (im.rows < 1)
        throw IoError(path, 5, "rows must be at least 1, found " + std::to_string(im.rows));
    if (im.cols < 1)
        throw IoError(path, 6, "cols must be at least 1, found " + std::to_string(im.cols));
    const int bytes = hipl_pixel_bytes(im.pixel_format);
    if (bytes == 0)
        throw IoError(path, 9,
                      "unsupported pixel format " + std::to_string(im.pixel_format) +
                          " (supported: 0 byte, 1 short, 2 int, 3 float, 5 double)");
    if (packing != 0)
        throw IoError(path, 8,
                      "bit packing is not supported (bit_packing " + std::to_string(packing) + ")");
    const int width = 8 * bytes;
    const bool is_real = im.pixel_format == kHiplFloat || im.pixel_format == kHiplDouble;
    if (is_real ? im.bits_per_pixel != width : (im.bits_per_pixel < 1 || im.bits_per_pixel > width))
        throw IoError(path, 7,
                      "bits_per_pixel " + std::to_string(im.bits_per_pixel) +
                          " does not fit pixel format " + std::to_string(im.pixel_format) + " (" +
                          format_name(im.pixel_format) + ", " + (is_real ? "" : "1 to ") +
                          std::to_string(width) + " bits)");
    // The history: lines ending in "|\" continue it.
    for (bool first = true;; first = false) {
        const std::string l = r.line("the sequence history (no end line '.')");
        if (!first) im.history += '\n';
        im.history += l;
        if (!ends_with_continuation(l)) break;
    }
    // The description, up to a line holding a single '.'; the NULs before its last newline pad
    // the header to a multiple of 4 bytes.
    std::string desc;
    for (;;) {
        const std::string l = r.line("the description (no end line '.')");
        if (l == "." || l == ".\r") break;
        desc += l;
        desc += '\n';
    }
    if (!desc.empty()) desc.pop_back();
    while (!desc.empty() && desc.back() == '\0') desc.pop_back();
    im.description = std::move(desc);
    h.data_offset = r.consumed();
    return h;
}

void require_regular_file(const std::string& path) {
    std::error_code ec;
    if (!fs::exists(path, ec)) throw IoError(path, 0, "cannot open file: no such file");
    if (!fs::is_regular_file(path, ec)) throw IoError(path, 0, "cannot read: not a regular file");
}

template <class U>
U load(const unsigned char* p, bool big) {
    U v = 0;
    for (std::size_t k = 0; k < sizeof(U); ++k) {
        const std::size_t shift = 8 * (big ? sizeof(U) - 1 - k : k);
        v |= U(p[k]) << shift;
    }
    return v;
}

template <class U>
bool is_palindrome(const unsigned char* p) {
    for (std::size_t k = 0; k < sizeof(U) / 2; ++k)
        if (p[k] != p[sizeof(U) - 1 - k]) return false;
    return true;
}

double decode(const unsigned char* p, int pf, bool big) {
    switch (pf) {
        case kHiplByte:
            return double(p[0]);
        case kHiplShort:
            return double(static_cast<std::int16_t>(load<std::uint16_t>(p, big)));
        case kHiplInt:
            return double(static_cast<std::int32_t>(load<std::uint32_t>(p, big)));
        case kHiplFloat:
            return double(std::bit_cast<float>(load<std::uint32_t>(p, big)));
        default:
            return std::bit_cast<double>(load<std::uint64_t>(p, big));
    }
}

bool implausible(double x, double largest) {
    if (!std::isfinite(x)) return true;
    const double a = std::fabs(x);
    if (a == 0 || a == largest) return false;  // the largest finite value: a common no-data marker
    return a < kLow || a > kHigh;
}

/// What one byte order makes of the data.
struct OrderStats {
    std::size_t implausible = 0;  ///< float, double: values NaN, infinite or beyond 1e-20..1e20
    double log_sum = 0;           ///< float, double: sum of |log2 |x||; integers: of log2(1 + |v|)
    std::size_t log_count = 0;    ///< the values in log_sum (float, double: finite, nonzero)
    double mean_log() const { return log_count ? log_sum / double(log_count) : 0.0; }
};

std::string number(double v) {
    std::ostringstream s;
    s << std::setprecision(17) << v;
    return s.str();
}

std::string fixed1(double v) {
    std::ostringstream s;
    s << std::fixed << std::setprecision(1) << v;
    return s.str();
}

ByteOrder other(ByteOrder o) { return o == ByteOrder::big ? ByteOrder::little : ByteOrder::big; }

/// Decides the byte order of the pixel data (docs/hipl.md) and describes the decision in `note`.
ByteOrder decide_order(const std::string& path, const unsigned char* data, std::size_t n, int pf,
                       ByteOrder hint, std::string& note) {
    if (pf == kHiplByte) {
        note = "byte data: no byte order";
        return ByteOrder::automatic;
    }
    const std::size_t bytes = std::size_t(hipl_pixel_bytes(pf));
    const bool real = pf == kHiplFloat || pf == kHiplDouble;
    const double largest = pf == kHiplFloat ? double(std::numeric_limits<float>::max())
                                            : std::numeric_limits<double>::max();
    OrderStats st[2];  // [0] big-endian, [1] little-endian
    bool same = true;
    for (std::size_t i = 0; i < n; ++i) {
        const unsigned char* p = data + i * bytes;
        if (same)
            same = bytes == 2   ? is_palindrome<std::uint16_t>(p)
                   : bytes == 4 ? is_palindrome<std::uint32_t>(p)
                                : is_palindrome<std::uint64_t>(p);
        for (int o = 0; o < 2; ++o) {
            const double v = decode(p, pf, o == 0);
            OrderStats& s = st[o];
            if (!real) {
                s.log_sum += std::log2(1.0 + std::fabs(v));
                ++s.log_count;
                continue;
            }
            if (implausible(v, largest)) ++s.implausible;
            if (std::isfinite(v) && v != 0) {
                s.log_sum += std::fabs(std::log2(std::fabs(v)));
                ++s.log_count;
            }
        }
    }
    const auto at = [&](ByteOrder o) -> const OrderStats& {
        return st[o == ByteOrder::big ? 0 : 1];
    };
    const std::string total = std::to_string(n);
    if (hint != ByteOrder::automatic) {
        note = std::string(order_name(hint)) + " (as asked)";
        if (real && at(other(hint)).implausible < at(hint).implausible)
            note += "; " + std::string(order_name(other(hint))) +
                    " would give fewer implausible values (" +
                    std::to_string(at(other(hint)).implausible) + " vs " +
                    std::to_string(at(hint).implausible) + " of " + total + ")";
        return hint;
    }
    if (same) {
        note = "big-endian assumed: the data read the same in both byte orders";
        return ByteOrder::big;
    }
    const std::size_t ib = st[0].implausible, il = st[1].implausible;
    if (real && 2 * std::min(ib, il) > n)
        throw IoError(path, 0,
                      std::string("pixel data: ") + format_name(pf) +
                          " values implausible in both byte orders (" + std::to_string(ib) +
                          " of " + total + " big-endian, " + std::to_string(il) +
                          " little-endian are NaN, infinite or of magnitude outside "
                          "1e-20..1e20); give the byte order");
    if (real && ib != il) {
        const ByteOrder c = il < ib ? ByteOrder::little : ByteOrder::big;
        note = std::string(order_name(c)) +
               ", decided from the values: " + std::to_string(at(c).implausible) + " of " + total +
               " implausible " + order_name(c) + ", " + std::to_string(at(other(c)).implausible) +
               " " + order_name(other(c)) +
               " (NaN, infinite, or nonzero magnitude outside 1e-20..1e20)";
        return c;
    }
    const double mb = st[0].mean_log(), ml = st[1].mean_log();
    if (mb == ml) {
        note =
            "big-endian assumed: the values are as plausible in both byte orders (give the "
            "byte order)";
        return ByteOrder::big;
    }
    const ByteOrder c = ml < mb ? ByteOrder::little : ByteOrder::big;
    note =
        std::string(order_name(c)) + ", decided from the values: " +
        (real ? "both orders give " + std::to_string(ib) + " of " + total +
                    " implausible; the values are nearer 1 " + order_name(c) + " (mean |log2 x| " +
                    fixed1(at(c).mean_log()) + " vs " + fixed1(at(other(c)).mean_log()) + ")"
              : "smaller magnitudes " + std::string(order_name(c)) + " (mean log2(1+|v|) " +
                    fixed1(at(c).mean_log()) + " vs " + fixed1(at(other(c)).mean_log()) + ")");
    return c;
}

/// The integer range of a pixel format, for the writer's checks.
void integer_range(int pf, double& lo, double& hi) {
    switch (pf) {
        case kHiplByte:
            lo = 0, hi = 255;
            break;
        case kHiplShort:
            lo = -32768, hi = 32767;
            break;
        default:
            lo = -2147483648.0, hi = 2147483647.0;
            break;
    }
}

void store(unsigned char* p, std::uint64_t v, std::size_t bytes, bool big) {
    for (std::size_t k = 0; k < bytes; ++k) {
        const std::size_t shift = 8 * (big ? bytes - 1 - k : k);
        p[k] = static_cast<unsigned char>(v >> shift);
    }
}

void check_text(const std::string& path, const std::string& text, const char* field,
                bool one_line) {
    if (text.find('\0') != std::string::npos)
        throw IoError(path, 0, std::string(field) + " contains a NUL byte");
    if (one_line && text.find('\n') != std::string::npos)
        throw IoError(path, 0,
                      std::string(field) + " contains a newline (it is a one-line header field)");
}

}  // namespace

HiplImage read_hipl_header(const std::string& path) {
    require_regular_file(path);
    std::ifstream in(path, std::ios::binary);
    if (!in) throw IoError(path, 0, "cannot open file");
    return parse_header(*in.rdbuf(), path).image;
}

HiplImage read_hipl(const std::string& path, ByteOrder hint) {
    require_regular_file(path);
    std::ifstream in(path, std::ios::binary);
    if (!in) throw IoError(path, 0, "cannot open file");
    ParsedHeader h = parse_header(*in.rdbuf(), path);
    HiplImage& im = h.image;
    std::error_code ec;
    const std::uintmax_t size = fs::file_size(path, ec);
    if (ec) throw IoError(path, 0, "cannot read the file size: " + ec.message());
    const std::uint64_t available = size > h.data_offset ? std::uint64_t(size - h.data_offset) : 0;
    const std::uint64_t bytes = std::uint64_t(hipl_pixel_bytes(im.pixel_format));
    const std::uint64_t per_frame = std::uint64_t(im.rows) * std::uint64_t(im.cols);  // < 2^62
    std::uint64_t count = 0, expected = 0;
    const bool overflow = __builtin_mul_overflow(per_frame, std::uint64_t(im.frames), &count) ||
                          __builtin_mul_overflow(count, bytes, &expected);
    if (overflow || expected > available)
        throw IoError(path, 0,
                      "pixel data too short: expected " + std::to_string(im.frames) + " x " +
                          std::to_string(im.rows) + " x " + std::to_string(im.cols) + " x " +
                          std::to_string(bytes) + " = " +
                          (overflow ? std::string("more than 2^64") : std::to_string(expected)) +
                          " bytes after the " + std::to_string(h.data_offset) +
                          "-byte header, found " + std::to_string(available));
    std::vector<unsigned char> data(static_cast<std::size_t>(expected));
    in.read(reinterpret_cast<char*>(data.data()), std::streamsize(expected));
    if (std::uint64_t(in.gcount()) != expected)
        throw IoError(path, 0,
                      "pixel data too short: expected " + std::to_string(expected) +
                          " bytes, read " + std::to_string(in.gcount()));
    const ByteOrder order = decide_order(path, data.data(), std::size_t(count), im.pixel_format,
                                         hint, im.byte_order_note);
    im.byte_order = order;
    const bool big = order != ByteOrder::little;
    im.values.resize(std::size_t(count));
    for (std::size_t i = 0; i < im.values.size(); ++i)
        im.values[i] = decode(data.data() + i * bytes, im.pixel_format, big);
    return im;
}

void write_hipl(const std::string& path, const HiplImage& im, ByteOrder order) {
    if (order == ByteOrder::automatic)
        throw IoError(path, 0, "write_hipl: the byte order must be big or little");
    const int bytes = hipl_pixel_bytes(im.pixel_format);
    if (bytes == 0)
        throw IoError(path, 0,
                      "unsupported pixel format " + std::to_string(im.pixel_format) +
                          " (supported: 0 byte, 1 short, 2 int, 3 float, 5 double)");
    std::size_t count = 0;
    if (im.frames < 1 || im.rows < 1 || im.cols < 1 ||
        __builtin_mul_overflow(std::size_t(im.frames) * std::size_t(im.rows), std::size_t(im.cols),
                               &count) ||
        im.values.size() != count)
        throw IoError(path, 0,
                      "image has inconsistent size (" + std::to_string(im.frames) + " frames x " +
                          std::to_string(im.rows) + " rows x " + std::to_string(im.cols) +
                          " cols, " + std::to_string(im.values.size()) + " values)");
    const int width = 8 * bytes;
    const bool is_real = im.pixel_format == kHiplFloat || im.pixel_format == kHiplDouble;
    const int bits = im.bits_per_pixel == 0 ? width : im.bits_per_pixel;
    if (is_real ? bits != width : (bits < 1 || bits > width))
        throw IoError(path, 0,
                      "bits_per_pixel " + std::to_string(bits) + " does not fit pixel format " +
                          std::to_string(im.pixel_format) + " (" + format_name(im.pixel_format) +
                          ")");
    check_text(path, im.orig_name, "orig_name", true);
    check_text(path, im.seq_name, "seq_name", true);
    check_text(path, im.orig_date, "orig_date", true);
    check_text(path, im.history, "history", false);
    check_text(path, im.description, "description", false);
    for (std::size_t start = 0;;) {
        const std::size_t nl = im.history.find('\n', start);
        const std::string_view l = std::string_view(im.history).substr(start, nl - start);
        if (nl != std::string::npos && !ends_with_continuation(l))
            throw IoError(path, 0,
                          "history: a line that is not the last must end in \"|\\\": " + shown(l));
        if (nl == std::string::npos) {
            if (ends_with_continuation(l))
                throw IoError(
                    path, 0,
                    "history: the last line must not end in \"|\\\" (readers would continue it)");
            break;
        }
        start = nl + 1;
    }
    for (std::size_t start = 0;;) {
        const std::size_t nl = im.description.find('\n', start);
        const std::string_view l = std::string_view(im.description).substr(start, nl - start);
        if (l == "." || l == ".\r")
            throw IoError(path, 0, "description: a line holding a single '.' would end the header");
        if (nl == std::string::npos) break;
        start = nl + 1;
    }
    // The header, as libhipl writes it.
    std::string out = "HIPS " + im.orig_name + '\n' + im.seq_name + '\n' +
                      std::to_string(im.frames) + '\n' + im.orig_date + '\n' +
                      std::to_string(im.rows) + '\n' + std::to_string(im.cols) + '\n' +
                      std::to_string(bits) + "\n0\n" + std::to_string(im.pixel_format) + '\n' +
                      im.history + '\n' + im.description;
    out.append((4 - (out.size() + 3) % 4) % 4, '\0');
    out += "\n.\n";
    const std::size_t offset = out.size();
    out.resize(offset + count * std::size_t(bytes));
    auto* p = reinterpret_cast<unsigned char*>(out.data() + offset);
    const bool big = order == ByteOrder::big;
    double lo = 0, hi = 0;
    integer_range(im.pixel_format, lo, hi);
    const std::size_t rows = std::size_t(im.rows), cols = std::size_t(im.cols);
    const auto value_at = [&](std::size_t i) {
        return "value " + number(im.values[i]) + " at frame " + std::to_string(i / (rows * cols)) +
               ", row " + std::to_string(i / cols % rows) + ", col " + std::to_string(i % cols);
    };
    for (std::size_t i = 0; i < count; ++i, p += bytes) {
        const double v = im.values[i];
        if (im.pixel_format == kHiplDouble) {
            store(p, std::bit_cast<std::uint64_t>(v), 8, big);
        } else if (im.pixel_format == kHiplFloat) {
            const float f = static_cast<float>(v);
            if (std::isfinite(v) && !std::isfinite(f))
                throw IoError(path, 0, value_at(i) + " is beyond the range of float");
            store(p, std::bit_cast<std::uint32_t>(f), 4, big);
        } else {
            if (!(v >= lo && v <= hi) || v != std::floor(v))
                throw IoError(path, 0,
                              value_at(i) + " is not an integer in " + number(lo) + ".." +
                                  number(hi) + " (pixel format " + std::to_string(im.pixel_format) +
                                  ", " + format_name(im.pixel_format) + ")");
            store(p, static_cast<std::uint64_t>(static_cast<std::int64_t>(v)), std::size_t(bytes),
                  big);
        }
    }
    // Write to a temporary file in the same folder, then rename it over the target.
    const fs::path target(path);
    if (target.has_parent_path()) {
        std::error_code ec;
        fs::create_directories(target.parent_path(), ec);
    }
    std::string tmp_name(1, '.');
    tmp_name.append(target.stem().string()).append(".tmp").append(target.extension().string());
    const fs::path tmp = target.parent_path() / tmp_name;
    {
        std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
        if (!f) throw IoError(path, 0, "cannot create the temporary file " + tmp.string());
        f.write(out.data(), std::streamsize(out.size()));
        f.close();
        if (!f) {
            std::error_code ec;
            fs::remove(tmp, ec);
            throw IoError(path, 0, "cannot write the temporary file " + tmp.string());
        }
    }
    std::error_code ec;
    fs::rename(tmp, target, ec);
    if (ec) {
        std::error_code ec2;
        fs::remove(tmp, ec2);
        throw IoError(path, 0, "cannot move the image into place: " + ec.message());
    }
}

bool is_hipl_file(const std::string& path) {
    std::error_code ec;
    if (!fs::is_regular_file(path, ec)) return false;
    std::ifstream in(path, std::ios::binary);
    char magic[4] = {};
    return in.read(magic, 4) && std::string_view(magic, 4) == "HIPS";
}

}  // namespace ararat::image
