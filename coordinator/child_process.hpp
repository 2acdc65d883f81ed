#pragma once
// A child process the coordinator started (a node). RAII: the destructor ends and reaps it.
// The child gets PR_SET_PDEATHSIG = SIGKILL, so it cannot outlive a coordinator that dies (the
// processes it starts in turn, such as mpirun's ranks, are not covered: a node notices the
// coordinator's silence by its heartbeats, docs/writing-a-node.md).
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

    // Waits up to `grace` for the child to exit, then sends SIGKILL to it and to every process
    // below it (the ranks an mpirun started, which SIGKILL to mpirun would leave running, each
    // in a process group of its own), and reaps it.
    void wait_or_kill(std::chrono::milliseconds grace);

    // Whether `pid` is this child or a process below it (its child, theirs, ...), now.
    bool is_self_or_descendant(pid_t pid) const;

  private:
    std::vector<std::string> argv_;
    pid_t pid_ = -1;
    std::optional<int> status_;  // raw waitpid status
};

}  // namespace granair::coordinator
