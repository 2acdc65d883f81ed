// Reclaiming the ipc folders and shared-memory segments of dead runs (stale_reclaim.hpp).
#include "coordinator/stale_reclaim.hpp"

#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <optional>
#include <string_view>

namespace granair::coordinator {
namespace {

namespace fs = std::filesystem;
constexpr const char* kOwnerFile = "owner.pid";

// The digits of `s` as a number, or nullopt if `s` is not all digits.
std::optional<long> all_digits(std::string_view s) {
    if (s.empty() || s.size() > 9) return std::nullopt;
    long v = 0;
    for (char c : s) {
        if (c < '0' || c > '9') return std::nullopt;
        v = v * 10 + (c - '0');
    }
    return v;
}

// A pid as a name writes it: digits, above 0 (kill(0, ...) would mean the process group).
std::optional<long> pid_of(std::string_view s) {
    const auto v = all_digits(s);
    return v && *v > 0 ? v : std::nullopt;
}

bool owned_by_me(const fs::path& p) {
    struct stat st {};
    return ::lstat(p.c_str(), &st) == 0 && st.st_uid == ::geteuid();
}

// "granair-<pid>-<n>" -> pid.
std::optional<long> segment_pid(std::string_view name) {
    constexpr std::string_view prefix = "granair-";
    if (name.substr(0, prefix.size()) != prefix) return std::nullopt;
    name.remove_prefix(prefix.size());
    const auto dash = name.find('-');
    if (dash == std::string_view::npos || !all_digits(name.substr(dash + 1))) return std::nullopt;
    return pid_of(name.substr(0, dash));
}

// /tmp/granair-XXXXXX (mkdtemp's six characters) -> the pid in its owner.pid.
std::optional<long> ipc_dir_pid(const fs::path& dir) {
    const std::string name = dir.filename().string();
    if (name.size() != 14 || name.rfind("granair-", 0) != 0) return std::nullopt;
    std::error_code ec;
    if (!fs::is_directory(fs::symlink_status(dir, ec))) return std::nullopt;
    std::ifstream in(dir / kOwnerFile);
    std::string text;
    if (!(in >> text)) return std::nullopt;
    return pid_of(text);
}

}  // namespace

void mark_ipc_dir(const std::string& dir) {
    std::ofstream(dir + "/" + kOwnerFile) << ::getpid() << "\n";
}

bool process_dead(long pid) {
    if (::kill(static_cast<pid_t>(pid), 0) != 0) return errno == ESRCH;
    // A zombie has ended (its parent has not reaped it yet, and its pid cannot be reused
    // until then): "pid (comm) Z ..." in /proc/<pid>/stat, the state after the last ')'.
    // getline, not an istreambuf_iterator: a process that ends between the kill and the read
    // makes read(2) fail with ESRCH, which getline turns into a failed stream and the iterator
    // into an uncaught std::ios_base::failure.
    std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
    std::string text;
    if (!std::getline(stat, text)) return ::kill(static_cast<pid_t>(pid), 0) != 0;
    const auto close = text.rfind(')');
    return close != std::string::npos && close + 2 < text.size() && text[close + 2] == 'Z';
}

Reclaimed reclaim_stale(const std::string& tmp, const std::string& shm) {
    Reclaimed r;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(tmp, ec)) {
        const auto pid = ipc_dir_pid(e.path());
        if (!pid || !owned_by_me(e.path()) || !process_dead(*pid)) continue;
        std::error_code rm;
        if (fs::remove_all(e.path(), rm) > 0 && !rm) ++r.ipc_dirs;
    }
    for (const auto& e : fs::directory_iterator(shm, ec)) {
        const std::string name = e.path().filename().string();
        const auto pid = segment_pid(name);
        if (!pid || !owned_by_me(e.path()) || !process_dead(*pid)) continue;
        std::error_code rm;
        if (fs::remove(e.path(), rm) && !rm) ++r.segments;
    }
    return r;
}

}  // namespace granair::coordinator
