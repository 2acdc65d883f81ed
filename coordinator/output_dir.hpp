#pragma once
// The output folders, made ready before any node starts: --out and --trace are created if
// missing and must be writable folders, and --out is locked for the run, so that a second
// coordinator on the same folder (a run, or a restart from it) cannot truncate what the first
// one is writing. Every refusal is a core::InputError naming the option and the path (exit 2).
//
// The lock: flock(2) on DIR/.lock, taken before anything else in DIR is touched and held until
// the OutputLock is destroyed or the process ends (a coordinator killed with -9 releases it;
// the descriptor is close-on-exec, so the nodes never hold it). The file says who holds it
// (pid, host, start time), which the refused coordinator's message names. The file itself is
// left in place: removing it would let a third coordinator lock a fresh file beside a waiting
// one.
#include <string>

namespace granair::coordinator {

// Creates `dir` (and its parents) if missing; refuses a path that is not a folder, or one this
// process cannot write. `option` ("--out", "--trace") names it in messages.
void prepare_dir(const std::string& dir, const std::string& option);

class OutputLock {
  public:
    // prepare_dir(dir, option), then takes the lock, or throws core::InputError naming its
    // holder.
    OutputLock(const std::string& dir, const std::string& option = "--out");
    ~OutputLock();
    OutputLock(const OutputLock&) = delete;
    OutputLock& operator=(const OutputLock&) = delete;

    static constexpr const char* kFileName = ".lock";

  private:
    int fd_ = -1;
};

}  // namespace granair::coordinator
