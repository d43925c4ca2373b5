// OpenImageIO adapter (docs/build.md: EXR and TIFF take N float channels; TIFF needs
// alpha_channel = -1 and loses channel names). HIPL files go to image/hipl.hpp (ararat_hipl).
#include "ararat/image/image_io.hpp"

#include <OpenImageIO/imageio.h>

#include <cctype>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <system_error>

#include "ararat/core/error.hpp"
#include "ararat/image/hipl.hpp"

namespace ararat::image {

namespace {

bool has_hips_extension(const std::string& path) {
    std::string ext = std::filesystem::path(path).extension().string();
    for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
    return ext == ".hips";
}

/// One channel per frame, big-endian float.
void write_hipl_image(const std::string& path, const ImageData& im) {
    HiplImage h;
    h.frames = int(im.channels.size());
    h.rows = im.height;
    h.cols = im.width;
    h.pixel_format = kHiplFloat;
    h.orig_name = "libararat";
    h.history = "libararat write_image";
    h.description = "channels:";
    for (const std::string& c : im.channels) h.description.append(" ").append(c);
    const std::size_t n = std::size_t(im.width) * std::size_t(im.height), nc = im.channels.size();
    h.values.resize(n * nc);
    for (std::size_t c = 0; c < nc; ++c)
        for (std::size_t p = 0; p < n; ++p) h.values[c * n + p] = double(im.pixels[p * nc + c]);
    write_hipl(path, h, ByteOrder::big);
}

ImageData read_hipl_frame(const std::string& path, int subimage) {
    const HiplImage h = read_hipl(path);
    if (subimage < 0 || subimage >= h.frames)
        throw IoError(path, 0,
                      "no subimage " + std::to_string(subimage) + " (the HIPL file has " +
                          std::to_string(h.frames) + (h.frames == 1 ? " frame)" : " frames)"));
    ImageData im;
    im.width = h.cols;
    im.height = h.rows;
    im.channels = {"Y"};
    const std::size_t n = std::size_t(h.rows) * std::size_t(h.cols);
    im.pixels.resize(n);
    for (std::size_t p = 0; p < n; ++p)
        im.pixels[p] = static_cast<float>(h.values[std::size_t(subimage) * n + p]);
    return im;
}

bool is_integer_type(OIIO::TypeDesc t) {
    switch (t.basetype) {
        case OIIO::TypeDesc::UINT8:
        case OIIO::TypeDesc::INT8:
        case OIIO::TypeDesc::UINT16:
        case OIIO::TypeDesc::INT16:
        case OIIO::TypeDesc::UINT32:
        case OIIO::TypeDesc::INT32:
        case OIIO::TypeDesc::UINT64:
        case OIIO::TypeDesc::INT64: return true;
        default: return false;
    }
}

template <class T>
void widen(const unsigned char* src, std::size_t n, float* dst, std::size_t dst_stride) {
    for (std::size_t i = 0; i < n; ++i) {
        T v;
        std::memcpy(&v, src + i * sizeof(T), sizeof(T));
        dst[i * dst_stride] = static_cast<float>(v);
    }
}

/// n values of integer type t (native byte order) to float, every dst_stride-th float.
void widen(OIIO::TypeDesc t, const unsigned char* src, std::size_t n, float* dst,
           std::size_t dst_stride) {
    switch (t.basetype) {
        case OIIO::TypeDesc::UINT8: widen<std::uint8_t>(src, n, dst, dst_stride); break;
        case OIIO::TypeDesc::INT8: widen<std::int8_t>(src, n, dst, dst_stride); break;
        case OIIO::TypeDesc::UINT16: widen<std::uint16_t>(src, n, dst, dst_stride); break;
        case OIIO::TypeDesc::INT16: widen<std::int16_t>(src, n, dst, dst_stride); break;
        case OIIO::TypeDesc::UINT32: widen<std::uint32_t>(src, n, dst, dst_stride); break;
        case OIIO::TypeDesc::INT32: widen<std::int32_t>(src, n, dst, dst_stride); break;
        case OIIO::TypeDesc::UINT64: widen<std::uint64_t>(src, n, dst, dst_stride); break;
        default: widen<std::int64_t>(src, n, dst, dst_stride); break;
    }
}

}  // namespace

void write_image(const std::string& path, const ImageData& im) {
    namespace fs = std::filesystem;
    if (im.width < 1 || im.height < 1 || im.channels.empty() ||
        im.pixels.size() != std::size_t(im.width) * std::size_t(im.height) * im.channels.size())
        throw IoError(path, 0, "image has inconsistent size");
    if (has_hips_extension(path)) return write_hipl_image(path, im);
    const fs::path target(path);
    if (target.has_parent_path()) {
        std::error_code ec;
        fs::create_directories(target.parent_path(), ec);
    }
    // same extension so that OIIO picks the format; hidden temporary name
    std::string tmp_name(1, '.');  // (built stepwise: GCC 12 -Wrestrict false positive on a + chain)
    tmp_name.append(target.stem().string()).append(".tmp").append(target.extension().string());
    const fs::path tmp = target.parent_path() / tmp_name;
    auto out = OIIO::ImageOutput::create(tmp.string());
    if (!out) throw IoError(path, 0, "cannot write image: " + OIIO::geterror());
    OIIO::ImageSpec spec(im.width, im.height, int(im.channels.size()), OIIO::TypeDesc::FLOAT);
    spec.channelnames = im.channels;
    spec.alpha_channel = -1;
    spec.attribute("Software", "libararat");
    if (!out->open(tmp.string(), spec) || !out->write_image(OIIO::TypeDesc::FLOAT, im.pixels.data()) ||
        !out->close()) {
        const std::string err = out->geterror();
        std::error_code ec;
        fs::remove(tmp, ec);
        throw IoError(path, 0, "cannot write image: " + err);
    }
    std::error_code ec;
    fs::rename(tmp, target, ec);
    if (ec) {
        fs::remove(tmp, ec);
        throw IoError(path, 0, "cannot move the image into place: " + ec.message());
    }
}

ImageData read_image(const std::string& path, int subimage, PixelValues values) {
    if (is_hipl_file(path)) return read_hipl_frame(path, subimage);
    OIIO::ImageSpec config;
    if (values == PixelValues::raw) config.attribute("oiio:UnassociatedAlpha", 1);
    auto in = OIIO::ImageInput::open(path, values == PixelValues::raw ? &config : nullptr);
    if (!in) throw IoError(path, 0, "cannot read image: " + OIIO::geterror());
    if (subimage != 0 && !in->seek_subimage(subimage, 0))
        throw IoError(path, 0, "no subimage " + std::to_string(subimage));
    const OIIO::ImageSpec& spec = in->spec();
    ImageData im;
    im.width = spec.width;
    im.height = spec.height;
    im.channels = spec.channelnames;
    const std::size_t n = std::size_t(spec.width) * std::size_t(spec.height);
    const std::size_t nc = std::size_t(spec.nchannels);
    im.pixels.resize(n * nc);
    bool any_integer = false;
    for (int c = 0; c < spec.nchannels; ++c) any_integer |= is_integer_type(spec.channelformat(c));
    if (values == PixelValues::normalized || !any_integer) {
        if (!in->read_image(subimage, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, im.pixels.data()))
            throw IoError(path, 0, "cannot read image: " + in->geterror());
    } else {
        // raw: each channel in its stored type, widened to float (float channels as float).
        std::vector<unsigned char> buf;
        for (int c = 0; c < spec.nchannels; ++c) {
            const OIIO::TypeDesc t = spec.channelformat(c);
            const bool integer = is_integer_type(t);
            const OIIO::TypeDesc read_as = integer ? t : OIIO::TypeDesc(OIIO::TypeDesc::FLOAT);
            buf.resize(n * read_as.size());
            if (!in->read_image(subimage, 0, c, c + 1, read_as, buf.data()))
                throw IoError(path, 0, "cannot read image: " + in->geterror());
            if (integer) {
                widen(t, buf.data(), n, im.pixels.data() + c, nc);
            } else {
                for (std::size_t p = 0; p < n; ++p)
                    std::memcpy(&im.pixels[p * nc + std::size_t(c)], buf.data() + p * sizeof(float),
                                sizeof(float));
            }
        }
    }
    in->close();
    return im;
}

int count_subimages(const std::string& path) {
    if (is_hipl_file(path)) return read_hipl_header(path).frames;
    auto in = OIIO::ImageInput::open(path);
    if (!in) throw IoError(path, 0, "cannot read image: " + OIIO::geterror());
    int n = 1;
    while (in->seek_subimage(n, 0)) ++n;
    in->close();
    return n;
}

}  // namespace ararat::image
