// Starting, polling and reaping a node process (child_process.hpp).
#include "coordinator/child_process.hpp"

#include <fcntl.h>
#include <linux/close_range.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string_view>
#include <thread>

#include "common/core/check.hpp"

namespace granair::coordinator {

ChildProcess::ChildProcess(std::vector<std::string> argv, std::vector<std::string> env)
    : argv_(std::move(argv)) {
    core::check(!argv_.empty(), "no program to start");
    std::vector<char*> args;
    for (auto& a : argv_)
        args.push_back(a.data());
    args.push_back(nullptr);
    // The environment is built before fork: the child of a threaded process may not allocate.
    std::vector<char*> envp;
    for (auto& e : env)
        envp.push_back(e.data());
    for (char** e = environ; *e; ++e) {
        const std::string_view var(*e);
        const auto name = var.substr(0, var.find('=') + 1);
        if (std::none_of(env.begin(), env.end(),
                         [&](const std::string& x) { return x.starts_with(name); }))
            envp.push_back(*e);
    }
    envp.push_back(nullptr);
    // A pipe with close-on-exec tells the parent whether exec succeeded.
    int fds[2];
    core::check(::pipe2(fds, O_CLOEXEC) == 0, "pipe: ", std::strerror(errno));
    const pid_t parent = ::getpid();
    pid_ = ::fork();
    core::check(pid_ >= 0, "cannot start '", argv_[0], "': fork: ", std::strerror(errno));
    if (pid_ == 0) {
        ::close(fds[0]);
        ::prctl(PR_SET_PDEATHSIG, SIGKILL);
        if (::getppid() != parent) ::_exit(127);  // the parent died before prctl
        // The node gets none of the coordinator's files (results.h5, sockets, the lock): every
        // descriptor above stderr closes at exec, whoever opened it without O_CLOEXEC.
        if (::close_range(3, ~0U, CLOSE_RANGE_CLOEXEC) != 0)
            for (int fd = 3; fd < 65536; ++fd)
                ::fcntl(fd, F_SETFD, FD_CLOEXEC);
        ::execve(args[0], args.data(), envp.data());
        const int err = errno;
        [[maybe_unused]] auto n = ::write(fds[1], &err, sizeof err);
        ::_exit(127);
    }
    ::close(fds[1]);
    int err = 0;
    const auto n = ::read(fds[0], &err, sizeof err);
    ::close(fds[0]);
    if (n == static_cast<ssize_t>(sizeof err)) {
        int status = 0;
        ::waitpid(pid_, &status, 0);
        pid_ = -1;
        throw core::Error(std::string("cannot start '") + argv_[0] + "': " + std::strerror(err));
    }
}

ChildProcess::~ChildProcess() {
    if (pid_ > 0 && !status_) wait_or_kill(std::chrono::milliseconds(2000));
}

std::optional<int> ChildProcess::poll() {
    if (status_ || pid_ <= 0) return status_;
    int status = 0;
    const pid_t r = ::waitpid(pid_, &status, WNOHANG);
    if (r == pid_) status_ = status;
    return status_;
}

std::string ChildProcess::describe_exit() const {
    if (!status_) return "is running";
    const int s = *status_;
    if (WIFEXITED(s)) return "exited with code " + std::to_string(WEXITSTATUS(s));
    if (WIFSIGNALED(s))
        return "was killed by signal " + std::to_string(WTERMSIG(s)) + " (" +
               ::strsignal(WTERMSIG(s)) + ")";
    return "ended (status " + std::to_string(s) + ")";
}

namespace {

// Every process's parent, from /proc/<pid>/stat (its 4th field, after the command name in
// parentheses, which may itself hold spaces and parentheses).
std::map<pid_t, pid_t> parents() {
    std::map<pid_t, pid_t> out;
    std::error_code ec;
    for (const auto& e : std::filesystem::directory_iterator("/proc", ec)) {
        const std::string name = e.path().filename().string();
        if (name.empty() || !std::all_of(name.begin(), name.end(), ::isdigit)) continue;
        std::ifstream in(e.path() / "stat");
        std::string stat;
        if (!std::getline(in, stat)) continue;  // it ended meanwhile
        const auto close = stat.rfind(')');
        if (close == std::string::npos) continue;
        std::istringstream rest(stat.substr(close + 1));
        char state = 0;
        long ppid = 0;
        if (rest >> state >> ppid)
            out[static_cast<pid_t>(std::stol(name))] = static_cast<pid_t>(ppid);
    }
    return out;
}

// The processes below `root`, parents before their children.
std::vector<pid_t> descendants(pid_t root) {
    const auto parent = parents();
    std::vector<pid_t> out{root};
    for (std::size_t i = 0; i < out.size(); ++i)
        for (const auto& [pid, ppid] : parent)
            if (ppid == out[i]) out.push_back(pid);
    out.erase(out.begin());
    return out;
}

}  // namespace

bool ChildProcess::is_self_or_descendant(pid_t pid) const {
    if (pid_ <= 0 || status_) return false;
    if (pid == pid_) return true;
    const auto below = descendants(pid_);
    return std::find(below.begin(), below.end(), pid) != below.end();
}

void ChildProcess::wait_or_kill(std::chrono::milliseconds grace) {
    const auto deadline = std::chrono::steady_clock::now() + grace;
    while (!poll() && std::chrono::steady_clock::now() < deadline)
        std::this_thread::sleep_for(std::chrono::milliseconds(5));  // polling a pid, no socket
    if (!status_ && pid_ > 0) {
        // Those below it first, found while it still holds them (killed, it leaves them to init).
        // A pid that ended and was reused between the scan and the kill would have to be this
        // process tree's again: the children of a live process are not reaped by others.
        for (pid_t p : descendants(pid_))
            ::kill(p, SIGKILL);
        ::kill(pid_, SIGKILL);
        int status = 0;
        if (::waitpid(pid_, &status, 0) == pid_) status_ = status;
    }
}

}  // namespace granair::coordinator
