// dem_pour_bench: cost of the DEM (dem-node/physics/dem_model.hpp) on a pour of 1 mm spheres into
// a box, the same pour that bench/liggghts/pour.in runs in LIGGGHTS.
//
// The pour: N spheres (d = 1 mm, rho = 2500 kg/m^3) from particle_filling's fill() in a region of
// `layers` lattice layers on the floor of a box of five walls (the floor z = 0 and the planes
// x = 0, x = lx, y = 0, y = ly), footprint nx x nx sites with nx = ceil(sqrt(N / layers)), so the
// bed height is the same at every N and the footprint grows with N. Each particle starts with a
// random velocity, uniform in [-v0, v0] per axis (seeded), and falls under gravity: the lattice
// collapses, the particles collide with each other and the walls and settle into a bed.
// Contacts: Hooke with tangential history (contact_model.hpp), k_n, k_t, e, mu. LIGGGHTS's
// hooke/stiffness with absolute damping takes the damping coefficients themselves; this program
// prints them (--write-liggghts). Particle-wall pairs: LIGGGHTS uses the particle-particle
// coefficients gamma_n, gamma_t (computed with m_eff = m/2) for walls too, while our law takes
// m_eff = m against a wall, so the wall pairing here gets the restitution e_w whose damping ratio
// is zeta(e)/sqrt(2): the same damping coefficients, hence the same forces, as in LIGGGHTS.
//
// Timed: only DemModel::steps(), `--steps` of them after `--warmup` untimed ones; the model's
// construction (neighbour grid, first forces) is not timed. With --reps R the whole run (setup
// included, untimed) is repeated and the fastest is reported (on a shared machine other processes
// only ever slow a run down), with the median beside it.
//
// State: a hash of the final positions, velocities and spins (by id), printed and in the JSON,
// to check that a change to the DEM step kept its numbers bit for bit.
//
// Memory: the process's resident set before anything is allocated and its peak (VmHWM) at the end.
//
// Usage: dem_pour_bench [--particles N] [--steps S] [--warmup W] [--threads T] [--reps R]
//                       [--balance speed|work] [--team fixed|adaptive] [--dashpot
//                       half_step|implicit] [--json FILE]
//                       [--write-liggghts FILE]
#include <sys/resource.h>

#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "common/geometry/primitives.hpp"
#include "dem-node/physics/contact_model.hpp"
#include "dem-node/physics/dem_model.hpp"
#include "dem-node/physics/particle_filling.hpp"

using namespace granair;
using Clock = std::chrono::steady_clock;

