#pragma once
// How a run ends early. RunError: a fault the coordinator detected (a node failed, broke the
// protocol or went silent; a deadline passed; an interrupt), carrying the message the user
// sees and the run's status for summary.json. InternalError: the coordinator's own mistake
// (an illegal node-state transition), never caused by a node or the scene. The interrupt
// flag: set by the SIGINT / SIGTERM handlers (install_interrupt_handlers, session.hpp), read
// by every wait of the run.
#include <stdexcept>
#include <string>

#include "common/core/check.hpp"

namespace granair::coordinator {

class RunError : public core::Error {
  public:
    // status: "failed", "output_failed" (writing results.h5 failed) or "interrupted"
    // (summary.json status; exit code 3, 3 or 4).
    explicit RunError(const std::string& message, std::string status = "failed")
        : core::Error(message), status_(std::move(status)) {}
    const std::string& status() const { return status_; }

  private:
    std::string status_;
};

// A programmer error in the coordinator. Thrown (not asserted) so that release builds, too,
// end the run with a message, shut the nodes down and write summary.json.
class InternalError : public std::logic_error {
  public:
    explicit InternalError(const std::string& what)
        : std::logic_error("internal error in the coordinator: " + what) {}
};

// The signal number of a pending SIGINT / SIGTERM, 0 if none arrived.
int pending_interrupt();

}  // namespace granair::coordinator
