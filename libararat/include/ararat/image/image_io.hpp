#pragma once
/// \file
/// Multi-band float images through OpenImageIO (EXR keeps band names; TIFF keeps the data, and
/// no channel is flagged as alpha), and legacy HIPL images (image/hipl.hpp: one frame per
/// channel). std types only: OIIO stays inside src/image.
#include <string>
#include <vector>

namespace ararat::image {

struct ImageData {
    int width = 0, height = 0;
    std::vector<std::string> channels;  ///< one name per channel
    std::vector<float> pixels;          ///< interleaved, row-major, top row first
    float at(int x, int y, int c) const {
        return pixels[(std::size_t(y) * std::size_t(width) + std::size_t(x)) * channels.size() + std::size_t(c)];
    }
};

/// How read_image gives integer pixels.
enum class PixelValues {
    normalized,  ///< OpenImageIO's float conversion: unsigned 8/16-bit integers scaled to [0, 1]
    raw          ///< the stored integers (digital numbers, e.g. for material maps), as float
};

/// Writes the image (format from the extension: .exr, .tif/.tiff, or .hips: a big-endian float
/// HIPL image with one frame per channel, the channel names in its description). The file is
/// written to a temporary name in the same folder and renamed, so a failure never leaves a
/// half-written file over a good one. Throws IoError.
void write_image(const std::string& path, const ImageData& image);

/// Reads every channel of subimage `subimage` as float. A HIPL file (recognised by its magic,
/// whatever its name) gives frame `subimage` as one channel "Y", its values as stored (HIPL
/// values are always raw; byte order decided automatically, docs/hipl.md). `values` says how
/// integer pixels of other formats are given: normalized as OpenImageIO converts them, or raw
/// (the stored integers; exact up to 2^24; alpha is not premultiplied). Float pixels are the
/// same either way. Throws IoError.
ImageData read_image(const std::string& path, int subimage = 0,
                     PixelValues values = PixelValues::normalized);

/// The number of subimages (HIPL: frames) in the file. Throws IoError.
int count_subimages(const std::string& path);

}  // namespace ararat::image
