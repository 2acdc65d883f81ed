#pragma once
// Plain log lines on stderr: "[  12.345 s] dem: message". One process-wide sink; the prefix
// (process name) is set once in main(). Thread-safe: each line is written with one call.
#include <string>
#include <string_view>

#include "common/core/check.hpp"

namespace granair::core {

enum class LogLevel { debug = 0, info = 1, warn = 2, error = 3 };

void set_log_prefix(std::string prefix);
void set_log_level(LogLevel level);
LogLevel log_level();
void log_line(LogLevel level, std::string_view message);

template <typename... Parts>
void log_info(const Parts&... parts) {
    if (log_level() <= LogLevel::info) log_line(LogLevel::info, detail::concat(parts...));
}
template <typename... Parts>
void log_warn(const Parts&... parts) {
    if (log_level() <= LogLevel::warn) log_line(LogLevel::warn, detail::concat(parts...));
}
template <typename... Parts>
void log_error(const Parts&... parts) {
    log_line(LogLevel::error, detail::concat(parts...));
}
template <typename... Parts>
void log_debug(const Parts&... parts) {
    if (log_level() <= LogLevel::debug) log_line(LogLevel::debug, detail::concat(parts...));
}

// Seconds since the process started (steady clock).
double uptime_s();

}  // namespace granair::core
