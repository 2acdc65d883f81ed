#pragma once
// Progress of a run. On a terminal (stderr is a tty): one line rewritten in place, at most
// 5 times a second: "sim 0.0123/0.0500 s  24.6%  ETA 12 s  5.2e+03 steps/s". Otherwise a
// plain log line every 10% of the run.
#include <chrono>
#include <cstdint>

#include "coordinator/session.hpp"

namespace granair::coordinator {

class ProgressLine {
  public:
    void start(ProgressMode mode, double duration_s, std::int64_t end_tick);
    void update(std::int64_t tick);
    void finish();  // ends the terminal line

  private:
    bool active_ = false, tty_ = false, open_line_ = false;
    double duration_ = 0;
    std::int64_t end_tick_ = 0;
    int last_decile_ = 0;
    std::chrono::steady_clock::time_point start_{}, last_draw_{};
};

}  // namespace granair::coordinator
