// The choice of the DEM's team (team_choice.hpp). Touches only the TeamChoice.
#include "dem-node/physics/team_choice.hpp"

#include <algorithm>

namespace granair::dem::detail {

TeamChoice::TeamChoice(int most, bool adaptive, std::int64_t switch_every)
    : most_(std::max(most, 1)),
      adaptive_(adaptive && most > 1),
      switch_every_(switch_every),
      home_(adaptive_ ? 1 : most_) {}

double TeamChoice::wait() const {
    if (last_won_) return kFirstWait;
    return std::clamp(probe_cost_ / kBudget, kFirstWait, kMaxWait);
}

bool TeamChoice::record(std::int64_t steps, double seconds) {
    if (!adaptive_ || steps <= 0) return false;
    seconds = std::max(seconds, 0.0);
    steps_ += steps;
    if (switch_every_ > 0) {
        if (steps_ < switch_every_) return false;
        steps_ = 0;
        home_ = rival(home_);
        ++stats_.switches;
        return true;
    }
    seconds_ += seconds;
    if (!probing_) since_ += seconds;
    if (warming_) {
        warming_ = false;
        if (probing_) probe_cost_ += seconds;
        steps_ = 0;
        seconds_ = 0;
        return false;
    }
    const auto steps_done = static_cast<double>(steps_);
    const int before = team();
    // Losing: these steps took clearly longer than the other team's would have.
    const double rival_pace = pace(rival(before));
    const bool losing = steps_ >= kAbandonSteps && rival_pace > 0 &&
                        seconds_ > kAbandonRatio * steps_done * rival_pace;
    const bool full = probing_ ? seconds_ >= kProbeSeconds && steps_ >= kProbeSteps
                               : seconds_ >= kWindowSeconds && steps_ >= kWindowSteps;
    if (!losing && !full) return false;
    const double measured = seconds_ / steps_done;
    steps_ = 0;
    seconds_ = 0;
    if (probing_) {
        const double home_pace = pace(home_);
        pace(before) = measured;
        probing_ = false;
        last_won_ = measured < (1.0 - kMargin) * home_pace;
        if (last_won_) {
            home_ = before;
            ++stats_.switches;
        } else {
            probe_cost_ += std::max(0.0, steps_done * (measured - home_pace));
            warming_ = true;
        }
        return team() != before;
    }
    double& last = pace(home_);
    const bool slowed = last > 0 && measured > kSlowdown * last;
    last = measured;
    if (!losing && !(slowed && since_ >= wait() / 8) && since_ < wait()) return false;
    probing_ = true;
    warming_ = true;
    probe_cost_ = 0;
    since_ = 0;
    ++stats_.probes;
    return true;
}

}  // namespace granair::dem::detail
