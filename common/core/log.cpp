#include "common/core/log.hpp"

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <mutex>

namespace granair::core {
namespace {
const auto g_start = std::chrono::steady_clock::now();
std::atomic<LogLevel> g_level{LogLevel::info};
std::mutex g_mutex;
std::string g_prefix = "granair";  // guarded by g_mutex
}  // namespace

void set_log_prefix(std::string prefix) {
    std::lock_guard lock(g_mutex);
    g_prefix = std::move(prefix);
}
void set_log_level(LogLevel level) {
    g_level = level;
}
LogLevel log_level() {
    return g_level;
}

double uptime_s() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - g_start).count();
}

void log_line(LogLevel level, std::string_view message) {
    static constexpr const char* tags[] = {"debug: ", "", "warning: ", "error: "};
    std::string line;
    {
        std::lock_guard lock(g_mutex);
        char stamp[32];
        std::snprintf(stamp, sizeof stamp, "[%9.3f s] ", uptime_s());
        line = std::string(stamp) + g_prefix + ": " + tags[static_cast<int>(level)] +
               std::string(message) + "\n";
    }
    // One write() per line so lines of several processes sharing a terminal do not interleave.
    [[maybe_unused]] auto n = ::write(STDERR_FILENO, line.data(), line.size());
}

}  // namespace granair::core
