#pragma once
/// \file
/// Legacy HIPL (HIPS) images, the UCL HIPS-1 header that librat and ARARAT wrote: read and
/// write, standard library only (no OpenImageIO). docs/hipl.md describes the header, the pixel
/// formats and how the byte order of the data, which the header does not record, is decided.
#include <cstddef>
#include <string>
#include <vector>

namespace ararat::image {

/// The byte order of the binary pixel data.
enum class ByteOrder {
    automatic,  ///< read: decided from the values (docs/hipl.md); never used to write
    big,
    little
};

/// HIPL pixel formats (the header's pixel_format line).
inline constexpr int kHiplByte = 0;    ///< unsigned 8-bit integer
inline constexpr int kHiplShort = 1;   ///< signed 16-bit integer
inline constexpr int kHiplInt = 2;     ///< signed 32-bit integer
inline constexpr int kHiplFloat = 3;   ///< IEEE 754 binary32
inline constexpr int kHiplDouble = 5;  ///< IEEE 754 binary64 (5 is librat's code for double)

/// Bytes per pixel of a supported pixel format, or 0 for an unsupported one.
constexpr int hipl_pixel_bytes(int pixel_format) {
    switch (pixel_format) {
        case kHiplByte:
            return 1;
        case kHiplShort:
            return 2;
        case kHiplInt:
        case kHiplFloat:
            return 4;
        case kHiplDouble:
            return 8;
        default:
            return 0;
    }
}

struct HiplImage {
    int frames = 1, rows = 0, cols = 0;
    int pixel_format = kHiplFloat;
    /// Significant bits per pixel. Read: the header's. Write: 0 means the format's full width;
    /// otherwise 1 to the width for the integer formats, exactly the width for float and double.
    int bits_per_pixel = 0;
    std::string orig_name;  ///< the first line after "HIPS " (often empty)
    std::string seq_name, orig_date;
    /// The sequence history, its lines joined by '\n' without a final one; every line but the
    /// last ends in "|\" (the continuation mark, kept as in the file).
    std::string history;
    /// The free-form description (lines joined by '\n'), without the NUL bytes that pad the
    /// header to a multiple of 4 bytes.
    std::string description;
    /// frames * rows * cols values: frame-major, then row-major; the first row is the first in
    /// the file. Integer pixels are exact; float pixels are widened exactly.
    std::vector<double> values;
    /// Read: the byte order the data were read in; automatic for byte data (no byte order).
    ByteOrder byte_order = ByteOrder::automatic;
    /// Read: how the byte order was decided, one line (e.g. "little-endian, decided from the
    /// values: 0 of 40000 implausible little-endian vs 20139 big-endian ...").
    std::string byte_order_note;

    double at(int frame, int row, int col) const {
        return values[(std::size_t(frame) * std::size_t(rows) + std::size_t(row)) *
                          std::size_t(cols) +
                      std::size_t(col)];
    }
};

/// Reads a HIPL file. `hint` big or little reads the data in that order; automatic decides it
/// from the values (docs/hipl.md) and says how in byte_order_note. Throws IoError (one line,
/// naming the file and, for header errors, the header line): not a HIPS file, a HIPS-2 header,
/// a truncated header, a bad number, an unsupported pixel format or bit packing, pixel data
/// shorter than frames x rows x cols x bytes, float data implausible in both byte orders.
HiplImage read_hipl(const std::string& path, ByteOrder hint = ByteOrder::automatic);

/// Reads the header only (values stays empty, byte_order automatic). Throws IoError.
HiplImage read_hipl_header(const std::string& path);

/// Writes a HIPL file: the HIPS-1 header as librat writes it (padded with NULs so that the data
/// start at a multiple of 4 bytes), then the values in `order` (big or little; byte data are
/// the same in both). The file is written to a temporary name in the same folder and renamed,
/// so a failure never leaves a half-written file over a good one. Throws IoError for an image
/// that cannot be written as given: inconsistent sizes, an unsupported pixel format, a value
/// that the format cannot hold exactly (integers) or at all (a finite value beyond float's
/// range), a header text that would not read back (a newline in a one-line field, a NUL, a
/// history line without its continuation mark, a description line "."), or a failing write.
void write_hipl(const std::string& path, const HiplImage& image, ByteOrder order = ByteOrder::big);

/// True if the file starts with the HIPS magic "HIPS" (HIPS-1 or HIPS-2); false if it does not
/// or cannot be read.
bool is_hipl_file(const std::string& path);

}  // namespace ararat::image
