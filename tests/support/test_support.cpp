#include "tests/support/test_support.hpp"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <thread>
#include <utility>

namespace granair::testing {

namespace {

// The exit code (or 128 + signal) of the child `pid` once it has ended within `timeout`;
// nullopt otherwise. Reaps it.
std::optional<int> wait_for_exit(pid_t pid, std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    do {
        int status = 0;
        if (::waitpid(pid, &status, WNOHANG) == pid)
            return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
        std::this_thread::sleep_for(2ms);  // polling a pid; there is no event to wait on
    } while (std::chrono::steady_clock::now() < deadline);
    return std::nullopt;
}

}  // namespace

std::string bin(const std::string& program) {
    return std::string(GRANAIR_BIN_DIR) + "/" + program;
}
std::string source(const std::string& relative) {
    return std::string(GRANAIR_SOURCE_DIR) + "/" + relative;
}

TempDir::TempDir() {
    char tmpl[] = "/tmp/granair-test-XXXXXX";
    if (!::mkdtemp(tmpl)) throw std::runtime_error("mkdtemp failed");
    path_ = tmpl;
}
TempDir::~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
}

Process::Process(std::vector<std::string> argv, const std::string& log_path) : log_path_(log_path) {
    std::vector<char*> args;
    for (auto& a : argv)
        args.push_back(a.data());
    args.push_back(nullptr);
    pid_ = ::fork();
    if (pid_ < 0) throw std::runtime_error("fork failed");
    if (pid_ == 0) {
        if (!log_path.empty()) {
            const int fd = ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
            if (fd >= 0) {
                ::dup2(fd, 1);
                ::dup2(fd, 2);
                ::close(fd);
            }
        }
        const int null = ::open("/dev/null", O_RDONLY);
        if (null >= 0) ::dup2(null, 0);
        ::execv(args[0], args.data());
        ::_exit(127);
    }
}

Process::Process(Process&& other) noexcept
    : pid_(std::exchange(other.pid_, -1)),
      code_(other.code_),
      log_path_(std::move(other.log_path_)) {}

Process::~Process() {
    if (pid_ > 0 && !code_) {
        ::kill(pid_, SIGKILL);
        wait(5000ms);
    }
}

std::optional<int> Process::wait(std::chrono::milliseconds timeout) {
    if (!code_ && pid_ > 0) code_ = wait_for_exit(pid_, timeout);
    return code_;
}

bool Process::running() {
    return !wait(0ms).has_value();
}
void Process::signal(int sig) {
    if (pid_ > 0 && !code_) ::kill(pid_, sig);
}
std::string Process::log() const {
    return read_file(log_path_);
}

bool wait_until(const std::function<bool()>& condition, std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
        if (condition()) return true;
        std::this_thread::sleep_for(5ms);
    }
    return condition();
}

std::string read_file(const std::string& path) {
    std::ifstream in(path);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

double log_clock_at(const std::string& log, const std::string& text) {
    const auto at = log.find(text);
    if (at == std::string::npos) return -1;
    const auto open = log.rfind('[', at);
    return open == std::string::npos ? -1 : std::stod(log.substr(open + 1));
}

void write_file(const std::string& path, const std::string& text) {
    std::ofstream out(path);
    out << text;
}

ShmSegment::ShmSegment(std::string name, std::size_t bytes) : name_(std::move(name)) {
    const int fd = ::shm_open(name_.c_str(), O_RDWR | O_CREAT | O_EXCL, 0600);
    if (fd < 0) throw std::runtime_error("cannot create shared memory " + name_);
    const bool sized = ::ftruncate(fd, static_cast<off_t>(bytes)) == 0;
    ::close(fd);
    if (!sized) throw std::runtime_error("cannot size shared memory " + name_);
}

ShmSegment::~ShmSegment() {
    ::shm_unlink(name_.c_str());
}

bool ShmSegment::exists() const {
    const int fd = ::shm_open(name_.c_str(), O_RDONLY, 0);
    if (fd >= 0) ::close(fd);
    return fd >= 0;
}

bool process_exists(pid_t pid) {
    if (::kill(pid, 0) != 0) return false;
    std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
    std::string content((std::istreambuf_iterator<char>(stat)), {});
    const auto close = content.rfind(')');
    return close == std::string::npos || close + 2 >= content.size() || content[close + 2] != 'Z';
}

std::vector<std::string> segments_of(pid_t pid) {
    std::vector<std::string> out;
    const std::string prefix = "granair-" + std::to_string(pid) + "-";
    for (const auto& e : std::filesystem::directory_iterator("/dev/shm"))
        if (e.path().filename().string().rfind(prefix, 0) == 0) out.push_back(e.path());
    return out;
}

std::string write_scene(const TempDir& dir, const std::string& text, const std::string& name) {
    const std::string path = dir / name;
    write_file(path, text);
    return path;
}

std::vector<std::string> set_args(const std::vector<std::string>& sets) {
    std::vector<std::string> args;
    for (const auto& s : sets)
        args.insert(args.end(), {"--set", s});
    return args;
}

Process start_coordinator(const TempDir& dir, const std::string& scene,
                          const std::vector<std::string>& args) {
    std::vector<std::string> argv = {bin("coordinator"), scene,        "--out",
                                     dir / "out",        "--progress", "never"};
    argv.insert(argv.end(), args.begin(), args.end());
    return Process(std::move(argv), dir / "coordinator.log");
}

SceneRun finish_run(Process& coordinator, const TempDir& dir, std::chrono::milliseconds deadline) {
    SceneRun r;
    const auto t0 = std::chrono::steady_clock::now();
    r.code = coordinator.wait(deadline);
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    r.log = coordinator.log();
    const std::string summary = read_file(dir / "out/summary.json");
    if (!summary.empty()) r.summary = nlohmann::json::parse(summary);
    return r;
}

SceneRun run_coordinator(const TempDir& dir, const std::string& scene,
                         const std::vector<std::string>& args, std::chrono::milliseconds deadline) {
    Process coordinator = start_coordinator(dir, scene, args);
    return finish_run(coordinator, dir, deadline);
}

ChildExit run_in_child(const std::function<int()>& body, std::chrono::milliseconds deadline) {
    ChildExit child;
    child.pid = ::fork();
    if (child.pid < 0) throw std::runtime_error("fork failed");
    if (child.pid == 0) {
        int code = kChildThrew;
        try {
            code = body();
        } catch (...) {
        }
        std::_Exit(code);
    }
    child.code = wait_for_exit(child.pid, deadline);
    if (!child.code) {
        ::kill(child.pid, SIGKILL);
        wait_for_exit(child.pid, 5000ms);
    }
    return child;
}

}  // namespace granair::testing
