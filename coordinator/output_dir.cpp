// The output folders and the lock on --out (output_dir.hpp).
#include "coordinator/output_dir.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <string>

#include "common/core/check.hpp"

namespace granair::coordinator {
namespace {

std::string host_name() {
    char buf[256] = {};
    if (gethostname(buf, sizeof buf - 1) != 0) return "?";
    return buf;
}

std::string utc_now() {
    const std::time_t now = std::time(nullptr);
    std::tm tm{};
    gmtime_r(&now, &tm);
    char buf[32];
    std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
    return buf;
}

// The holder's line of the lock file ("pid 123 on host h since 2026-12-23T23:00:00Z"), or
// "an unknown process" when it wrote none yet.
std::string holder(int fd) {
    char buf[512] = {};
    const ssize_t n = pread(fd, buf, sizeof buf - 1, 0);
    std::string text = n > 0 ? std::string(buf, static_cast<std::size_t>(n)) : "";
    while (!text.empty() && (text.back() == '\n' || text.back() == '\r'))
        text.pop_back();
    return text.empty() ? "an unknown process" : text;
}

}  // namespace

void prepare_dir(const std::string& dir, const std::string& option) {
    namespace fs = std::filesystem;
    core::check_input(!dir.empty(), option, ": the folder name is empty");
    std::error_code ec;
    if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
        throw core::InputError(option + " " + dir + ": exists and is not a folder");
    fs::create_directories(dir, ec);
    if (ec)
        throw core::InputError(option + " " + dir + ": cannot create the folder: " + ec.message());
    if (access(dir.c_str(), W_OK | X_OK) != 0)
        throw core::InputError(option + " " + dir +
                               ": cannot write in the folder: " + std::strerror(errno));
}

OutputLock::OutputLock(const std::string& dir, const std::string& option) {
    prepare_dir(dir, option);
    const std::string path = dir + "/" + kFileName;
    fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd_ < 0)
        throw core::InputError(option + " " + dir + ": cannot open the lock file " + path + ": " +
                               std::strerror(errno));
    if (flock(fd_, LOCK_EX | LOCK_NB) != 0) {
        const int err = errno;
        const std::string who = holder(fd_);
        ::close(fd_);
        fd_ = -1;
        if (err == EWOULDBLOCK)
            throw core::InputError(option + " " + dir + ": in use by another coordinator (" + who +
                                   "; lock file " + path +
                                   "); wait for it to end, or choose another folder");
        throw core::InputError(option + " " + dir + ": cannot lock " + path + ": " +
                               std::strerror(err));
    }
    const std::string text = "coordinator pid " + std::to_string(getpid()) + " on host " +
                             host_name() + " since " + utc_now() + "\n";
    // What the file says is for messages only; the lock is the flock, so a failed write
    // (a full disk) does not stop the run here: the results' own writes will report it.
    if (ftruncate(fd_, 0) == 0) {
        [[maybe_unused]] const ssize_t n = pwrite(fd_, text.data(), text.size(), 0);
    }
}

OutputLock::~OutputLock() {
    if (fd_ >= 0) ::close(fd_);  // releases the flock
}

}  // namespace granair::coordinator