namespace {

struct Options {
    std::int64_t particles = 20000;
    int layers = 10;
    double gap = 0.05;       // fill()'s lattice gap: spacing = d (1 + gap)
    double v0 = 0.5;         // m/s, initial velocities uniform in [-v0, v0] per axis
    double radius = 0.5e-3;  // m
    double density = 2500;   // kg/m^3
    double k_n = 2000;       // N/m
    double k_t = 0;          // N/m; 0: 2/7 k_n
    double e = 0.5;
    double mu = 0.5;
    double dt = 2e-6;    // s
    double skin = 1e-4;  // m, 0.1 d (LIGGGHTS: neighbor 1e-4 bin)
    std::int64_t steps = 2000;
    std::int64_t warmup = 0;
    std::int64_t sample_every = 100;
    int threads = 1;
    bool separate_kick = false;  // DemParameters::fuse_kick = false
    int steps_per_sweep = granair::dem::DemParameters{}.steps_per_sweep;
    std::string balance = "speed";      // dem.load_balance: speed or work
    std::string team = "fixed";         // dem.thread_team: fixed or adaptive
    std::string dashpot = "half_step";  // dem.contact.dashpot: half_step or implicit
    bool periodic = false;              // x and y periodic over the box, the floor the only wall
    int reps = 1;
    std::uint64_t seed = 1;
    std::string json_path, liggghts_path;
};

// Bytes, from /proc/self/status ("VmRSS", "VmHWM"); -1 if absent.
long long proc_status_bytes(const std::string& key) {
    std::ifstream in("/proc/self/status");
    std::string line;
    while (std::getline(in, line)) {
        if (line.rfind(key + ":", 0) == 0) {
            std::istringstream is(line.substr(key.size() + 1));
            long long kib = 0;
            is >> kib;
            return kib * 1024;
        }
    }
    return -1;
}

struct Setup {
    dem::FillSpec fill;
    double lx = 0, ly = 0, height = 0;  // the box (m): walls at x = 0, lx; y = 0, ly; floor z = 0
    std::int64_t nx = 0;
    double mass = 0, k_t = 0, zeta = 0, e_wall = 0, gamma_n = 0, gamma_t = 0;
};

Setup make_setup(const Options& o) {
    Setup s;
    const double spacing = 2 * o.radius * (1 + o.gap);
    s.nx = static_cast<std::int64_t>(
        std::ceil(std::sqrt(static_cast<double>(o.particles) / o.layers) - 1e-9));
    const double inset = 0.01 * o.radius;  // between the outermost sites and the walls
    const double slack = 1e-3 * spacing;   // so floor(length / spacing) counts every site
    s.lx = s.ly = static_cast<double>(s.nx) * spacing + slack + 2 * inset;
    s.height = o.layers * spacing + slack + inset;
    s.fill.min = core::Vec3(inset, inset, inset);
    s.fill.max = core::Vec3(s.lx - inset, s.ly - inset, s.height);
    s.fill.count = o.particles;
    s.fill.sizes = {dem::SizeDistribution::Kind::mono, o.radius, 0, 0};
    s.fill.seed = o.seed;
    s.fill.gap = o.gap;
    s.mass = o.density * 4.0 / 3.0 * std::numbers::pi * std::pow(o.radius, 3);
    s.k_t = o.k_t > 0 ? o.k_t : dem::kDefaultTangentialStiffnessRatio * o.k_n;
    s.zeta = dem::damping_ratio(o.e);
    // Wall restitution whose damping ratio is zeta / sqrt(2): with m_eff = m against a wall this
    // gives the particle-particle coefficients (m_eff = m/2), as LIGGGHTS uses for walls.
    const double zw = s.zeta / std::numbers::sqrt2;
    s.e_wall = std::exp(-std::numbers::pi * zw / std::sqrt(1 - zw * zw));
    const double m_pp = dem::effective_mass(s.mass, s.mass);
    s.gamma_n = dem::damping_coefficient(o.k_n, m_pp, o.e);
    s.gamma_t = dem::damping_coefficient(s.k_t, dem::kTangentialMassRatio * m_pp, o.e);
    return s;
}

dem::DemParameters make_parameters(const Options& o, const Setup& s) {
    dem::DemParameters p;
    p.dt = o.dt;
    p.gravity = core::Vec3(0, 0, -9.81);
    p.density = o.density;
    p.contacts = {dem::ContactParams(o.k_n, o.e, o.mu, s.k_t),
                  dem::ContactParams(o.k_n, s.e_wall, o.mu, s.k_t)};
    if (o.dashpot == "implicit")
        for (dem::ContactParams* c : {&p.contacts.particle_particle, &p.contacts.particle_wall})
            c->dashpot = dem::DashpotTreatment::kImplicit;
    p.skin = o.skin;
    p.threads = o.threads;
    p.fuse_kick = !o.separate_kick;
    p.steps_per_sweep = o.steps_per_sweep;
    if (o.periodic) {  // x on [0, lx), y on [0, ly): the side walls' place
        p.periodic.length[0] = s.lx;
        p.periodic.length[1] = s.ly;
    }
    p.balance_by_speed = o.balance != "work";
    p.adaptive_threads = o.team == "adaptive";
    return p;
}

std::vector<dem::Wall> make_walls(const Options& o, const Setup& s) {
    using core::Vec3;
    if (o.periodic) return {{"floor", geometry::plane(Vec3(0, 0, 0), Vec3(0, 0, 1)), {}}};
    return {
        {"floor", geometry::plane(Vec3(0, 0, 0), Vec3(0, 0, 1)), {}},
        {"x_low", geometry::plane(Vec3(0, 0, 0), Vec3(1, 0, 0)), {}},
        {"x_high", geometry::plane(Vec3(s.lx, 0, 0), Vec3(-1, 0, 0)), {}},
        {"y_low", geometry::plane(Vec3(0, 0, 0), Vec3(0, 1, 0)), {}},
        {"y_high", geometry::plane(Vec3(0, s.ly, 0), Vec3(0, -1, 0)), {}},
    };
}

// Initial velocities by id, uniform in [-v0, v0] per axis, from seed + 1 (fill() uses seed).
Eigen::Matrix3Xd initial_velocities(const Options& o) {
    std::mt19937_64 rng(o.seed + 1);
    std::uniform_real_distribution<double> u(-o.v0, o.v0);
    Eigen::Matrix3Xd v(3, o.particles);
    for (std::int64_t p = 0; p < o.particles; ++p)
        for (int a = 0; a < 3; ++a)
            v(a, p) = u(rng);
    return v;
}

// The LIGGGHTS data file (atom_style granular: id type diameter density x y z; velocities
// id vx vy vz wx wy wz) of the same initial state; prints the -var arguments for pour.in.
void write_liggghts(const Options& o, const Setup& s) {
    const dem::FilledParticles f = dem::fill(s.fill);
    const Eigen::Matrix3Xd v = initial_velocities(o);
    std::FILE* out = std::fopen(o.liggghts_path.c_str(), "w");
    if (!out) throw std::runtime_error("cannot write " + o.liggghts_path);
    const double pad = 2 * o.radius;  // the simulation box around the walls
    std::fprintf(out,
                 "granair dem_pour_bench: %lld spheres, seed %llu\n\n%lld atoms\n1 atom types\n\n",
                 static_cast<long long>(o.particles), static_cast<unsigned long long>(o.seed),
                 static_cast<long long>(o.particles));
    std::fprintf(out, "%.17g %.17g xlo xhi\n%.17g %.17g ylo yhi\n%.17g %.17g zlo zhi\n\nAtoms\n\n",
                 -pad, s.lx + pad, -pad, s.ly + pad, -pad, s.height + 10 * pad);
    for (std::int64_t p = 0; p < o.particles; ++p)
        std::fprintf(out, "%lld 1 %.17g %.17g %.17g %.17g %.17g\n", static_cast<long long>(p + 1),
                     2 * f.radius[p], o.density, f.position(0, p), f.position(1, p),
                     f.position(2, p));
    std::fprintf(out, "\nVelocities\n\n");
    for (std::int64_t p = 0; p < o.particles; ++p)
        std::fprintf(out, "%lld %.17g %.17g %.17g 0 0 0\n", static_cast<long long>(p + 1), v(0, p),
                     v(1, p), v(2, p));
    std::fclose(out);
    nlohmann::json vars = {{"datafile", o.liggghts_path},
                           {"lx", s.lx},
                           {"ly", s.ly},
                           {"kn", o.k_n},
                           {"kt", s.k_t},
                           {"gn", s.gamma_n},
                           {"gt", s.gamma_t},
                           {"mu", o.mu},
                           {"dt", o.dt},
                           {"skin", o.skin}};
    std::cout << vars.dump() << "\n";
}

struct RepResult {
    double seconds = 0;
    std::int64_t neighbor_builds = 0;
    std::int64_t grouped_steps = 0;  // run in a sweep with others (DemParameters::steps_per_sweep)
    double mean_contacts = 0, mean_wall_contacts = 0;
    std::int64_t final_contacts = 0, final_wall_contacts = 0, pairs = 0;
    double kinetic_energy = 0;
    std::uint64_t state_hash = 0;
    dem::DemModel::TeamStats team;
    int last_team = 1;
};

// FNV-1a over the bytes of the final positions, velocities and spins in id order: equal for
// two builds of the DEM step exactly when they computed the same numbers (to the last bit).
// Read in place (by_id() would copy the arrays and raise the peak RSS this program reports).
std::uint64_t state_hash(const dem::DemModel& model) {
    std::uint64_t h = 1469598103934665603ull;
    for (const Eigen::Matrix3Xd* m :
         {&model.position(), &model.velocity(), &model.angular_velocity()}) {
        for (std::int64_t id = 0; id < model.size(); ++id) {
            const auto* bytes =
                reinterpret_cast<const unsigned char*>(m->col(model.slot_of(id)).data());
            for (std::size_t b = 0; b < 3 * sizeof(double); ++b)
                h = (h ^ bytes[b]) * 1099511628211ull;
        }
    }
    return h;
}

RepResult run_once(const Options& o, const Setup& s) {
    dem::FilledParticles filled = dem::fill(s.fill);
    dem::DemModel model(make_parameters(o, s), std::move(filled), make_walls(o, s));
    {
        const Eigen::Matrix3Xd v = initial_velocities(o);
        for (std::int64_t id = 0; id < o.particles; ++id)
            model.set_velocity(id, v.col(id));
    }
    model.steps(o.warmup);
    RepResult r;
    const std::int64_t builds0 = model.counters().neighbor_builds;
    const std::int64_t grouped0 = model.counters().grouped_steps;
    double sum_c = 0, sum_w = 0;
    std::int64_t samples = 0;
    const auto t0 = Clock::now();
    std::int64_t k = 0;
    // steps(): what the dem-node runs per coupling interval (one pass fewer than step()).
    model.steps(o.steps, [&] {
        ++k;
        if (o.sample_every > 0 && k % o.sample_every == 0) {  // reading two counters: free
            sum_c += static_cast<double>(model.counters().contacts);
            sum_w += static_cast<double>(model.counters().wall_contacts);
            ++samples;
        }
    });
    r.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
    const auto& c = model.counters();
    r.neighbor_builds = c.neighbor_builds - builds0;
    r.grouped_steps = c.grouped_steps - grouped0;
    r.final_contacts = c.contacts;
    r.final_wall_contacts = c.wall_contacts;
    r.pairs = c.pairs;
    r.mean_contacts =
        samples ? sum_c / static_cast<double>(samples) : static_cast<double>(c.contacts);
    r.mean_wall_contacts =
        samples ? sum_w / static_cast<double>(samples) : static_cast<double>(c.wall_contacts);
    r.kinetic_energy = model.kinetic_energy();
    r.state_hash = state_hash(model);
    r.team = model.team_stats();
    r.last_team = model.threads();
    return r;
}

std::string fmt_hash(std::uint64_t h) {
    char text[17];
    std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(h));
    return text;
}

}  // namespace

