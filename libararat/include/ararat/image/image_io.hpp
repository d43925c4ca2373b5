#pragma once
/// \file
/// Multi-band float images through OpenImageIO (EXR keeps band names; TIFF keeps the data, and
/// no channel is flagged as alpha). std types only: OIIO stays inside src/image.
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

/// Writes the image (format from the extension: .exr, .tif/.tiff). The file is written to a
/// temporary name in the same folder and renamed, so a failure never leaves a half-written file
/// over a good one. Throws IoError.
void write_image(const std::string& path, const ImageData& image);

/// Reads every channel of subimage `subimage` as float. Throws IoError.
ImageData read_image(const std::string& path, int subimage = 0);

}  // namespace ararat::image
