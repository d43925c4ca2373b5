// OpenImageIO adapter (docs/build.md: EXR and TIFF take N float channels; TIFF needs
// alpha_channel = -1 and loses channel names).
#include "ararat/image/image_io.hpp"

#include <OpenImageIO/imageio.h>

#include <filesystem>
#include <system_error>

#include "ararat/core/error.hpp"

namespace ararat::image {

void write_image(const std::string& path, const ImageData& im) {
    namespace fs = std::filesystem;
    if (im.width < 1 || im.height < 1 || im.channels.empty() ||
        im.pixels.size() != std::size_t(im.width) * std::size_t(im.height) * im.channels.size())
        throw IoError(path, 0, "image has inconsistent size");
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

ImageData read_image(const std::string& path, int subimage) {
    auto in = OIIO::ImageInput::open(path);
    if (!in) throw IoError(path, 0, "cannot read image: " + OIIO::geterror());
    if (subimage != 0 && !in->seek_subimage(subimage, 0))
        throw IoError(path, 0, "no subimage " + std::to_string(subimage));
    const OIIO::ImageSpec& spec = in->spec();
    ImageData im;
    im.width = spec.width;
    im.height = spec.height;
    im.channels = spec.channelnames;
    im.pixels.resize(std::size_t(spec.width) * std::size_t(spec.height) * std::size_t(spec.nchannels));
    if (!in->read_image(subimage, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, im.pixels.data()))
        throw IoError(path, 0, "cannot read image: " + in->geterror());
    in->close();
    return im;
}

}  // namespace ararat::image
