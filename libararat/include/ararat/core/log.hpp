#pragma once
/// \file
/// The library never prints: it hands messages to a sink that the application installs.
#include <functional>
#include <string_view>
#include <utility>

namespace ararat {

enum class LogLevel { debug, info, warning };

/// A message sink; the default discards everything. Not called from the hot path.
using LogSink = std::function<void(LogLevel, std::string_view)>;

class Logger {
public:
    Logger() = default;
    explicit Logger(LogSink sink) : sink_(std::move(sink)) {}
    void operator()(LogLevel level, std::string_view msg) const {
        if (sink_) sink_(level, msg);
    }
    void warn(std::string_view msg) const { (*this)(LogLevel::warning, msg); }
    void info(std::string_view msg) const { (*this)(LogLevel::info, msg); }

private:
    LogSink sink_;
};

}  // namespace ararat
