#pragma once
// Plain log lines on stderr: "[  12.345 s] dem: message". One process-wide sink; the prefix
// (process name) is set once in main(). Thread-safe: each line is written with one call.
#include <atomic>
#include <cstdint>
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

// A count of like events whose warnings are bounded: the first `first` are logged, then every
// `every`th. Thread-safe (ZeroMQ's handler threads, protobuf's log handler).
class BoundedCount {
  public:
    constexpr BoundedCount(std::uint64_t first, std::uint64_t every)
        : first_(first), every_(every) {}
    // Counts one event; returns the count so far if this one is to be logged, else 0.
    std::uint64_t count() {
        const auto n = ++n_;
        return n <= first_ || n % every_ == 0 ? n : 0;
    }
    std::uint64_t first() const { return first_; }

  private:
    std::uint64_t first_, every_;
    std::atomic<std::uint64_t> n_{0};
};

}  // namespace granair::core
