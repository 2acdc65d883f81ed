#pragma once
// A child process the coordinator started (a node). RAII: the destructor ends and reaps it.
// The child gets PR_SET_PDEATHSIG = SIGKILL, so it cannot outlive a coordinator that dies.
#include <sys/types.h>

#include <chrono>
#include <optional>
#include <string>
#include <vector>

namespace granair::coordinator {

class ChildProcess {
  public:
    // Starts argv[0] (a path) with argv. Throws core::Error naming the program if it cannot.
    // `env`: NAME=VALUE entries set on top of this process's environment.
    explicit ChildProcess(std::vector<std::string> argv, std::vector<std::string> env = {});
    ~ChildProcess();
    ChildProcess(const ChildProcess&) = delete;
    ChildProcess& operator=(const ChildProcess&) = delete;

    pid_t pid() const { return pid_; }
    const std::string& program() const { return argv_.front(); }

    // Non-blocking: the exit status once the child has ended (it is then reaped).
    std::optional<int> poll();
    // "exited with code 3", "was killed by signal 9 (Killed)"
    std::string describe_exit() const;
    bool exited() const { return status_.has_value(); }

    // Waits up to `grace` for the child to exit, then sends SIGKILL and reaps it.
    void wait_or_kill(std::chrono::milliseconds grace);

  private:
    std::vector<std::string> argv_;
    pid_t pid_ = -1;
    std::optional<int> status_;  // raw waitpid status
};

}  // namespace granair::coordinator
