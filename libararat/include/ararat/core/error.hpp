#pragma once
/// \file
/// Typed errors. Loaders throw these; the library never exits or prints. what() is the one-line
/// message users see: "file:line: message" (or "file: message" when no line applies).
#include <stdexcept>
#include <string>
#include <utility>

namespace ararat {

class Error : public std::runtime_error {
public:
    Error(std::string file, int line, const std::string& message)
        : std::runtime_error(format(file, line, message)), file_(std::move(file)), line_(line),
          message_(message) {}
    explicit Error(const std::string& message) : Error({}, 0, message) {}
    /// The file the error is about ("" if none) and its 1-based line (0 if none).
    const std::string& file() const noexcept { return file_; }
    int line() const noexcept { return line_; }
    /// The message without the location prefix.
    const std::string& message() const noexcept { return message_; }

private:
    static std::string format(const std::string& file, int line, const std::string& message) {
        if (file.empty()) return message;
        if (line <= 0) return file + ": " + message;
        return file + ":" + std::to_string(line) + ": " + message;
    }
    std::string file_;
    int line_;
    std::string message_;
};

/// Malformed scene, material library or image content.
class ParseError : public Error { public: using Error::Error; };
/// Invalid job description (unknown key, wrong type, out-of-range value).
class JobError : public Error { public: using Error::Error; };
/// A file that cannot be opened, read or written.
class IoError : public Error { public: using Error::Error; };
/// Geometry rejected at load (degenerate primitive, singular transform).
class GeometryError : public Error { public: using Error::Error; };
/// A render stopped before it finished (a signal, Ctrl-C, a caller's stop flag); nothing was
/// written.
class Interrupted : public Error { public: using Error::Error; };

}  // namespace ararat