int main(int argc, char** argv) {
    const long long rss_start = proc_status_bytes("VmRSS");
    Options o;
    CLI::App app{"dem_pour_bench: DEM pour of 1 mm spheres into a box (compare with LIGGGHTS)"};
    app.add_option("--particles", o.particles, "number of spheres (default 20000)");
    app.add_option("--layers", o.layers, "lattice layers of the initial fill (default 10)");
    app.add_option("--gap", o.gap, "fill() lattice gap, spacing = d (1 + gap) (default 0.05)");
    app.add_option("--v0", o.v0, "initial velocities uniform in [-v0, v0] m/s (default 0.5)");
    app.add_option("--steps", o.steps, "timed steps (default 2000)");
    app.add_option("--warmup", o.warmup, "untimed steps before them (default 0)");
    app.add_option("--threads", o.threads, "DEM threads (default 1; 0: every core)");
    app.add_option("--reps", o.reps, "repeat the run, report the fastest (default 1)");
    app.add_option("--seed", o.seed, "fill() seed; velocities use seed + 1 (default 1)");
    app.add_option("--dt", o.dt, "time step, s (default 2e-6)");
    app.add_option("--kn", o.k_n, "normal stiffness, N/m (default 2000)");
    app.add_option("--kt", o.k_t, "tangential stiffness, N/m (default 2/7 kn)");
    app.add_option("--restitution", o.e, "coefficient of restitution (default 0.5)");
    app.add_option("--friction", o.mu, "friction coefficient (default 0.5)");
    app.add_option("--skin", o.skin, "neighbour skin, m (default 1e-4)");
    app.add_option("--balance", o.balance,
                   "threads' ranges by measured speed or by counted work alone (reproducible), "
                   "as dem.load_balance (default speed)")
        ->check(CLI::IsMember({"speed", "work"}));
    app.add_option("--team", o.team,
                   "fixed: always --threads; adaptive: one thread while that measures faster, "
                   "as dem.thread_team (default fixed)")
        ->check(CLI::IsMember({"fixed", "adaptive"}));
    app.add_option("--dashpot", o.dashpot,
                   "the contacts' dashpot treatment, as dem.contact.dashpot (default half_step)")
        ->check(CLI::IsMember({"half_step", "implicit"}));
    app.add_flag("--separate-kick", o.separate_kick,
                 "kick in a pass of its own instead of inside the force pass (the same numbers)");
    app.add_option("--steps-per-sweep", o.steps_per_sweep,
                   "most steps in one sweep over the particles, 1 to 8 (default " +
                       std::to_string(o.steps_per_sweep) + "; the same numbers)");
    app.add_option("--sample-every", o.sample_every, "steps between contact samples (default 100)");
    app.add_flag("--periodic", o.periodic,
                 "x and y periodic over the box (dem.periodic) in place of the side walls");
    app.add_option("--json", o.json_path, "also write the result as JSON");
    app.add_option("--write-liggghts", o.liggghts_path,
                   "write the initial state as a LIGGGHTS data file, print pour.in's -var values "
                   "as JSON, and exit");
    CLI11_PARSE(app, argc, argv);

    try {
        const Setup s = make_setup(o);
        if (!o.liggghts_path.empty()) {
            write_liggghts(o, s);
            return 0;
        }
        std::vector<RepResult> reps;
        for (int i = 0; i < std::max(1, o.reps); ++i)
            reps.push_back(run_once(o, s));
        std::vector<RepResult> sorted = reps;
        std::sort(sorted.begin(), sorted.end(),
                  [](const RepResult& a, const RepResult& b) { return a.seconds < b.seconds; });
        const RepResult& med = sorted.front();  // the fastest
        const double median_seconds = sorted[sorted.size() / 2].seconds;
        const long long peak = proc_status_bytes("VmHWM");
        const double particle_steps =
            static_cast<double>(o.particles) * static_cast<double>(o.steps);
        const double rate = particle_steps / med.seconds;
        const double n = static_cast<double>(o.particles);

        nlohmann::json j = {
            {"code", "dem-node"},
            {"particles", o.particles},
            {"threads", o.threads},
            {"steps", o.steps},
            {"warmup", o.warmup},
            {"reps", reps.size()},
            {"seconds", med.seconds},
            {"seconds_median", median_seconds},
            {"seconds_all", nlohmann::json::array()},
            {"particle_steps_per_s", rate},
            {"particle_steps_per_s_per_thread", rate / std::max(1, o.threads)},
            {"ns_per_particle_step", 1e9 / rate},
            {"neighbor_builds", med.neighbor_builds},
            {"grouped_steps", med.grouped_steps},
            {"pairs", med.pairs},
            {"contacts_mean", med.mean_contacts},
            {"contacts_final", med.final_contacts},
            {"contacts_per_particle_mean", med.mean_contacts / n},
            {"wall_contacts_mean", med.mean_wall_contacts},
            {"kinetic_energy_final", med.kinetic_energy},
            {"state_hash", fmt_hash(med.state_hash)},
            {"team",
             {{"policy", o.team},
              {"probes", med.team.probes},
              {"switches", med.team.switches},
              {"seconds_per_step_one", med.team.seconds_per_step_one},
              {"seconds_per_step_all", med.team.seconds_per_step_all},
              {"last", med.last_team}}},
            {"rss_start_bytes", rss_start},
            {"peak_rss_bytes", peak},
            {"peak_rss_bytes_per_particle", static_cast<double>(peak - rss_start) / n},
            {"setup",
             {{"layers", o.layers},
              {"gap", o.gap},
              {"v0", o.v0},
              {"lx", s.lx},
              {"ly", s.ly},
              {"nx", s.nx},
              {"radius", o.radius},
              {"density", o.density},
              {"kn", o.k_n},
              {"kt", s.k_t},
              {"e", o.e},
              {"e_wall", s.e_wall},
              {"mu", o.mu},
              {"dt", o.dt},
              {"skin", o.skin},
              {"separate_kick", o.separate_kick},
              {"steps_per_sweep", o.steps_per_sweep},
              {"balance", o.balance},
              {"gamma_n", s.gamma_n},
              {"gamma_t", s.gamma_t},
              {"seed", o.seed}}},
        };
        for (const auto& r : reps)
            j["seconds_all"].push_back(r.seconds);
        std::printf(
            "dem-node  N=%lld threads=%d steps=%lld (+%lld warmup) reps=%zu: %.3f s, %.3g "
            "particle-steps/s (%.1f ns each), %lld neighbour builds, %.0f %% of steps grouped, "
            "%.0f contacts (%.2f per particle), %.0f wall contacts, peak RSS %.1f MiB (%.0f "
            "B/particle), state %s\n",
            static_cast<long long>(o.particles), o.threads, static_cast<long long>(o.steps),
            static_cast<long long>(o.warmup), reps.size(), med.seconds, rate, 1e9 / rate,
            static_cast<long long>(med.neighbor_builds),
            100.0 * static_cast<double>(med.grouped_steps) / static_cast<double>(o.steps),
            med.mean_contacts, med.mean_contacts / n, med.mean_wall_contacts,
            static_cast<double>(peak) / (1 << 20), static_cast<double>(peak - rss_start) / n,
            fmt_hash(med.state_hash).c_str());
        if (o.team == "adaptive")
            std::printf(
                "team: adaptive, %lld probes, %lld switches, last on %d thread(s); %.3g "
                "s per step on one, %.3g on all\n",
                static_cast<long long>(med.team.probes), static_cast<long long>(med.team.switches),
                med.last_team, med.team.seconds_per_step_one, med.team.seconds_per_step_all);
        if (!o.json_path.empty()) std::ofstream(o.json_path) << j.dump(2) << "\n";
    } catch (const std::exception& e) {
        std::cerr << "dem_pour_bench: error: " << e.what() << "\n";
        return 2;
    }
    return 0;
}
