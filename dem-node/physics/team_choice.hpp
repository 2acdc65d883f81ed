#pragma once
// How many threads the DEM's next steps run on (DemParameters::adaptive_threads), from the wall
// time its last steps took. Owns TeamChoice; the integrator records each step's time, and a
// change of team makes it rebuild the lists on the new team (neighbor_build.cpp).
//
// Why: the DEM's threads meet several times a step. On a machine where another process shares a
// core, the thread that waits for a descheduled partner loses the partner's time slice every
// step, and two threads run several times slower than one. Two teams are candidates, all the
// threads and one: the choice runs on the team that measured faster (the home team) and now and
// then measures the other for a short probe, since load comes and goes. A probe that is clearly
// losing ends after a step; the next waits until the time the last one lost (its steps beyond the
// home team's pace, and the rebuilds of both switches) is kBudget of the time run since, so
// probing costs about that fraction on any machine. A home team that slows down by a quarter, or
// falls behind the other's last pace, is probed against sooner.
#include <cstdint>

namespace granair::dem::detail {

class TeamChoice {
  public:
    // A window of steps on the home team ends after this much wall time and this many steps, a
    // probe after kProbeSeconds and kProbeSteps; either ends early once its steps have taken
    // kAbandonRatio times what the other team's would have (from kAbandonSteps on), and a home
    // window that ends so calls a probe of the other team at once.
    static constexpr double kWindowSeconds = 0.05;
    static constexpr std::int64_t kWindowSteps = 8;
    static constexpr double kProbeSeconds = 0.02;
    static constexpr std::int64_t kProbeSteps = 4;
    static constexpr double kAbandonRatio = 1.5;
    static constexpr std::int64_t kAbandonSteps = 1;
    // The probed team takes over only when faster by this fraction (against timing noise).
    static constexpr double kMargin = 0.05;
    // A home window this much slower than the one before calls a probe (after an eighth of the
    // wait).
    static constexpr double kSlowdown = 1.25;
    // The share of the run's time that lost probes may cost, and the bounds of the wait between
    // probes (seconds run on the home team).
    static constexpr double kBudget = 0.01;
    static constexpr double kFirstWait = 0.1;
    static constexpr double kMaxWait = 60.0;

    // most: the model's threads; adaptive false (or most 1): always most. Adaptive, the first
    // home team is one thread (the cheap one to be wrong about), the first probe after
    // kFirstWait.
    // switch_every > 0 (tests of the switch itself): adaptive, change the team every that many
    // steps whatever they took.
    TeamChoice(int most, bool adaptive, std::int64_t switch_every = 0);

    // The team the next steps run on.
    int team() const { return probing_ ? rival(home_) : home_; }
    // Records `steps` steps that took `seconds` of wall time on team(); returns true where
    // team() changed. The first steps after a change are not measured (the new team's threads
    // wake and fill their caches): a probe's they count towards its cost.
    bool record(std::int64_t steps, double seconds);
    // Records the wall time of the rebuild that took a new team up (a cost of the probe).
    void switched(double seconds) { probe_cost_ += seconds; }

    struct Stats {
        std::int64_t probes = 0;    // probes run
        std::int64_t switches = 0;  // probes won: the home team changed
        // Seconds per step last measured on one thread and on all (0: not yet).
        double one = 0, all = 0;
    };
    const Stats& stats() const { return stats_; }

  private:
    int rival(int team) const { return team == 1 ? most_ : 1; }
    double& pace(int team) { return team == 1 ? stats_.one : stats_.all; }
    double wait() const;

    int most_;
    bool adaptive_;
    std::int64_t switch_every_;
    int home_;
    bool probing_ = false;
    bool warming_ = false;    // the next step is the first on a new team: not measured
    bool last_won_ = true;    // the last probe took over (or none ran yet)
    double probe_cost_ = 0;   // seconds the last probe lost
    double since_ = 0;        // seconds on the home team since the last probe
    std::int64_t steps_ = 0;  // of the current window or probe
    double seconds_ = 0;
    Stats stats_;
};

}  // namespace granair::dem::detail
