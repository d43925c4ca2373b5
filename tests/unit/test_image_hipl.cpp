// HIPL (HIPS) images (docs/hipl.md): the three real librat files against what their README
// says, round trips of every pixel format in both byte orders, the byte-order decision, the
// errors, the writer's temporary file, randomized mutations of real and written files (read or
// IoError, never a crash), and the .hips path through read_image / write_image.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "ararat/core/error.hpp"
#include "ararat/image/hipl.hpp"
#include "catch.hpp"
#if ARARAT_HAVE_HEAVY
#include "ararat/image/image_io.hpp"
#endif

namespace fs = std::filesystem;
using namespace ararat;
using namespace ararat::image;

namespace {

const std::string kDem = std::string(ARARAT_SOURCE_DIR) + "/data/legacy/hipl/dem.hips";
const std::string kMask = std::string(ARARAT_SOURCE_DIR) + "/data/legacy/hipl/BPS1_C.hips";
const std::string kRadiance = std::string(ARARAT_SOURCE_DIR) + "/tests/data/hipl/out.hips";

struct TempDir {
    fs::path path;
    TempDir() {
        std::string tmpl = (fs::temp_directory_path() / "ararat_hipl_XXXXXX").string();
        REQUIRE(mkdtemp(tmpl.data()) != nullptr);
        path = tmpl;
    }
    ~TempDir() {
        std::error_code ec;
        fs::remove_all(path, ec);
    }
    TempDir(const TempDir&) = delete;
    TempDir& operator=(const TempDir&) = delete;
    std::string operator/(const std::string& name) const { return (path / name).string(); }
};

std::string slurp(const std::string& p) {
    std::ifstream in(p, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

void spit(const std::string& p, const std::string& bytes) {
    std::ofstream(p, std::ios::binary | std::ios::trunc) << bytes;
}

/// f() must throw IoError naming `path` (line `line`, -1: any) with `fragment` in its message.
template <class F>
void require_io_error(F&& f, const std::string& path, int line, const std::string& fragment) {
    try {
        f();
    } catch (const IoError& e) {
        INFO("what(): " << e.what());
        CHECK(e.file() == path);
        if (line >= 0) CHECK(e.line() == line);
        CHECK(e.message().find(fragment) != std::string::npos);
        CHECK(std::string(e.what()).find('\n') == std::string::npos);  // one line
        return;
    }
    FAIL("no IoError thrown; expected '" << fragment << "'");
}

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

/// Deterministic test values that pixel format `pf` holds exactly, frames x rows x cols.
std::vector<double> test_values(int pf, std::size_t n, std::uint32_t seed) {
    std::mt19937 rng(seed);
    std::vector<double> v(n);
    for (std::size_t i = 0; i < n; ++i) {
        switch (pf) {
            case kHiplByte:
                v[i] = double(rng() % 256);
                break;
            case kHiplShort:
                v[i] = double(int(rng() % 2001) - 1000);
                break;
            case kHiplInt:
                v[i] = double(int(rng() % 200001) - 100000);
                break;
            case kHiplFloat:
                v[i] = double(
                    float(std::ldexp(double(rng() % 100000) / 1e5 + 0.1, int(rng() % 21) - 10) *
                          (rng() % 4 == 0 ? -1 : 1)));
                break;
            default:
                v[i] = (double(rng()) / 4294967296.0 - 0.3) * 1e3;
                break;
        }
    }
    if (pf == kHiplShort && n >= 2) v[0] = -32768, v[1] = 32767;
    if (pf == kHiplInt && n >= 2) v[0] = -2147483648.0, v[1] = 2147483647.0;
    if ((pf == kHiplFloat || pf == kHiplDouble) && n >= 2) v[0] = 0.0, v[1] = -0.0;
    return v;
}

HiplImage test_image(int pf, int frames, int rows, int cols) {
    HiplImage im;
    im.frames = frames, im.rows = rows, im.cols = cols;
    im.pixel_format = pf;
    im.orig_name = "ararat test";
    im.seq_name = "round trip";
    im.orig_date = "Mon Jan  1 00:00:00 2024";
    im.history = "gen 1 2 \"-D Mon Jan  1 00:00:00 2024\" |\\\nconvert -x |\\\nlast step ";
    im.description = "first line\nsecond line";
    im.values = test_values(pf, std::size_t(frames) * std::size_t(rows) * std::size_t(cols),
                            std::uint32_t(pf * 100 + frames));
    return im;
}

#if ARARAT_HAVE_HEAVY
/// A minimal uncompressed little-endian grayscale TIFF (one strip) of 8- or 16-bit samples.
std::string gray_tiff(int width, int height, int bits, const std::vector<unsigned>& samples) {
    std::string data;
    for (unsigned v : samples) {
        data += char(v & 255);
        if (bits == 16) data += char(v >> 8);
    }
    if (data.size() % 2) data += '\0';
    const auto u16 = [](std::string& s, unsigned v) {
        s += char(v & 255), s += char(v >> 8 & 255);
    };
    const auto u32 = [&](std::string& s, std::uint32_t v) { u16(s, v & 0xffff), u16(s, v >> 16); };
    std::string t = "II*";
    t += '\0';
    u32(t, std::uint32_t(8 + data.size()));  // the IFD after the data
    t += data;
    const unsigned short_type = 3, long_type = 4;
    const unsigned entries[9][3] = {
        {256, short_type, unsigned(width)},
        {257, short_type, unsigned(height)},
        {258, short_type, unsigned(bits)},
        {259, short_type, 1},
        {262, short_type, 1},
        {273, long_type, 8},
        {277, short_type, 1},
        {278, short_type, unsigned(height)},
        {279, long_type, unsigned(samples.size() * unsigned(bits / 8))}};
    u16(t, 9);
    for (const auto& e : entries) {
        u16(t, e[0]), u16(t, e[1]), u32(t, 1);
        if (e[1] == short_type)
            u16(t, e[2]), u16(t, 0);
        else
            u32(t, e[2]);
    }
    u32(t, 0);
    return t;
}
#endif

/// Where the pixel data start: after the first "\n.\n".
std::size_t header_size(const std::string& bytes) {
    const std::size_t e = bytes.find("\n.\n");
    return e == std::string::npos ? bytes.size() : e + 3;
}

}  // namespace

TEST_CASE("hipl: dem.hips is a 100 x 100 float DEM of height 1.0", "[image][hipl]") {
    REQUIRE(is_hipl_file(kDem));
    const HiplImage im = read_hipl(kDem);
    CHECK(im.frames == 1);
    CHECK(im.rows == 100);
    CHECK(im.cols == 100);
    CHECK(im.pixel_format == kHiplFloat);
    CHECK(im.bits_per_pixel == 32);
    CHECK(im.orig_name.empty());
    CHECK(im.seq_name.empty());
    CHECK(im.history == "fgenframe 1 1 100 100 \"-D Mon Aug 16 16:00:10 1999\" ");
    CHECK(im.description.empty());  // the header's NUL padding is not kept
    REQUIRE(im.values.size() == 10000);
    CHECK(std::all_of(im.values.begin(), im.values.end(), [](double v) { return v == 1.0; }));
    CHECK(im.at(0, 99, 99) == 1.0);
    CHECK(im.byte_order == ByteOrder::big);
    INFO(im.byte_order_note);
    CHECK(im.byte_order_note.rfind("big-endian, decided from the values: 0 of 10000", 0) == 0);
    // the header alone
    const HiplImage h = read_hipl_header(kDem);
    CHECK(h.rows == 100);
    CHECK(h.values.empty());
}

TEST_CASE("hipl: out.hips is a 200 x 200 little-endian float radiance image", "[image][hipl]") {
    const HiplImage im = read_hipl(kRadiance);
    CHECK(im.frames == 1);
    CHECK(im.rows == 200);
    CHECK(im.cols == 200);
    CHECK(im.pixel_format == kHiplFloat);
    CHECK(im.bits_per_pixel == 32);
    CHECK(im.history.rfind("RATstart ", 0) == 0);
    CHECK(im.history.find("2020") != std::string::npos);
    CHECK(im.byte_order == ByteOrder::little);
    INFO(im.byte_order_note);
    CHECK(im.byte_order_note.rfind("little-endian, decided from the values: 0 of 40000", 0) == 0);
    REQUIRE(im.values.size() == 40000);
    const auto [lo, hi] = std::minmax_element(im.values.begin(), im.values.end());
    double sum = 0;
    for (double v : im.values) sum += v;
    // README: values 2e-5 ... 27.5, mean ~ 1.75
    CHECK(*lo == Approx(2e-5).epsilon(0.01));
    CHECK(*hi == Approx(27.5).margin(0.05));
    CHECK(sum / 40000 == Approx(1.75).margin(0.005));
    // a wrong hint is obeyed, and the note says the other order looks better
    const HiplImage big = read_hipl(kRadiance, ByteOrder::big);
    CHECK(big.byte_order == ByteOrder::big);
    INFO(big.byte_order_note);
    CHECK(big.byte_order_note.rfind("big-endian (as asked); little-endian would give fewer", 0) ==
          0);
    CHECK(read_hipl(kRadiance, ByteOrder::little).values == im.values);
}

TEST_CASE("hipl: BPS1_C.hips is a 512 x 512 byte mask of 0 (leaf) and 255", "[image][hipl]") {
    const HiplImage im = read_hipl(kMask);
    CHECK(im.frames == 1);
    CHECK(im.rows == 512);
    CHECK(im.cols == 512);
    CHECK(im.pixel_format == kHiplByte);
    CHECK(im.bits_per_pixel == 8);
    CHECK(im.byte_order == ByteOrder::automatic);
    CHECK(im.byte_order_note == "byte data: no byte order");
    // three history lines (bmphips | reseq | calcframe), the first two with the continuation mark
    CHECK(std::count(im.history.begin(), im.history.end(), '\n') == 2);
    CHECK(im.history.rfind("bmphips -c ", 0) == 0);
    CHECK(im.history.find("|\\\nreseq 0 ") != std::string::npos);
    CHECK(im.history.find("|\\\ncalcframe if(F0==255)opix=255;else opix=0 ") != std::string::npos);
    REQUIRE(im.values.size() == 262144);
    std::size_t zeros = 0, full = 0;
    for (double v : im.values) zeros += v == 0, full += v == 255;
    CHECK(zeros + full == 262144);
    CHECK(zeros == 101094);  // 38.56 % of the pixels are leaf
    CHECK(double(zeros) / 262144 == Approx(0.385643).margin(1e-6));
}

TEST_CASE("hipl: rewriting the real files gives them back byte for byte", "[image][hipl]") {
    TempDir dir;
    for (const std::string& f : {kDem, kRadiance, kMask}) {
        INFO(f);
        const HiplImage im = read_hipl(f);
        const std::string out = dir / "copy.hips";
        write_hipl(out, im,
                   im.byte_order == ByteOrder::little ? ByteOrder::little : ByteOrder::big);
        CHECK(slurp(out) == slurp(f));
    }
}

TEST_CASE("hipl: round trips of every pixel format, byte order and frame count", "[image][hipl]") {
    TempDir dir;
    for (int pf : {kHiplByte, kHiplShort, kHiplInt, kHiplFloat, kHiplDouble}) {
        for (int frames : {1, 3}) {
            const HiplImage im = test_image(pf, frames, 7, 5);
            std::string bytes_of[2];
            for (ByteOrder order : {ByteOrder::big, ByteOrder::little}) {
                INFO("format " << pf << ", " << frames << " frames, "
                               << (order == ByteOrder::big ? "big" : "little") << "-endian");
                const std::string p = dir / "rt.hips";
                write_hipl(p, im, order);
                bytes_of[order == ByteOrder::big ? 0 : 1] = slurp(p);
                CHECK(header_size(slurp(p)) % 4 == 0);  // the data start at a multiple of 4 bytes
                const HiplImage back = read_hipl(p, order);
                CHECK(same_bits(back.values, im.values));
                CHECK(back.frames == frames);
                CHECK(back.rows == 7);
                CHECK(back.cols == 5);
                CHECK(back.pixel_format == pf);
                CHECK(back.bits_per_pixel == 8 * hipl_pixel_bytes(pf));  // 0 wrote the full width
                CHECK(back.orig_name == im.orig_name);
                CHECK(back.seq_name == im.seq_name);
                CHECK(back.orig_date == im.orig_date);
                CHECK(back.history == im.history);
                CHECK(back.description == im.description);
                CHECK(back.at(frames - 1, 6, 4) == im.values.back());
                // automatic detection finds the written order (byte data have none)
                const HiplImage aut = read_hipl(p);
                INFO(aut.byte_order_note);
                CHECK(same_bits(aut.values, im.values));
                CHECK(aut.byte_order == (pf == kHiplByte ? ByteOrder::automatic : order));
            }
            if (pf == kHiplByte)
                CHECK(bytes_of[0] == bytes_of[1]);  // byte order does not apply
            else
                CHECK(bytes_of[0] != bytes_of[1]);
        }
    }
}

TEST_CASE("hipl: header fields, bits_per_pixel and an empty history survive", "[image][hipl]") {
    TempDir dir;
    HiplImage im = test_image(kHiplShort, 2, 3, 4);
    im.bits_per_pixel = 12;
    im.orig_name = "HIPS-like name";  // written after "HIPS ", read back whole
    im.history.clear();
    im.description = "ends in a newline\n";
    const std::string p = dir / "fields.hips";
    write_hipl(p, im);
    const HiplImage back = read_hipl(p, ByteOrder::big);
    CHECK(back.bits_per_pixel == 12);
    CHECK(back.orig_name == im.orig_name);
    CHECK(back.history.empty());
    CHECK(back.description == im.description);
    CHECK(same_bits(back.values, im.values));
}

TEST_CASE("hipl: the byte-order rule for integers, ties and hints", "[image][hipl]") {
    TempDir dir;
    const std::string p = dir / "order.hips";
    // short and int: the order with the smaller magnitudes (mean log2(1 + |v|)) wins ...
    for (int pf : {kHiplShort, kHiplInt}) {
        HiplImage im;
        im.rows = 4, im.cols = 4, im.pixel_format = pf;
        for (int i = 0; i < 16; ++i) im.values.push_back(double(i * 3 - 7));
        for (ByteOrder order : {ByteOrder::big, ByteOrder::little}) {
            write_hipl(p, im, order);
            const HiplImage back = read_hipl(p);
            INFO(back.byte_order_note);
            CHECK(back.byte_order == order);
            CHECK(back.byte_order_note.find("decided from the values: smaller magnitudes") !=
                  std::string::npos);
            CHECK(back.values == im.values);
        }
    }
    // ... so data made of multiples of 256 (short) read in the other order: give the hint
    HiplImage m;
    m.rows = 1, m.cols = 3, m.pixel_format = kHiplShort, m.values = {256, 512, 1024};
    write_hipl(p, m, ByteOrder::big);
    CHECK(read_hipl(p).byte_order == ByteOrder::little);
    CHECK(read_hipl(p).values == std::vector<double>{1, 2, 4});
    CHECK(read_hipl(p, ByteOrder::big).values == m.values);
    // data that read the same in both orders (all zero): big-endian, and the note says why
    HiplImage z;
    z.rows = 2, z.cols = 2, z.pixel_format = kHiplFloat, z.values = {0, 0, 0, 0};
    write_hipl(p, z, ByteOrder::little);
    HiplImage back = read_hipl(p);
    CHECK(back.byte_order == ByteOrder::big);
    CHECK(back.byte_order_note == "big-endian assumed: the data read the same in both byte orders");
    // equally few implausible values: the order whose values are nearer 1 (constant 2e-5 image)
    HiplImage c;
    c.rows = 3, c.cols = 3, c.pixel_format = kHiplFloat, c.values.assign(9, double(2e-5f));
    write_hipl(p, c, ByteOrder::little);
    back = read_hipl(p);
    INFO(back.byte_order_note);
    CHECK(back.byte_order == ByteOrder::little);
    CHECK(back.byte_order_note.find("nearer 1") != std::string::npos);
    CHECK(back.values == c.values);
    // no-data values (NaN, the largest float) in the right order do not mislead it
    HiplImage n;
    n.rows = 2, n.cols = 4, n.pixel_format = kHiplFloat;
    n.values = {1.5,
                -2.25,
                std::numeric_limits<double>::quiet_NaN(),
                double(std::numeric_limits<float>::max()),
                -double(std::numeric_limits<float>::max()),
                300,
                0.001,
                7};
    write_hipl(p, n, ByteOrder::little);
    back = read_hipl(p);
    CHECK(back.byte_order == ByteOrder::little);
    CHECK(std::isnan(back.values[2]));
    CHECK(back.values[3] == n.values[3]);
}

TEST_CASE("hipl: read errors are one-line IoErrors naming the file and line", "[image][hipl]") {
    TempDir dir;
    const std::string dem = slurp(kDem);  // 84-byte header, then 40000 bytes
    const std::string p = dir / "bad.hips";
    const auto with = [&](const std::string& bytes) {
        spit(p, bytes);
        return [&] { (void)read_hipl(p); };
    };
    // the header lines of dem.hips: "HIPS ", "", "1", "", "100", "100", "32", "0", "3", history
    const auto replace_line = [&](int line, const std::string& text) {
        std::size_t a = 0;
        for (int l = 1; l < line; ++l) a = dem.find('\n', a) + 1;
        const std::size_t b = dem.find('\n', a);
        return dem.substr(0, a) + text + dem.substr(b);
    };
    require_io_error(with("P5\n1 1\n255\n\x01"), p, 0, "not a HIPS file");
    require_io_error(with(""), p, 0, "not a HIPS file");
    require_io_error(with(dem.substr(0, 60)), p, 10,
                     "truncated header: the file ends in the sequence history");
    require_io_error(with(dem.substr(0, 12)), p, 5,
                     "truncated header: the file ends in the rows line (5)");
    require_io_error(with(dem.substr(0, 80)), p, 11,
                     "the file ends in the description (no end line '.')");
    require_io_error(
        with(dem.substr(0, 84 + 39999)), p, 0,
        "pixel data too short: expected 1 x 100 x 100 x 4 = 40000 bytes after the 84-byte header, "
        "found 39999");
    require_io_error(with(replace_line(9, "4")), p, 9, "unsupported pixel format 4");
    require_io_error(with(replace_line(9, "float")), p, 9,
                     "pixel_format: expected an integer, found 'float'");
    require_io_error(with(replace_line(8, "1")), p, 8, "bit packing is not supported");
    require_io_error(with(replace_line(7, "16")), p, 7,
                     "bits_per_pixel 16 does not fit pixel format 3");
    require_io_error(with(replace_line(5, "0")), p, 5, "rows must be at least 1");
    require_io_error(with(replace_line(6, "99999999999")), p, 6, "cols: expected an integer");
    require_io_error(with(replace_line(3, "-2")), p, 3, "num_frame must be at least 1");
    require_io_error(with(replace_line(1, "HIPS")), p, 1, "HIPS-2 header");
    require_io_error(with(replace_line(5, "2147483647")), p, 0, "pixel data too short");
    // float data implausible in both byte orders (bytes 01 02 03 04: 2.4e-38 or 1.5e-36)
    std::string tiny;
    for (int i = 0; i < 10000; ++i) tiny += "\x01\x02\x03\x04";
    require_io_error(with(dem.substr(0, 84) + tiny), p, 0,
                     "values implausible in both byte orders");
    CHECK(read_hipl(p, ByteOrder::little).values[0] == double(std::bit_cast<float>(0x04030201u)));
    // not a file
    require_io_error([&] { (void)read_hipl(dir / "missing.hips"); }, dir / "missing.hips", 0,
                     "no such file");
    require_io_error([&] { (void)read_hipl(dir.path.string()); }, dir.path.string(), 0,
                     "not a regular file");
    CHECK(!is_hipl_file(dir / "missing.hips"));
    CHECK(!is_hipl_file(dir.path.string()));
}

TEST_CASE("hipl: write errors, and a failing write leaves the old file intact", "[image][hipl]") {
    TempDir dir;
    const std::string p = dir / "keep.hips";
    const HiplImage good = test_image(kHiplByte, 1, 4, 4);
    write_hipl(p, good);
    const std::string before = slurp(p);
    const auto attempt = [&](HiplImage im, ByteOrder order = ByteOrder::big) {
        return [&p, im = std::move(im), order] { write_hipl(p, im, order); };
    };
    HiplImage im = good;
    im.values[5] = 256;
    require_io_error(attempt(im), p, 0,
                     "value 256 at frame 0, row 1, col 1 is not an integer in 0..255");
    im.values[5] = 1.5;
    require_io_error(attempt(im), p, 0, "value 1.5 at frame 0, row 1, col 1");
    im = good;
    im.values.pop_back();
    require_io_error(attempt(im), p, 0, "inconsistent size");
    im = good;
    im.pixel_format = 4;
    require_io_error(attempt(im), p, 0, "unsupported pixel format 4");
    im = good;
    im.bits_per_pixel = 9;
    require_io_error(attempt(im), p, 0, "bits_per_pixel 9 does not fit");
    im = good;
    im.seq_name = "two\nlines";
    require_io_error(attempt(im), p, 0, "seq_name contains a newline");
    im = good;
    im.history = "no continuation\nsecond";
    require_io_error(attempt(im), p, 0, "must end in \"|\\\"");
    im.history = "last continues |\\";
    require_io_error(attempt(im), p, 0, "the last line must not end");
    im = good;
    im.description = "a\n.\nb";
    require_io_error(attempt(im), p, 0, "a line holding a single '.'");
    im = good;
    im.description = std::string("nul\0byte", 8);
    require_io_error(attempt(im), p, 0, "description contains a NUL byte");
    im = test_image(kHiplFloat, 1, 2, 2);
    im.values[0] = 1e300;
    require_io_error(attempt(im), p, 0, "beyond the range of float");
    require_io_error(attempt(good, ByteOrder::automatic), p, 0, "must be big or little");
    CHECK(slurp(p) == before);
    // the temporary file cannot be made (a folder has its name): the target stays as it was
    fs::create_directory(dir / ".keep.tmp.hips");
    require_io_error(attempt(test_image(kHiplFloat, 2, 3, 3)), p, 0,
                     "cannot create the temporary file");
    CHECK(slurp(p) == before);
    CHECK(read_hipl(p).values == good.values);
    CHECK(fs::is_directory(dir / ".keep.tmp.hips"));  // not ours: left alone
    // the target is a folder: nothing is left behind
    fs::remove(dir / ".keep.tmp.hips");
    fs::create_directory(dir / "folder.hips");
    require_io_error([&] { write_hipl(dir / "folder.hips", good); }, dir / "folder.hips", 0,
                     "cannot move the image into place");
    CHECK(!fs::exists(dir / ".folder.tmp.hips"));
    // a missing folder is made
    write_hipl(dir / "new/sub/x.hips", good);
    CHECK(read_hipl(dir / "new/sub/x.hips").values == good.values);
}

TEST_CASE("hipl: randomized mutations read or throw IoError, never crash", "[image][hipl][fuzz]") {
    TempDir dir;
    std::vector<std::string> seeds = {slurp(kDem), slurp(kRadiance), slurp(kMask)};
    for (int pf : {kHiplByte, kHiplShort, kHiplInt, kHiplFloat, kHiplDouble}) {
        write_hipl(dir / "seed.hips", test_image(pf, 2, 3, 5),
                   pf == kHiplInt ? ByteOrder::little : ByteOrder::big);
        seeds.push_back(slurp(dir / "seed.hips"));
    }
    static const char* const kFields[] = {
        "",   "0",          "-1",         "1",  "2",     "3",    "4",    "5",
        "8",  "16",         "32",         "64", "+7",    " 12 ", "1e3",  "abc",
        "\r", "2147483647", "2147483648", "-0", "65536", "3\r",  "HIPS", "."};
    std::mt19937 rng(20240611);
    const auto pick = [&](std::size_t n) {
        return n == 0 ? std::size_t(0) : std::size_t(rng() % n);
    };
    // a new file each round (rewriting one file in place makes ext4 flush it at every close)
    const auto fresh = [&](std::size_t seed, int round) {
        return dir / ("fuzz" + std::to_string(seed) + "_" + std::to_string(round) + ".hips");
    };
    int read_ok = 0, io_errors = 0;
    for (std::size_t s = 0; s < seeds.size(); ++s) {
        const int rounds = seeds[s].size() > 100000 ? 60 : s < 3 ? 300 : 600;
        for (int round = 0; round < rounds; ++round) {
            std::string b = seeds[s];
            const std::size_t head = header_size(b);
            for (int m = 0, n = 1 + int(rng() % 3); m < n; ++m) {
                switch (rng() % 7) {
                    case 0:  // a few random bytes in the header (and just after it)
                        for (int k = 0, kn = 1 + int(rng() % 4); k < kn && !b.empty(); ++k)
                            b[pick(std::min(b.size(), head + 8))] = char(rng());
                        break;
                    case 1: {  // a header line replaced
                        std::size_t a = 0;
                        for (int l = 0, line = int(rng() % 12); l < line; ++l) {
                            const std::size_t nl = b.find('\n', a);
                            if (nl == std::string::npos || nl >= head) break;
                            a = nl + 1;
                        }
                        const std::size_t e = b.find('\n', a);
                        if (e != std::string::npos)
                            b.replace(a, e - a, kFields[pick(std::size(kFields))]);
                        break;
                    }
                    case 2:
                        b.resize(pick(b.size() + 1));
                        break;  // truncated
                    case 3: {   // bytes inserted in the header
                        std::string ins(1 + pick(6), '\0');
                        for (char& c : ins) c = "\n.|\\\0 9HIPS"[pick(11)];
                        b.insert(pick(std::min(b.size(), head) + 1), ins);
                        break;
                    }
                    case 4:  // a range deleted
                        if (!b.empty()) b.erase(pick(b.size()), 1 + pick(16));
                        break;
                    case 5: {  // the end line broken, or the data cut short
                        const std::size_t e = b.find("\n.\n");
                        if (e != std::string::npos && rng() % 2)
                            b[e + 1] = ',';
                        else
                            b.resize(std::min(b.size(), head + pick(64)));
                        break;
                    }
                    default:  // random data bytes
                        for (int k = 0; k < 8 && b.size() > head; ++k)
                            b[head + pick(b.size() - head)] = char(rng());
                        break;
                }
            }
            const std::string p = fresh(s, round);
            spit(p, b);
            for (ByteOrder hint : {ByteOrder::automatic, ByteOrder::big, ByteOrder::little}) {
                try {
                    const HiplImage im = read_hipl(p, hint);
                    CHECK(im.values.size() ==
                          std::size_t(im.frames) * std::size_t(im.rows) * std::size_t(im.cols));
                    ++read_ok;
                } catch (const IoError& e) {
                    CHECK(e.file() == p);
                    ++io_errors;
                } catch (const std::exception& e) {
                    FAIL("seed " << s << " round " << round << ": not an IoError: " << e.what());
                }
            }
            try {
                (void)read_hipl_header(p);
            } catch (const IoError&) {
            }
            (void)is_hipl_file(p);
            fs::remove(p);
        }
    }
    INFO(read_ok << " reads, " << io_errors << " IoErrors");
    CHECK(read_ok > 100);
    CHECK(io_errors > 100);
}

#if ARARAT_HAVE_HEAVY
TEST_CASE("hipl: write_image and read_image on .hips files, frames as subimages", "[image][hipl]") {
    TempDir dir;
    ImageData im;
    im.width = 4, im.height = 2;
    im.channels = {"b450", "b550", "b650"};
    for (int p = 0; p < 8; ++p)
        for (int c = 0; c < 3; ++c) im.pixels.push_back(float(0.25 * p + c) + 0.001f);
    const std::string sky = dir / "sky.hips";
    write_image(sky, im);
    const HiplImage h = read_hipl(sky);
    CHECK(h.frames == 3);
    CHECK(h.rows == 2);
    CHECK(h.cols == 4);
    CHECK(h.pixel_format == kHiplFloat);
    CHECK(h.byte_order == ByteOrder::big);
    CHECK(h.description == "channels: b450 b550 b650");
    CHECK(count_subimages(sky) == 3);
    // what load_sky_map does with a one-channel image: subimage b is band b
    const ImageData first = read_image(sky);
    REQUIRE(first.channels.size() == 1);
    CHECK(first.channels[0] == "Y");
    for (int b = 0; b < 3; ++b) {
        const ImageData sub = read_image(sky, b);
        REQUIRE(sub.width == 4);
        REQUIRE(sub.height == 2);
        REQUIRE(sub.channels.size() == 1);
        for (int y = 0; y < 2; ++y)
            for (int x = 0; x < 4; ++x) CHECK(sub.at(x, y, 0) == im.at(x, y, b));
    }
    require_io_error([&] { (void)read_image(sky, 3); }, sky, 0,
                     "no subimage 3 (the HIPL file has 3 frames)");
    // a HIPL file is known by its magic, whatever its name; HIPL values are always raw
    const std::string renamed = dir / "mask.img";
    fs::copy_file(kMask, renamed);
    for (PixelValues v : {PixelValues::normalized, PixelValues::raw}) {
        const ImageData mask = read_image(renamed, 0, v);
        CHECK(mask.width == 512);
        CHECK(std::all_of(mask.pixels.begin(), mask.pixels.end(),
                          [](float x) { return x == 0 || x == 255; }));
    }
    CHECK(count_subimages(kDem) == 1);
}

TEST_CASE("image_io: raw digital numbers of 8- and 16-bit integer images", "[image]") {
    TempDir dir;
    const std::string p8 = dir / "dn8.pgm";
    spit(p8, std::string("P5\n3 2\n255\n") + std::string("\x00\x07\xff\x01\x80\x02", 6));
    const ImageData raw = read_image(p8, 0, PixelValues::raw);
    REQUIRE(raw.pixels.size() == 6);
    CHECK(raw.pixels == std::vector<float>{0, 7, 255, 1, 128, 2});
    const ImageData norm = read_image(p8);
    CHECK(norm.pixels[1] == Approx(7.0 / 255));
    CHECK(norm.pixels[2] == 1.0f);
    std::string all(256, '\0');
    for (int i = 0; i < 256; ++i) all[std::size_t(i)] = char(i);
    spit(p8, "P5\n16 16\n255\n" + all);
    const ImageData every = read_image(p8, 0, PixelValues::raw);
    bool exact = true;
    for (int i = 0; i < 256; ++i) exact = exact && every.pixels[std::size_t(i)] == float(i);
    CHECK(exact);
    // TIFF, 8 and 16 bits, the whole range
    std::vector<unsigned> v8(256), v16(512);
    for (unsigned i = 0; i < 256; ++i) v8[i] = i;
    for (unsigned i = 0; i < 512; ++i) v16[i] = i < 256 ? i : 65535 - (i - 256) * 7;
    for (const auto& [bits, v] : {std::pair{8, v8}, std::pair{16, v16}}) {
        INFO(bits << "-bit TIFF");
        const std::string t = dir / ("dn" + std::to_string(bits) + ".tif");
        spit(t, gray_tiff(32, int(v.size() / 32), bits, v));
        const ImageData r = read_image(t, 0, PixelValues::raw);
        REQUIRE(r.pixels.size() == v.size());
        CHECK(r.channels.size() == 1);
        bool stored = true;
        for (std::size_t i = 0; i < v.size(); ++i) stored = stored && r.pixels[i] == float(v[i]);
        CHECK(stored);
        const ImageData n = read_image(t);
        CHECK(n.pixels[1] == Approx(1.0 / (bits == 8 ? 255 : 65535)));
    }
    // float images are the same either way
    ImageData f;
    f.width = 2, f.height = 1, f.channels = {"R"}, f.pixels = {0.5f, 300.0f};
    write_image(dir / "f.exr", f);
    CHECK(read_image(dir / "f.exr", 0, PixelValues::raw).pixels == f.pixels);
    CHECK(count_subimages(dir / "f.exr") == 1);
}
#endif
