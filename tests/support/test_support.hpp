#pragma once
// Support for multi-process tests: isolated temp dirs, child processes with a join timeout,
// waiting on conditions (never on sleeps), the paths of the programs under test, the coordinator
// run on a scene, and a function run in a child process.
#include <sys/types.h>

#include <chrono>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace granair::testing {

using namespace std::chrono_literals;

// Paths of the built programs (bin/ of the build tree) and of the source tree.
std::string bin(const std::string& program);      // e.g. bin("coordinator")
std::string source(const std::string& relative);  // e.g. source("configs/die_filling.yaml")

// A fresh directory under /tmp, removed with everything in it at destruction.
class TempDir {
  public:
    TempDir();
    ~TempDir();
    TempDir(const TempDir&) = delete;
    TempDir& operator=(const TempDir&) = delete;
    const std::string& path() const { return path_; }
    std::string operator/(const std::string& name) const { return path_ + "/" + name; }

  private:
    std::string path_;
};

// A child process; stdout and stderr go to `log_path` (or are inherited when empty).
// The destructor kills it (SIGKILL) if it still runs and reaps it, within a bounded time.
// Movable: the moved-from object owns no process.
class Process {
  public:
    Process(std::vector<std::string> argv, const std::string& log_path = {});
    ~Process();
    Process(Process&& other) noexcept;
    Process(const Process&) = delete;
    Process& operator=(const Process&) = delete;
    Process& operator=(Process&&) = delete;

    pid_t pid() const { return pid_; }
    // The exit code (or 128 + signal) once it has ended within `timeout`; nullopt otherwise.
    std::optional<int> wait(std::chrono::milliseconds timeout);
    bool running();
    void signal(int sig);
    std::string log() const;  // what it printed so far

  private:
    pid_t pid_ = -1;
    std::optional<int> code_;
    std::string log_path_;
};

// Polls `condition` every few milliseconds until it holds or `timeout` passes.
bool wait_until(const std::function<bool()>& condition, std::chrono::milliseconds timeout);

std::string read_file(const std::string& path);  // "" if missing
// The log's clock (s) on the line where `text` first appears ("[    1.073 s] coordinator: ..."):
// when the coordinator or a node said it. -1 if `text` is not in the log.
double log_clock_at(const std::string& log, const std::string& text);
void write_file(const std::string& path, const std::string& text);

// True while `pid` exists and is not a zombie.
bool process_exists(pid_t pid);

// The shared-memory segments of `pid` (/dev/shm/granair-<pid>-<n>, shm_pool.hpp).
std::vector<std::string> segments_of(pid_t pid);

// A POSIX shared-memory segment of the test, `bytes` long (zeros), created exclusively and
// unlinked at destruction unless already gone.
class ShmSegment {
  public:
    ShmSegment(std::string name, std::size_t bytes);
    ~ShmSegment();
    ShmSegment(const ShmSegment&) = delete;
    ShmSegment& operator=(const ShmSegment&) = delete;
    const std::string& name() const { return name_; }
    bool exists() const;

  private:
    std::string name_;
};

// ---- The coordinator on a scene ------------------------------------------------------------
// A run in its own TempDir `dir`: the outputs in dir/out, stdout and stderr in
// dir/coordinator.log. Call order: start_coordinator, then (after whatever the test does to the
// running processes) finish_run; or run_coordinator for both.

// What a coordinator run left behind.
struct SceneRun {
    std::optional<int> code;  // exit code (128 + signal); nullopt: it had not ended at the deadline
    double seconds = 0;       // from the start of the wait to the end (or to the deadline)
    std::string log;          // what it printed (dir/coordinator.log)
    nlohmann::json summary;   // dir/out/summary.json; null when it wrote none
};

// Writes `text` to dir/<name> and returns that path: a scene file for start_coordinator.
std::string write_scene(const TempDir& dir, const std::string& text,
                        const std::string& name = "scene.yaml");

// {"--set", sets[0], "--set", sets[1], ...}: the scene overrides as coordinator arguments.
std::vector<std::string> set_args(const std::vector<std::string>& sets);

// Starts build/.../bin/coordinator on the scene file `scene` with --out dir/out and
// --progress never, then `args` (e.g. set_args({"dem.dt=2e-5"}), {"--dem-node", "..."}).
Process start_coordinator(const TempDir& dir, const std::string& scene,
                          const std::vector<std::string>& args = {});

// Waits up to `deadline` for `coordinator` to end, then reads its log and summary. If it has not
// ended, code is nullopt; the Process's destructor kills it.
SceneRun finish_run(Process& coordinator, const TempDir& dir, std::chrono::milliseconds deadline);

// start_coordinator, then finish_run.
SceneRun run_coordinator(const TempDir& dir, const std::string& scene,
                         const std::vector<std::string>& args, std::chrono::milliseconds deadline);

// ---- A function in a child process ---------------------------------------------------------

// How a child of run_in_child ended: its pid, and its exit code (128 + signal), or nullopt when it
// was still running at the deadline (it was then killed and reaped).
struct ChildExit {
    pid_t pid = -1;
    std::optional<int> code;
};

// The exit code of a child whose body threw.
inline constexpr int kChildThrew = 125;

// Forks; the child runs `body` and ends with std::_Exit(its result) (or kChildThrew if it
// throws): no destructors of the objects it shares with the parent, no atexit handlers, as a
// process that crashed after `body` would end. `body` may also end the child itself with
// std::_Exit. The parent waits up to `deadline` for the child, then kills (SIGKILL) and reaps it.
ChildExit run_in_child(const std::function<int()>& body, std::chrono::milliseconds deadline);

}  // namespace granair::testing
