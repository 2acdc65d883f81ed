// The interrupt flag and its signal handlers (fault.hpp, session.hpp).
#include "coordinator/fault.hpp"

#include <atomic>
#include <csignal>

#include "coordinator/session.hpp"

namespace granair::coordinator {
namespace {

std::atomic<int> g_interrupt_signal{0};
extern "C" void on_interrupt(int sig) {
    g_interrupt_signal = sig;
}

}  // namespace

int pending_interrupt() {
    return g_interrupt_signal.load();
}

void install_interrupt_handlers() {
    struct sigaction sa {};
    sa.sa_handler = on_interrupt;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, nullptr);
    sigaction(SIGTERM, &sa, nullptr);
    std::signal(SIGPIPE, SIG_IGN);
    // A write past the file-size limit (RLIMIT_FSIZE) then fails with EFBIG, which the
    // recorder reports, instead of killing the coordinator without a word.
    std::signal(SIGXFSZ, SIG_IGN);
}

}  // namespace granair::coordinator
