// The checks of node-conformance (checks.hpp). Each group runs in a fresh node process: the
// main session (handshake, setup, the serial loop, arrays, physics, shutdown), the parallel
// order, vacuum (DEM), heartbeats during a long Advance, each misbehaviour of the coordinator,
// the lost coordinator, checkpoints and shared memory. A check whose group could not get far
// enough (no Hello, no Ready) is a SKIP naming what it needed; the failure that stopped the
// group is the FAIL.
#include "tests/conformance/checks.hpp"

#include <fnmatch.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <functional>
#include <map>
#include <ostream>
#include <set>
#include <sstream>

#include "common/core/check.hpp"
#include "common/messaging/grid_spec.hpp"
#include "common/messaging/names.hpp"
#include "granair/v1/exchange.pb.h"
#include "tests/conformance/scenes.hpp"

namespace granair::conformance {
namespace {

using messaging::Array;
using messaging::Message;
using Ms = std::vector<Message>;
using core::detail::concat;

// The coordinator's heartbeat interval in every session (Welcome.heartbeat_interval_s):
// short, so that a long Advance spans many intervals within a second.
constexpr double kBeat = 0.05;
// heartbeat.busy watches an Advance that lasts at least this long: 12 heartbeat intervals, of
// which the 8 in its middle are judged (heartbeat_verdict).
constexpr double kWatch = 0.6;

const std::vector<CheckInfo> kCatalogue = {
    {"handshake.hello", "dem cfd",
     "the first message is HELLO on the command connection, envelope sequence 1, empty run_id, "
     "major 1 in envelope and payload; role, node_name = --name, pid = the process's, "
     "spawn_secret = GRANAIR_NODE_SECRET (writing-a-node.md sec. 2, 3 'Hello')"},
    {"handshake.capabilities", "dem cfd",
     "Hello.capabilities provide and consume what the role always needs, and what a scene with "
     "gas needs (sec. 3 'Capabilities a scene needs')"},
    {"handshake.heartbeat-connection", "dem cfd",
     "after Welcome (and only then) heartbeats arrive on a second connection whose routing id is "
     "the command connection's + '.hb', at least every 20 heartbeat_interval_s (sec. 2, 4)"},
    {"envelope.sequence", "dem cfd",
     "every envelope's sequence counts 1, 2, 3, ... per connection (sec. 2)"},
    {"envelope.run-id", "dem cfd",
     "every envelope after Hello carries Welcome.run_id, sender = the node name (sec. 2)"},
    {"envelope.checksum", "dem cfd",
     "arrays_checksummed is set as Welcome.checksum_arrays asks, and every checksum verifies "
     "(sec. 2; protocol.md 'Checksum')"},
    {"setup.ready", "dem cfd",
     "Setup -> Ready{tick 0, particle_count = particles.count (DEM) | cell_count = nx ny nz "
     "(CFD)} (sec. 5)"},
    {"advance.tick0", "dem cfd",
     "Advance{0, 0} produces the outputs asked for at tick 0 and Advanced{0} (sec. 6)"},
    {"advance.serial", "dem cfd",
     "serial order: the input data message, then Advance{t+n}: the outputs asked for with payload "
     "and envelope tick t+n, then Advanced{tick_reached t+n, substeps_done} (sec. 6)"},
    {"advance.zero-substeps", "dem cfd",
     "Advance{target = tick, 0 substeps} gives the outputs only: the state does not change "
     "(sec. 6 'Advance rules')"},
    {"advance.parallel", "dem cfd",
     "parallel order (CFD: the ParticleState of tick t before Advance{t+n}) (sec. 6)"},
    {"advance.fluid-force-fixed", "dem cfd",
     "dem.fluid_force fixed: the CFD sends 'force' per particle; the DEM adds it unchanged at "
     "every step, so a force of -m g holds a particle still (sec. 6 'physics contract')"},
    {"advance.vacuum", "dem",
     "without gas (gas_coupled false) Advances of several intervals at once, no input data "
     "(sec. 6 'In vacuum')"},
    {"arrays.particle-state", "dem",
     "ParticleState: id UINT64x1 unique, position/velocity/angular_velocity FLOAT64x3, radius "
     "FLOAT64x1 in [radius, radius_max], count = particle_count, finite, time_s = tick dt; at "
     "tick 0 inside particles.region and at rest (sec. 5, 6 'The data messages')"},
    {"arrays.fluid-forces", "cfd",
     "ParticleFluidForces: one row per row of the last ParticleState, ids in its order, "
     "drag_coefficient FLOAT64x1 >= 0, gas_velocity and pressure_gradient FLOAT64x3, finite "
     "(sec. 6 'The data messages')"},
    {"arrays.grid-fields", "cfd",
     "GridFields: the Setup's grid, gas_velocity/pressure_gradient FLOAT64x3, pressure and "
     "void_fraction FLOAT64x1 per cell, void fraction in (0, 1], time_s = tick dt (sec. 6)"},
    {"physics.free-fall", "dem",
     "vacuum, no contacts: x(t) = x0 + v0 t + g t^2/2, v(t) = v0 + g t within a first-order "
     "integrator's error (velocity Verlet is exact here) (sec. 5 'gravity', 6 'physics contract')"},
    {"physics.hydrostatic", "cfd",
     "gas at rest in a closed box with particles at rest stays at rest, and its pressure "
     "gradient is the hydrostatic rho g, in the cells and at the particles (sec. 5 'gravity', 6)"},
    {"heartbeat.busy", "dem cfd",
     "during an Advance of over 0.6 s: heartbeats busy, substeps_total = Advance.substeps, "
     "substep rising, tick = the last completed tick, no gap above 20 intervals; idle after "
     "(sec. 4)"},
    {"shutdown.bye", "dem cfd", "Shutdown -> Bye with counters, then exit 0 (sec. 1, 10)"},
    {"handshake.reject", "dem cfd", "Reject -> exit 3 (sec. 1, 3)"},
    {"setup.bad", "dem cfd",
     "a Setup without the role's part -> Error naming the node, exit 1 (or 5) (sec. 1, 10)"},
    {"unexpected.advance-before-setup", "dem cfd",
     "Advance before Setup -> Error, exit 5 (sec. 10)"},
    {"unexpected.unknown-type", "dem cfd",
     "a message of an unknown type -> Error, exit 5 (sec. 10)"},
    {"unexpected.wrong-run-id", "dem cfd",
     "a message of another run -> refused: Error, exit 5 (sec. 2 'run_id', 10)"},
    {"unexpected.sequence-gap", "dem cfd",
     "a sequence number that skips one (a lost message) -> Error, exit 5 (sec. 2, 12 item 8)"},
    {"lost.coordinator", "dem cfd",
     "no heartbeats from the coordinator for coordinator_timeout_s -> exit 4 soon after "
     "(sec. 1, 3 'Welcome')"},
    {"checkpoint.round-trip", "dem cfd",
     "with the model 'checkpoint': SaveState{T} -> NodeState{T}; a fresh node given Setup{restore} "
     "and RestoreState answers Ready{T} and continues to the same state, bit for bit (sec. 9); "
     "SKIP without the capability"},
    {"shm.optional", "dem cfd",
     "Welcome.shared_memory true with arrays above 256 KiB: the data arrive whole whether the node "
     "uses shared memory or frames, and no /granair-<pid>-* segment is left after Bye (sec. 2)"},
};

bool has_role(const CheckInfo& c, v1::Role role) {
    return c.roles.find(role_name(role)) != std::string::npos;
}

class Report {
  public:
    Report(v1::Role role, std::string only, std::ostream& out)
        : role_(role), only_(std::move(only)), out_(out) {}

    bool wanted(const std::string& name) const {
        const auto it = std::find_if(kCatalogue.begin(), kCatalogue.end(),
                                     [&](const CheckInfo& c) { return c.name == name; });
        if (it == kCatalogue.end() || !has_role(*it, role_)) return false;
        if (only_.empty()) return true;
        // A comma-separated list of patterns; a check runs when one of them matches.
        std::stringstream list(only_);
        for (std::string p; std::getline(list, p, ',');) {
            if (p.empty()) continue;
            if (p.find_first_of("*?[") != std::string::npos
                    ? ::fnmatch(p.c_str(), name.c_str(), 0) == 0
                    : name.find(p) != std::string::npos)
                return true;
        }
        return false;
    }
    bool any(std::initializer_list<const char*> names) const {
        return std::any_of(names.begin(), names.end(), [&](const char* n) { return wanted(n); });
    }
    void add(const std::string& name, const char* status, const std::string& why) {
        if (!wanted(name) || done_.count(name)) return;
        done_.insert(name);
        out_ << status << " " << name << ": " << why << std::endl;
        if (status[0] == 'P') ++totals.passed;
        if (status[0] == 'F') ++totals.failed;
        if (status[0] == 'S') ++totals.skipped;
    }
    void pass(const std::string& name, const std::string& why) { add(name, "PASS", why); }
    void fail(const std::string& name, const std::string& why) { add(name, "FAIL", why); }
    void skip(const std::string& name, const std::string& why) { add(name, "SKIP", why); }
    // PASS with `ok_why` when `problem` is empty, else FAIL with it.
    void verdict(const std::string& name, const std::string& problem, const std::string& ok_why) {
        if (problem.empty())
            pass(name, ok_why);
        else
            fail(name, problem);
    }
    void skip_all(std::initializer_list<const char*> names, const std::string& why) {
        for (const char* n : names)
            skip(n, why);
    }
    // A check group that throws (a payload that does not parse, say) fails every check of
    // it that has no line yet, with the reason.
    void fail_unreported(const std::string& why) {
        for (const auto& c : kCatalogue)
            if (wanted(c.name) && !done_.count(c.name) && started_.count(c.name)) fail(c.name, why);
    }
    void started(const std::vector<std::string>& names) {
        started_.insert(names.begin(), names.end());
    }
    Totals totals;

  private:
    std::set<std::string> started_;
    v1::Role role_;
    std::string only_;
    std::ostream& out_;
    std::set<std::string> done_;
};

// ---- Helpers -------------------------------------------------------------------------------

std::string with_log(const Session& s, const std::string& why) {
    const std::string tail = s.log_tail();
    return tail.empty() ? why : why + " (node's last log line: " + tail + ")";
}

v1::Welcome default_welcome() {
    v1::Welcome w;
    w.set_heartbeat_interval_s(kBeat);
    w.set_coordinator_timeout_s(10);  // the coordinator's default nodes.heartbeat_timeout
    w.set_checksum_arrays(true);
    w.set_shared_memory(false);
    return w;
}

// The first thing wrong with a Hello of `role` ("": none).
std::string hello_problem(const Session& s, const v1::Hello& h, v1::Role role) {
    const auto& first = s.envelopes().front().envelope;
    if (first.sequence() != 1)
        return concat("HELLO has envelope sequence ", first.sequence(), ", not 1");
    if (!first.run_id().empty())
        return "HELLO's envelope has run_id '" + first.run_id() + "', not empty";
    if (first.protocol_major() != messaging::kProtocolMajor ||
        h.protocol_major() != messaging::kProtocolMajor)
        return concat("protocol major ", first.protocol_major(), " (envelope) / ",
                      h.protocol_major(), " (Hello), not ", messaging::kProtocolMajor);
    if (h.protocol_minor() != first.protocol_minor())
        return concat("Hello.protocol_minor ", h.protocol_minor(), " differs from the envelope's ",
                      first.protocol_minor());
    if (h.role() != role) return "role " + v1::Role_Name(h.role()) + ", not " + v1::Role_Name(role);
    if (h.node_name() != role_name(role))
        return "node_name '" + h.node_name() + "', not the --name given ('" + role_name(role) +
               "')";
    if (h.pid() != s.pid())
        return concat("pid ", h.pid(), ", but the process spawned is ", s.pid(),
                      " (a wrapper must exec the node, or the node must report the spawned pid)");
    if (h.spawn_secret().empty() || !h.spawn_secret().starts_with("secret-"))
        return "spawn_secret '" + h.spawn_secret() + "' does not echo GRANAIR_NODE_SECRET";
    return "";
}

std::string capability_problem(const v1::Hello& h, v1::Role role) {
    auto has = [](const auto& list, const std::string& name) {
        return std::find(list.begin(), list.end(), name) != list.end();
    };
    const auto& c = h.capabilities();
    std::vector<std::string> provides, consumes;
    if (role == v1::ROLE_DEM) {
        provides = {"id", "position", "velocity", "angular_velocity", "radius"};
        consumes = {"drag_coefficient", "gas_velocity", "pressure_gradient"};
    } else {
        provides = {"gas_velocity", "pressure", "void_fraction", "drag_coefficient",
                    "pressure_gradient"};
        consumes = {"id", "position", "velocity", "radius"};
    }
    for (const auto& p : provides)
        if (!has(c.provides(), p)) return "does not provide '" + p + "'";
    for (const auto& p : consumes)
        if (!has(c.consumes(), p))
            return "does not consume '" + p + "' (a scene with gas needs it)";
    if (role == v1::ROLE_CFD)
        for (const char* m : {"drag_gidaspow", "void_fraction_kernel"})
            if (!has(c.models(), m))
                return std::string("does not implement the model '") + m +
                       "' (the defaults of gas.drag and gas.void_fraction.model)";
    return "";
}

bool has_model(const v1::Hello& h, const std::string& m) {
    const auto& ms = h.capabilities().models();
    return std::find(ms.begin(), ms.end(), m) != ms.end();
}

bool all_finite(const Array& a) {
    if (a.descriptor().dtype() != v1::FLOAT64) return true;
    const auto v = a.as_f64();
    return std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); });
}

// Checks the arrays of `m` by name, dtype and components (throws ProtocolError naming them).
std::string arrays_problem(const Message& m,
                           const std::vector<std::tuple<const char*, v1::DType, int>>& wanted,
                           std::int64_t count) {
    try {
        for (const auto& [name, dtype, comps] : wanted) {
            const Array& a = m.array(name, dtype, static_cast<std::uint32_t>(comps), count);
            if (!all_finite(a))
                return concat(messaging::type_name(m.type()), " '", name,
                              "' has a value that is not finite");
        }
    } catch (const std::exception& e) {
        return e.what();
    }
    return "";
}

const std::vector<std::tuple<const char*, v1::DType, int>> kParticleArrays = {
    {"id", v1::UINT64, 1},
    {"position", v1::FLOAT64, 3},
    {"velocity", v1::FLOAT64, 3},
    {"angular_velocity", v1::FLOAT64, 3},
    {"radius", v1::FLOAT64, 1}};

// The ParticleState a coordinator forwards to a CFD: `n` particles at rest at fixed places in
// the gas grid, ids in descending order (so that a CFD that does not echo the rows shows it).
std::vector<Array> particle_arrays(const core::GridShape& g, std::size_t n) {
    std::vector<std::uint64_t> ids(n);
    std::vector<double> pos(3 * n), zero(3 * n, 0.0), radius(n, 5e-5);
    for (std::size_t i = 0; i < n; ++i) {
        ids[i] = 1000 + n - i;
        const double f = (static_cast<double>(i) + 0.5) / static_cast<double>(n);
        for (int a = 0; a < 3; ++a) {
            const double len = static_cast<double>(g.cells[a]) * g.spacing[a];
            pos[3 * i + a] = g.origin[a] + len * (0.25 + 0.5 * std::fmod(f * (a + 1), 1.0));
        }
    }
    std::vector<Array> arrays;
    arrays.push_back(Array::u64("id", std::move(ids)));
    arrays.push_back(Array::f64("position", std::move(pos), 3));
    arrays.push_back(Array::f64("velocity", std::vector<double>(zero), 3));
    arrays.push_back(Array::f64("angular_velocity", std::vector<double>(zero), 3));
    arrays.push_back(Array::f64("radius", std::move(radius), 1));
    return arrays;
}

// Copies the arrays of a received message so they can be sent on (the ids the DEM sent).
std::vector<std::uint64_t> ids_of(const Message& m) {
    const auto* a = m.find("id");
    if (!a || a->descriptor().dtype() != v1::UINT64) return {};
    const auto v = a->as_u64();
    return {v.begin(), v.end()};
}

// What an Advance brought back.
struct AdvanceResult {
    std::string problem;  // "" when the exchange followed the rules
    std::map<v1::MessageType, Message> data;
    v1::Advanced done;
    Clock::time_point sent, finished;
    double seconds() const { return std::chrono::duration<double>(finished - sent).count(); }
};

// Sends `a` (after `inputs`, each a type, payload and arrays) and collects the node's answer:
// exactly the data messages `expected`, then Advanced, checked for ticks and substeps.
AdvanceResult advance(Session& s, const v1::Advance& a, std::int64_t tick,
                      const std::set<v1::MessageType>& expected, double wait_s = -1) {
    AdvanceResult r;
    r.sent = Clock::now();
    s.send(v1::ADVANCE, a, tick);
    const std::string what =
        concat("Advance{target ", a.target_tick(), ", ", a.substeps(), " substeps}");
    while (true) {
        auto m = s.next(wait_s);
        if (!m) {
            r.problem = with_log(s, "no ADVANCED within the timeout after " + what);
            return r;
        }
        if (m->type() == v1::ERROR) {
            r.problem = what + " -> ERROR: " + m->parse<v1::Error>().reason();
            return r;
        }
        if (m->type() == v1::ADVANCED) {
            r.finished = Clock::now();
            r.done = m->parse<v1::Advanced>();
            break;
        }
        if (!expected.count(m->type())) {
            r.problem = what + " -> unexpected " + messaging::type_name(m->type());
            return r;
        }
        if (r.data.count(m->type())) {
            r.problem = what + " -> two " + messaging::type_name(m->type());
            return r;
        }
        std::int64_t payload_tick = -1;
        if (m->type() == v1::PARTICLE_STATE) payload_tick = m->parse<v1::ParticleState>().tick();
        if (m->type() == v1::GRID_FIELDS) payload_tick = m->parse<v1::GridFields>().tick();
        if (m->type() == v1::PARTICLE_FLUID_FORCES)
            payload_tick = m->parse<v1::ParticleFluidForces>().tick();
        if (payload_tick != a.target_tick() || m->tick() != a.target_tick()) {
            r.problem = concat(what, " -> ", messaging::type_name(m->type()), " of payload tick ",
                               payload_tick, ", envelope tick ", m->tick(), "; both must be ",
                               a.target_tick());
            return r;
        }
        r.data.emplace(m->type(), std::move(*m));
    }
    for (auto t : expected)
        if (!r.data.count(t)) {
            r.problem = what + " -> ADVANCED without the " + messaging::type_name(t) + " asked for";
            return r;
        }
    if (r.done.tick_reached() != a.target_tick() || r.done.substeps_done() != a.substeps())
        r.problem = concat(what, " -> Advanced{tick_reached ", r.done.tick_reached(),
                           ", substeps_done ", r.done.substeps_done(), "}");
    return r;
}

// Hello, Welcome, Setup and Ready. Reports handshake.hello/capabilities and setup.ready when
// `report`. Returns Ready's count, or nullopt (reported as FAIL of the step that failed).
std::optional<v1::Hello> join(Session& s, Report& r, v1::Role role, const v1::Welcome& w,
                              bool report) {
    auto h = s.hello();
    if (!h) {
        if (report || true)
            r.fail("handshake.hello",
                   with_log(s, concat("no HELLO within ", s.options().timeout_s, " s")));
        return std::nullopt;
    }
    if (report) {
        r.verdict("handshake.hello", hello_problem(s, *h, role),
                  concat("'", h->software(), "' speaks ", h->protocol_major(), ".",
                         h->protocol_minor(), ", pid and secret echoed"));
        r.verdict("handshake.capabilities", capability_problem(*h, role),
                  concat(h->capabilities().provides_size(), " provided, ",
                         h->capabilities().consumes_size(), " consumed, ",
                         h->capabilities().models_size(), " models"));
    }
    s.welcome(w);
    return h;
}

std::optional<v1::Ready> set_up(Session& s, Report& r, const v1::Setup& setup, bool report) {
    s.send(v1::SETUP, setup, 0);
    auto m = s.expect(v1::READY);
    if (!m) {
        r.fail("setup.ready", with_log(s, "no READY within the timeout after SETUP"));
        return std::nullopt;
    }
    const auto ready = m->parse<v1::Ready>();
    if (report) {
        std::string problem;
        if (ready.tick() != 0) problem = concat("Ready.tick ", ready.tick(), ", not 0");
        if (setup.has_dem() && ready.particle_count() != setup.dem().particles().count())
            problem = concat("Ready.particle_count ", ready.particle_count(),
                             ", the Setup asks for ", setup.dem().particles().count());
        if (setup.has_cfd()) {
            const auto g = messaging::from_proto(setup.cfd().grid());
            if (ready.cell_count() != static_cast<std::uint64_t>(g.count()))
                problem = concat("Ready.cell_count ", ready.cell_count(), ", the Setup's grid has ",
                                 g.count());
        }
        r.verdict(
            "setup.ready", problem,
            concat("Ready{tick 0, ", setup.has_dem() ? ready.particle_count() : ready.cell_count(),
                   setup.has_dem() ? " particles}" : " cells}"));
    }
    return ready;
}

// The fluid forces a coordinator forwards to a DEM: rows for `ids`; per_substep with no drag
// and no gradient (no gas force), or fixed with the force `fixed` (3 per particle).
std::vector<Array> fluid_force_arrays(const std::vector<std::uint64_t>& ids, bool fixed_mode,
                                      std::vector<double> fixed = {}) {
    const std::size_t n = ids.size();
    std::vector<Array> arrays;
    arrays.push_back(Array::u64("id", std::vector<std::uint64_t>(ids)));
    if (fixed_mode) {
        if (fixed.empty()) fixed.assign(3 * n, 0.0);
        arrays.push_back(Array::f64("force", std::move(fixed), 3));
    } else {
        arrays.push_back(Array::f64("drag_coefficient", std::vector<double>(n, 0.0), 1));
        arrays.push_back(Array::f64("gas_velocity", std::vector<double>(3 * n, 0.0), 3));
        arrays.push_back(Array::f64("pressure_gradient", std::vector<double>(3 * n, 0.0), 3));
    }
    return arrays;
}

void send_fluid_forces(Session& s, std::int64_t tick, const std::vector<std::uint64_t>& ids,
                       bool fixed_mode, std::vector<double> fixed = {}) {
    v1::ParticleFluidForces ff;
    ff.set_tick(tick);
    ff.set_count(ids.size());
    s.send(v1::PARTICLE_FLUID_FORCES, ff, tick,
           fluid_force_arrays(ids, fixed_mode, std::move(fixed)));
}

void send_particles(Session& s, std::int64_t tick, double dt, const core::GridShape& g,
                    std::size_t n) {
    v1::ParticleState ps;
    ps.set_tick(tick);
    ps.set_time_s(static_cast<double>(tick) * dt);
    ps.set_count(n);
    s.send(v1::PARTICLE_STATE, ps, tick, particle_arrays(g, n));
}

// The DEM's ParticleState rules ("" when it follows them).
std::string particle_state_problem(const Message& m, const v1::Setup& setup, std::uint64_t count) {
    const auto ps = m.parse<v1::ParticleState>();
    if (ps.count() != count) return concat("ParticleState.count ", ps.count(), ", not ", count);
    if (auto p = arrays_problem(m, kParticleArrays, static_cast<std::int64_t>(count)); !p.empty())
        return p;
    if (const auto* f = m.find("force"))
        if (f->descriptor().dtype() != v1::FLOAT64 || f->components() != 3 || f->count() != count)
            return "ParticleState 'force' is not FLOAT64 x3 x count";
    const double dt = setup.schedule().dem_dt_s();
    if (std::abs(ps.time_s() - static_cast<double>(ps.tick()) * dt) > 1e-9 * dt)
        return concat("ParticleState.time_s ", ps.time_s(), " at tick ", ps.tick(),
                      " is not tick x dt = ", static_cast<double>(ps.tick()) * dt);
    const auto ids = ids_of(m);
    if (std::set<std::uint64_t>(ids.begin(), ids.end()).size() != ids.size())
        return "ParticleState ids are not unique";
    const auto& p = setup.dem().particles();
    const double rmin = p.radius(), rmax = std::max(p.radius(), p.radius_max());
    for (double r : m.find("radius")->as_f64())
        // Radii are drawn in [radius, radius_max]: 1e-12 relative allows their round-off.
        if (r < rmin * (1 - 1e-12) || r > rmax * (1 + 1e-12))
            return concat("radius ", r, " outside [", rmin, ", ", rmax, "]");
    return "";
}

// Tick-0 particles of a lattice start: inside particles.region, at rest (sec. 5).
std::string start_problem(const Message& m, const v1::Setup& setup) {
    const auto& box = setup.dem().particles().region();
    const auto x = m.find("position")->as_f64();
    const auto v = m.find("velocity")->as_f64();
    const double lo[3] = {box.min().x(), box.min().y(), box.min().z()};
    const double hi[3] = {box.max().x(), box.max().y(), box.max().z()};
    for (std::size_t i = 0; i < x.size(); ++i)
        if (x[i] < lo[i % 3] || x[i] > hi[i % 3])
            return concat("tick-0 particle ", i / 3, " is outside particles.region (coordinate ",
                          x[i], ")");
    for (double c : v)
        if (c != 0) return concat("tick-0 velocity ", c, ": a lattice start is at rest");
    return "";
}

std::string grid_fields_problem(const Message& m, const v1::Setup& setup) {
    const auto g = messaging::from_proto(setup.cfd().grid());
    const auto f = m.parse<v1::GridFields>();
    const auto got = messaging::from_proto(f.grid());
    for (int a = 0; a < 3; ++a)
        if (got.cells[a] != g.cells[a] || got.origin[a] != g.origin[a] ||
            got.spacing[a] != g.spacing[a])
            return "GridFields.grid differs from the Setup's grid";
    const double dt = setup.schedule().dem_dt_s();
    if (std::abs(f.time_s() - static_cast<double>(f.tick()) * dt) > 1e-9 * dt)
        return concat("GridFields.time_s ", f.time_s(), " is not tick x dt");
    if (auto p = arrays_problem(m,
                                {{"gas_velocity", v1::FLOAT64, 3},
                                 {"pressure_gradient", v1::FLOAT64, 3},
                                 {"pressure", v1::FLOAT64, 1},
                                 {"void_fraction", v1::FLOAT64, 1}},
                                g.count());
        !p.empty())
        return p;
    for (double e : m.find("void_fraction")->as_f64())
        if (!(e > 0 && e <= 1)) return concat("void_fraction ", e, " outside (0, 1]");
    return "";
}

std::string fluid_forces_problem(const Message& m, const std::vector<Array>& sent,
                                 bool fixed_mode) {
    const auto n = static_cast<std::int64_t>(sent[0].count());
    const auto ff = m.parse<v1::ParticleFluidForces>();
    if (ff.count() != static_cast<std::uint64_t>(n))
        return concat("ParticleFluidForces.count ", ff.count(), ", not ", n);
    std::vector<std::tuple<const char*, v1::DType, int>> want = {{"id", v1::UINT64, 1}};
    if (fixed_mode)
        want.emplace_back("force", v1::FLOAT64, 3);
    else
        want.insert(want.end(), {{"drag_coefficient", v1::FLOAT64, 1},
                                 {"gas_velocity", v1::FLOAT64, 3},
                                 {"pressure_gradient", v1::FLOAT64, 3}});
    if (auto p = arrays_problem(m, want, n); !p.empty()) return p;
    const auto got = m.find("id")->as_u64(), asked = sent[0].as_u64();
    if (!std::equal(got.begin(), got.end(), asked.begin(), asked.end()))
        return "ParticleFluidForces ids are not the rows of the last ParticleState, in its order";
    if (!fixed_mode)
        for (double g : m.find("drag_coefficient")->as_f64())
            if (g < 0) return concat("drag_coefficient ", g, " < 0");
    return "";
}

// Whether every array of `a` is in `b` with the same values: bit for bit (rel = 0) or to a
// relative `rel` per value.
bool same_arrays(const Message& a, const Message& b, std::string& why, double rel = 0) {
    for (const auto& x : a.arrays) {
        const Array* y = b.find(x.name());
        bool same = y && y->bytes() == x.bytes();
        if (same && rel > 0 && x.descriptor().dtype() == v1::FLOAT64) {
            const auto u = x.as_f64(), v = y->as_f64();
            for (std::size_t i = 0; i < u.size() && same; ++i)
                same = std::abs(u[i] - v[i]) <= rel * std::max(std::abs(u[i]), std::abs(v[i]));
        } else if (same) {
            same = std::memcmp(x.data(), y->data(), x.bytes()) == 0;
        }
        if (!same) {
            why = messaging::type_name(a.type()) + " '" + x.name() + "' differs";
            if (y && y->bytes() == x.bytes() && x.descriptor().dtype() == v1::FLOAT64) {
                const auto u = x.as_f64(), v = y->as_f64();
                for (std::size_t i = 0; i < u.size(); ++i)
                    if (u[i] != v[i]) {
                        why += concat(": value ", i, " is ", u[i], ", then ", v[i]);
                        break;
                    }
            }
            return false;
        }
    }
    return true;
}

// envelope.* and handshake.heartbeat-connection, from the session's record.
void envelope_checks(Session& s, Report& r) {
    std::string seq, run, sum;
    std::map<std::string, std::uint64_t> last;
    for (const auto& e : s.envelopes()) {
        auto& l = last[e.peer];
        if (seq.empty() && e.envelope.sequence() != l + 1)
            seq = concat("connection '", e.peer, "': ", messaging::type_name(e.envelope.type()),
                         " has sequence ", e.envelope.sequence(), " after ", l);
        l = e.envelope.sequence();
        if (e.envelope.type() != v1::HELLO && run.empty() && e.envelope.run_id() != s.run_id())
            run = concat(messaging::type_name(e.envelope.type()), " carries run_id '",
                         e.envelope.run_id(), "', Welcome said '", s.run_id(), "'");
        if (run.empty() && e.envelope.sender() != role_name(s.options().role))
            run = "sender '" + e.envelope.sender() + "', not the node name";
        if (sum.empty() && e.envelope.arrays_size() > 0 &&
            e.envelope.arrays_checksummed() != s.sent_welcome().checksum_arrays())
            sum = concat(messaging::type_name(e.envelope.type()), " has arrays_checksummed ",
                         e.envelope.arrays_checksummed(), "; Welcome.checksum_arrays is ",
                         s.sent_welcome().checksum_arrays());
    }
    std::string refused;
    for (const auto& e : s.refused())
        refused += (refused.empty() ? "" : "; ") + e;
    const bool seq_refusal = refused.find("sequence") != std::string::npos;
    if (seq.empty() && seq_refusal) seq = refused;
    if (sum.empty() && !refused.empty() && !seq_refusal)
        sum = "refused by the messaging layer: " + refused;
    r.verdict("envelope.sequence", seq,
              concat(s.envelopes().size(), " envelopes on ", last.size(), " connections in order"));
    r.verdict("envelope.run-id", run, "run_id and sender on every envelope");
    r.verdict("envelope.checksum", sum, "arrays_checksummed as asked, every checksum verified");

    std::string hb;
    const auto& beats = s.heartbeats();
    if (!s.strangers().empty())
        hb = "messages from an unknown connection: " + s.strangers().front();
    if (hb.empty() && beats.empty()) hb = "no HEARTBEAT on '" + s.command_peer() + ".hb'";
    for (const auto& e : s.envelopes())
        if (hb.empty() && e.peer != s.command_peer() && s.welcome_sent() &&
            e.at < *s.welcome_sent())
            hb = "the heartbeat connection spoke before Welcome";
    double gap = 0;
    for (std::size_t i = 1; i < beats.size(); ++i)
        gap = std::max(gap, std::chrono::duration<double>(beats[i].at - beats[i - 1].at).count());
    // 20 intervals: far above a loaded machine's scheduling noise (ms), far below the
    // coordinator's default nodes.heartbeat_timeout (10 s = 50 of its 0.2 s intervals).
    if (hb.empty() && gap > 20 * kBeat)
        hb = concat("a gap of ", gap, " s between heartbeats (interval ", kBeat, " s)");
    r.verdict("handshake.heartbeat-connection", hb,
              concat(beats.size(), " heartbeats on '.hb', longest gap ", gap, " s (interval ",
                     kBeat, " s)"));
}

// Shutdown -> Bye -> exit 0.
void shutdown(Session& s, Report& r, bool report = true) {
    v1::Shutdown sd;
    sd.set_reason("done");
    s.send(v1::SHUTDOWN, sd, 0);
    auto bye = s.expect(v1::BYE);
    const auto code = s.wait_exit(s.options().timeout_s);
    if (!report) return;
    if (!bye)
        r.fail("shutdown.bye", with_log(s, "no BYE after SHUTDOWN"));
    else if (!bye->parse<v1::Bye>().has_counters())
        r.fail("shutdown.bye", "BYE without counters");
    else if (!code)
        r.fail("shutdown.bye", "BYE, but the process did not exit within the timeout");
    else
        r.verdict("shutdown.bye",
                  *code == 0 ? "" : concat("BYE, then exit code ", *code, ", not 0"),
                  "BYE with counters, exit 0");
}

// ---- The groups ----------------------------------------------------------------------------

const std::initializer_list<const char*> kMainChecks = {
    "handshake.hello",       "handshake.capabilities", "handshake.heartbeat-connection",
    "envelope.sequence",     "envelope.run-id",        "envelope.checksum",
    "setup.ready",           "advance.tick0",          "advance.serial",
    "advance.zero-substeps", "arrays.particle-state",  "arrays.fluid-forces",
    "arrays.grid-fields",    "physics.hydrostatic",    "shutdown.bye"};

// Handshake, setup, tick 0, two serial intervals, the zero-substep Advance, the arrays, the
// physics at rest, shutdown, and the envelope record of it all.
void main_session(const Options& o, Report& r) {
    const auto names = kMainChecks;
    if (!r.any(names)) return;
    const bool dem = o.role == v1::ROLE_DEM;
    Session s(o);
    if (!join(s, r, o.role, default_welcome(), true)) return r.skip_all(names, "needs a HELLO");
    const auto setup = scene_setup(SceneKind::coupled, o.role);
    const auto ready = set_up(s, r, setup, true);
    if (!ready) return r.skip_all(names, "needs READY");
    const std::int64_t n = setup.schedule().coupling_interval();
    const std::int64_t m = setup.schedule().cfd_steps_per_interval();
    const double dt = setup.schedule().dem_dt_s();
    std::string arrays, fields, physics;
    std::vector<std::uint64_t> ids;
    core::GridShape grid;
    std::vector<Array> sent;
    std::vector<Message> states, forces, grids;
    constexpr std::size_t kCfdParticles = 8;

    auto request = [&](std::int64_t target, std::int64_t substeps) {
        v1::Advance a;
        a.set_target_tick(target);
        a.set_substeps(substeps);
        if (dem)
            a.set_send_particle_state(true);
        else {
            a.set_send_fluid_forces(true);
            a.set_send_fields(true);
        }
        return a;
    };
    const std::set<v1::MessageType> outputs =
        dem ? std::set<v1::MessageType>{v1::PARTICLE_STATE}
            : std::set<v1::MessageType>{v1::PARTICLE_FLUID_FORCES, v1::GRID_FIELDS};
    // Each Advance's outputs, checked against the array rules as they come.
    auto look = [&](AdvanceResult& res) {
        if (dem) {
            const Message& ps = res.data.at(v1::PARTICLE_STATE);
            if (arrays.empty()) arrays = particle_state_problem(ps, setup, ready->particle_count());
            ids = ids_of(ps);
            states.push_back(ps);
        } else {
            forces.push_back(res.data.at(v1::PARTICLE_FLUID_FORCES));
            grids.push_back(res.data.at(v1::GRID_FIELDS));
            if (arrays.empty()) arrays = fluid_forces_problem(forces.back(), sent, false);
            if (fields.empty()) fields = grid_fields_problem(grids.back(), setup);
        }
    };
    if (!dem) {
        grid = messaging::from_proto(setup.cfd().grid());
        sent = particle_arrays(grid, kCfdParticles);
        send_particles(s, 0, dt, grid, kCfdParticles);
    }
    auto t0 = advance(s, request(0, 0), 0, outputs);
    if (!t0.problem.empty()) {
        r.fail("advance.tick0", t0.problem);
        return r.skip_all(names, "needs the tick-0 Advance");
    }
    look(t0);
    if (dem && arrays.empty()) arrays = start_problem(t0.data.at(v1::PARTICLE_STATE), setup);
    r.pass("advance.tick0", "outputs and Advanced{0}");
    // Idle for 10 heartbeat intervals: the heartbeat connection is watched while nothing runs.
    s.idle(10 * kBeat);
    std::string serial;
    std::int64_t tick = 0;
    for (int k = 0; k < 2 && serial.empty(); ++k) {
        if (dem)
            send_fluid_forces(s, tick, ids, false);
        else
            send_particles(s, tick + n, dt, grid, kCfdParticles);
        auto res = advance(s, request(tick + n, dem ? n : m), tick, outputs);
        serial = res.problem;
        if (serial.empty()) look(res);
        tick += n;
    }
    r.verdict("advance.serial", serial, concat("two intervals of ", n, " ticks"));
    if (serial.empty()) {
        auto res = advance(s, request(tick, 0), tick, outputs);
        std::string zero = res.problem;
        if (zero.empty()) {
            look(res);
            // The state at `tick` twice: the second ParticleState (or the fluid forces from the
            // same particles and gas) must be the same values. A node may compute its outputs
            // anew, which can differ at round-off (1e-16 relative); 1e-9 relative is far below
            // any change an Advance makes (the DEM's particles fall 5e-6 m in 10 ticks).
            if (dem)
                same_arrays(states[states.size() - 2], states.back(), zero, 1e-9);
            else
                same_arrays(forces[forces.size() - 2], forces.back(), zero, 1e-9);
        }
        r.verdict("advance.zero-substeps", zero, "outputs only, the state unchanged");
    } else {
        r.skip("advance.zero-substeps", "needs the serial Advances");
    }
    if (dem) {
        r.verdict("arrays.particle-state", arrays,
                  concat(ready->particle_count(), " particles, every rule held"));
    } else {
        r.verdict("arrays.fluid-forces", arrays,
                  concat(kCfdParticles, " rows, ids echoed in order"));
        r.verdict("arrays.grid-fields", fields, concat(grid.count(), " cells, every rule held"));
        // Gas at rest: its velocity stays below 1e-6 m/s (a free fall of the gas for one
        // interval would be g n dt = 1e-3 m/s; an unbalanced discretisation of the hydrostatic
        // pressure shows as a velocity of that order). The pressure gradient equals rho g to
        // 1 % (a well-balanced scheme holds it to round-off; 1 % is far below the 100 % a
        // gas without gravity, or a gradient of the wrong sign, would miss by).
        if (!arrays.empty() || !fields.empty() || grids.empty()) {
            r.skip("physics.hydrostatic", "needs valid GridFields and ParticleFluidForces");
        } else {
            const auto& cfd = setup.cfd();
            const double rho = cfd.density();
            const double g[3] = {cfd.gravity().x(), cfd.gravity().y(), cfd.gravity().z()};
            const double want_norm = rho * std::sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
            auto within = [&](std::span<const double> grad, const char* where) {
                for (std::size_t i = 0; i < grad.size(); ++i)
                    if (physics.empty() && std::abs(grad[i] - rho * g[i % 3]) > 0.01 * want_norm)
                        physics = concat(where, " ", i / 3, ": pressure_gradient[", i % 3,
                                         "] = ", grad[i], " Pa/m, rho g = ", rho * g[i % 3]);
            };
            const Message& last = grids.back();
            double umax = 0;
            for (double u : last.find("gas_velocity")->as_f64())
                umax = std::max(umax, std::abs(u));
            if (umax > 1e-6) physics = concat("the gas at rest moved: |u| up to ", umax, " m/s");
            within(last.find("pressure_gradient")->as_f64(), "cell");
            within(forces.back().find("pressure_gradient")->as_f64(), "particle row");
            for (double u : forces.back().find("gas_velocity")->as_f64())
                if (physics.empty() && std::abs(u) > 1e-6)
                    physics = concat("gas_velocity ", u, " m/s at a particle of a gas at rest");
            r.verdict(
                "physics.hydrostatic", physics,
                concat("|u| <= ", umax, " m/s, grad p = rho g = ", -want_norm, " Pa/m to 1 %"));
        }
    }
    shutdown(s, r);
    envelope_checks(s, r);
}

// Parallel order with dem.fluid_force fixed.
void parallel_session(const Options& o, Report& r) {
    const std::initializer_list<const char*> names = {"advance.parallel",
                                                      "advance.fluid-force-fixed"};
    if (!r.any(names)) return;
    const bool dem = o.role == v1::ROLE_DEM;
    Session s(o);
    if (!join(s, r, o.role, default_welcome(), false)) return r.skip_all(names, "needs a HELLO");
    const auto setup = scene_setup(SceneKind::coupled, o.role,
                                   {"coupling.order=parallel", "dem.fluid_force=fixed"});
    const auto ready = set_up(s, r, setup, false);
    if (!ready) return r.skip_all(names, "needs READY");
    const std::int64_t n = setup.schedule().coupling_interval();
    const std::int64_t m = setup.schedule().cfd_steps_per_interval();
    const double dt = setup.schedule().dem_dt_s();
    std::string problem, fixed;
    if (dem) {
        v1::Advance a;
        a.set_send_particle_state(true);
        auto t0 = advance(s, a, 0, {v1::PARTICLE_STATE});
        if (!t0.problem.empty())
            return r.skip_all(names, "needs the tick-0 Advance: " + t0.problem);
        const Message& start = t0.data.at(v1::PARTICLE_STATE);
        const auto ids = ids_of(start);
        // A fixed force of -m g on each particle: with no contact (the particles start apart)
        // its acceleration is 0, and it stays where it is.
        const auto radius = start.find("radius")->as_f64();
        const auto& d = setup.dem();
        std::vector<double> hold(3 * ids.size());
        for (std::size_t i = 0; i < ids.size(); ++i) {
            const double mass = d.particles().density() * 4.0 / 3.0 * M_PI * std::pow(radius[i], 3);
            hold[3 * i] = -mass * d.gravity().x();
            hold[3 * i + 1] = -mass * d.gravity().y();
            hold[3 * i + 2] = -mass * d.gravity().z();
        }
        std::int64_t tick = 0;
        Message last = start;
        for (int k = 0; k < 5 && problem.empty(); ++k) {
            send_fluid_forces(s, tick, ids, true, hold);
            a.set_target_tick(tick + n);
            a.set_substeps(n);
            auto res = advance(s, a, tick, {v1::PARTICLE_STATE});
            problem = res.problem;
            if (problem.empty()) last = res.data.at(v1::PARTICLE_STATE);
            tick += n;
        }
        if (problem.empty()) {
            const auto x0 = start.find("position")->as_f64(), x1 = last.find("position")->as_f64();
            const double t = static_cast<double>(tick) * dt;
            double worst = 0;
            for (std::size_t i = 0; i < x0.size(); ++i)
                worst = std::max(worst, std::abs(x1[i] - x0[i]));
            // Free fall would move a particle g t^2/2 = 1.2e-6 m in these 50 ticks; the force
            // cancels gravity to round-off (1e-16 relative), so 1e-12 m separates the two by
            // six orders of magnitude.
            if (worst > 1e-12)
                fixed = concat("particles held by a fixed force -m g moved up to ", worst, " m in ",
                               t, " s (free fall: ", 0.5 * 9.81 * t * t, " m)");
            r.verdict("advance.fluid-force-fixed", fixed,
                      concat("held to ", worst, " m over ", tick, " ticks"));
        }
    } else {
        const auto grid = messaging::from_proto(setup.cfd().grid());
        const auto sent = particle_arrays(grid, 8);
        send_particles(s, 0, dt, grid, 8);
        v1::Advance a;
        a.set_send_fluid_forces(true);
        auto t0 = advance(s, a, 0, {v1::PARTICLE_FLUID_FORCES});
        if (!t0.problem.empty())
            return r.skip_all(names, "needs the tick-0 Advance: " + t0.problem);
        std::int64_t tick = 0;
        for (int k = 0; k < 2 && problem.empty(); ++k) {
            send_particles(s, tick, dt, grid, 8);  // parallel: the particles of tick t
            a.set_target_tick(tick + n);
            a.set_substeps(m);
            auto res = advance(s, a, tick, {v1::PARTICLE_FLUID_FORCES});
            problem = res.problem;
            if (problem.empty() && fixed.empty())
                fixed = fluid_forces_problem(res.data.at(v1::PARTICLE_FLUID_FORCES), sent, true);
            tick += n;
        }
        if (problem.empty())
            r.verdict("advance.fluid-force-fixed", fixed, "'force' per particle, rows echoed");
    }
    r.verdict("advance.parallel", problem, "intervals in parallel order");
    if (!problem.empty()) r.skip("advance.fluid-force-fixed", "needs the parallel Advances");
    shutdown(s, r, false);
}

// Vacuum (DEM): several intervals at once, free fall, and heartbeats during a long Advance.
void heartbeat_verdict(Session& s, Report& r, const AdvanceResult& res, std::int64_t start_tick,
                       std::int64_t substeps);

void vacuum_session(const Options& o, Report& r) {
    const std::initializer_list<const char*> names = {"advance.vacuum", "physics.free-fall",
                                                      "heartbeat.busy"};
    if (o.role != v1::ROLE_DEM || !r.any(names)) return;
    Session s(o);
    if (!join(s, r, o.role, default_welcome(), false)) return r.skip_all(names, "needs a HELLO");
    const auto setup = scene_setup(SceneKind::vacuum, o.role);
    if (!set_up(s, r, setup, false)) return r.skip_all(names, "needs READY");
    const double dt = setup.schedule().dem_dt_s();
    v1::Advance a;
    a.set_send_particle_state(true);
    auto t0 = advance(s, a, 0, {v1::PARTICLE_STATE});
    if (!t0.problem.empty()) return r.skip_all(names, "needs the tick-0 Advance: " + t0.problem);
    // 0.02 s of free fall (2000 ticks, 200 intervals) in one Advance.
    const std::int64_t T = 2000;
    a.set_target_tick(T);
    a.set_substeps(T);
    auto res = advance(s, a, 0, {v1::PARTICLE_STATE}, 4 * s.options().timeout_s);
    r.verdict("advance.vacuum", res.problem, concat("one Advance of ", T, " ticks"));
    if (res.problem.empty()) {
        const Message& x0m = t0.data.at(v1::PARTICLE_STATE);
        const Message& x1m = res.data.at(v1::PARTICLE_STATE);
        std::string problem = particle_state_problem(x1m, setup, ids_of(x0m).size());
        if (problem.empty() && ids_of(x0m) != ids_of(x1m))
            problem = "the particles' ids or their order changed";
        const auto x0 = x0m.find("position")->as_f64(), v0 = x0m.find("velocity")->as_f64();
        const auto x1 = x1m.find("position")->as_f64(), v1v = x1m.find("velocity")->as_f64();
        const double g[3] = {setup.dem().gravity().x(), setup.dem().gravity().y(),
                             setup.dem().gravity().z()};
        const double gn = std::sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
        const double t = static_cast<double>(T) * dt;
        // A first-order scheme (symplectic or explicit Euler) is off by g t dt / 2 in x and
        // g dt / 2 in v for a constant force; twice that, plus 1e-9 for round-off over 2000
        // steps at |x| ~ 1e-2 m (1e-12 m), bounds any consistent integrator. Velocity Verlet,
        // granair's, is exact here.
        const double tol_x = gn * t * dt + 1e-9, tol_v = gn * dt + 1e-9;
        double ex = 0, ev = 0;
        for (std::size_t i = 0; problem.empty() && i < x0.size(); ++i) {
            const double want_x = x0[i] + v0[i] * t + 0.5 * g[i % 3] * t * t;
            const double want_v = v0[i] + g[i % 3] * t;
            ex = std::max(ex, std::abs(x1[i] - want_x));
            ev = std::max(ev, std::abs(v1v[i] - want_v));
        }
        if (problem.empty() && ex > tol_x)
            problem = concat("position off free fall by ", ex, " m after ", t, " s (allowed ",
                             tol_x, " m)");
        if (problem.empty() && ev > tol_v)
            problem = concat("velocity off g t by ", ev, " m/s (allowed ", tol_v, " m/s)");
        r.verdict("physics.free-fall", problem,
                  concat("max error ", ex, " m, ", ev, " m/s after ", t, " s"));
    } else {
        r.skip("physics.free-fall", "needs the vacuum Advance");
    }
    if (!r.wanted("heartbeat.busy")) return shutdown(s, r, false);
    // Advances of growing length until one lasts kWatch (or the node is too fast for 20 s).
    std::int64_t tick = T, steps = 2000;
    a.set_send_particle_state(false);
    const auto budget = Clock::now() + std::chrono::seconds(20);
    while (true) {
        a.set_target_tick(tick + steps);
        a.set_substeps(steps);
        auto h = advance(s, a, tick, {}, 4 * s.options().timeout_s);
        if (!h.problem.empty()) {
            r.fail("heartbeat.busy", h.problem);
            break;
        }
        if (h.seconds() >= kWatch) {
            heartbeat_verdict(s, r, h, tick, steps);
            break;
        }
        tick += steps;
        if (Clock::now() > budget || tick + 2 * steps * 4 > setup.schedule().end_tick()) {
            r.skip("heartbeat.busy", concat("the node's Advances are too fast to watch (", steps,
                                            " steps took ", h.seconds(), " s)"));
            break;
        }
        steps = static_cast<std::int64_t>(
            static_cast<double>(steps) *
            std::clamp(1.5 * kWatch / std::max(h.seconds(), 1e-3), 2.0, 16.0));
    }
    shutdown(s, r, false);
}

void heartbeat_verdict(Session& s, Report& r, const AdvanceResult& res, std::int64_t start_tick,
                       std::int64_t substeps) {
    // The window: two intervals after the Advance left and before Advanced arrived, so that a
    // heartbeat sent just before the Advance was read (idle) or just after it finished does not
    // count.
    const auto from = res.sent + std::chrono::duration_cast<Clock::duration>(
                                     std::chrono::duration<double>(2 * kBeat));
    const auto to = res.finished - std::chrono::duration_cast<Clock::duration>(
                                       std::chrono::duration<double>(2 * kBeat));
    std::vector<const HeartbeatRecord*> in;
    for (const auto& h : s.heartbeats())
        if (h.at >= from && h.at <= to) in.push_back(&h);
    std::string problem;
    std::set<std::int64_t> seen;
    double gap = 0;
    std::int64_t last = -1;
    for (std::size_t i = 0; i < in.size() && problem.empty(); ++i) {
        const auto& b = in[i]->beat;
        if (!b.busy())
            problem = "a heartbeat during the Advance says busy false";
        else if (b.substeps_total() != substeps)
            problem =
                concat("substeps_total ", b.substeps_total(), ", Advance.substeps ", substeps);
        else if (b.substep() < last || b.substep() > substeps)
            problem = concat("substep ", b.substep(), " after ", last, " (of ", substeps, ")");
        else if (b.tick() != start_tick)
            problem = concat("heartbeat tick ", b.tick(), " during the Advance from ", start_tick,
                             " (the last completed tick)");
        last = b.substep();
        seen.insert(b.substep());
        if (i > 0)
            gap = std::max(gap, std::chrono::duration<double>(in[i]->at - in[i - 1]->at).count());
    }
    const double busy_s = std::chrono::duration<double>(to - from).count();
    if (problem.empty() && in.size() < 2)
        problem = concat(in.size(), " heartbeats in ", busy_s, " s of computing");
    // See envelope_checks for the 20 intervals.
    if (problem.empty() && gap > 20 * kBeat)
        problem = concat("a gap of ", gap, " s between heartbeats while busy");
    if (problem.empty() && seen.size() < 2) problem = "substep did not rise during the Advance";
    if (problem.empty()) {
        s.idle(4 * kBeat);
        const auto& b = s.heartbeats().back().beat;
        if (b.busy() || b.tick() != res.done.tick_reached())
            problem =
                concat("after Advanced the heartbeat says busy ", b.busy(), ", tick ", b.tick());
    }
    r.verdict("heartbeat.busy", problem,
              concat(in.size(), " busy heartbeats in ", busy_s, " s, ", seen.size(),
                     " substep values, longest gap ", gap, " s"));
}

// CFD: heartbeats during an interval of many gas steps. The node's speed is unknown: fresh
// nodes with 125, 1000, then 8000 steps per interval, until an interval lasts kWatch.
void cfd_heartbeat_session(const Options& o, Report& r) {
    if (o.role != v1::ROLE_CFD || !r.wanted("heartbeat.busy")) return;
    double longest = 0;
    std::int64_t m = 0;
    for (const char* gas_dt : {"gas.dt=8.0e-6", "gas.dt=1.0e-6", "gas.dt=1.25e-7"}) {
        Session s(o);
        if (!join(s, r, o.role, default_welcome(), false))
            return r.skip("heartbeat.busy", "needs a HELLO");
        const auto setup = scene_setup(SceneKind::slow_gas, o.role, {gas_dt});
        if (!set_up(s, r, setup, false)) return r.skip("heartbeat.busy", "needs READY");
        const auto grid = messaging::from_proto(setup.cfd().grid());
        const double dt = setup.schedule().dem_dt_s();
        const std::int64_t n = setup.schedule().coupling_interval();
        m = setup.schedule().cfd_steps_per_interval();
        send_particles(s, 0, dt, grid, 8);
        v1::Advance a;
        a.set_send_fluid_forces(true);
        auto t0 = advance(s, a, 0, {v1::PARTICLE_FLUID_FORCES});
        if (!t0.problem.empty()) return r.fail("heartbeat.busy", t0.problem);
        for (std::int64_t tick = 0; tick < 3 * n; tick += n) {
            send_particles(s, tick + n, dt, grid, 8);
            a.set_target_tick(tick + n);
            a.set_substeps(m);
            auto h = advance(s, a, tick, {v1::PARTICLE_FLUID_FORCES}, 4 * s.options().timeout_s);
            if (!h.problem.empty()) return r.fail("heartbeat.busy", h.problem);
            longest = std::max(longest, h.seconds());
            if (h.seconds() >= kWatch) {
                heartbeat_verdict(s, r, h, tick, m);
                return shutdown(s, r, false);
            }
            // Too short to watch by far: no use repeating it.
            if (h.seconds() < kWatch / 4) break;
        }
        shutdown(s, r, false);
    }
    r.skip("heartbeat.busy", concat("the node's intervals of ", m,
                                    " gas steps are too fast to watch (", longest, " s)"));
}

// What the node does when the coordinator misbehaves: each in a fresh node.
void expect_error_exit(Session& s, Report& r, const std::string& name, std::set<int> codes,
                       const std::string& what) {
    auto e = s.expect(v1::ERROR);
    const auto code = s.wait_exit(s.options().timeout_s);
    std::string problem;
    if (!e)
        problem = with_log(s, what + ": no ERROR");
    else if (e->parse<v1::Error>().reason().empty())
        problem = what + ": an ERROR with no reason";
    else if (!code)
        problem = what + ": ERROR, but the node did not exit within the timeout";
    else if (!codes.count(*code))
        problem = concat(what, ": ERROR, then exit code ", *code, ", not ", *codes.begin());
    r.verdict(
        name, problem,
        e ? concat("ERROR '", e->parse<v1::Error>().reason(), "', exit ", code ? *code : -1) : "");
}

void misbehaviour_sessions(const Options& o, Report& r) {
    const auto setup = scene_setup(SceneKind::coupled, o.role);
    if (r.wanted("handshake.reject")) {
        Session s(o);
        if (s.hello()) {
            v1::Reject rej;
            rej.set_reason("node-conformance: this coordinator speaks protocol 2.0");
            s.send(v1::REJECT, rej, 0);
            const auto code = s.wait_exit(s.options().timeout_s);
            r.verdict("handshake.reject",
                      !code
                          ? "no exit within the timeout after REJECT"
                          : (*code == 3 ? "" : concat("exit code ", *code, " after REJECT, not 3")),
                      "exit 3");
        } else {
            r.skip("handshake.reject", "needs a HELLO");
        }
    }
    auto fresh = [&](const char* name, const std::function<void(Session&)>& act,
                     std::set<int> codes, const std::string& what) {
        if (!r.wanted(name)) return;
        Session s(o);
        if (!join(s, r, o.role, default_welcome(), false)) return r.skip(name, "needs a HELLO");
        act(s);
        expect_error_exit(s, r, name, codes, what);
    };
    fresh(
        "setup.bad",
        [&](Session& s) {
            // The other role's part: what the node must build is missing.
            auto bad = scene_setup(SceneKind::coupled,
                                   o.role == v1::ROLE_DEM ? v1::ROLE_CFD : v1::ROLE_DEM);
            s.send(v1::SETUP, bad, 0);
        },
        {1, 5}, "a Setup with the other role's part");
    fresh(
        "unexpected.advance-before-setup",
        [&](Session& s) {
            v1::Advance a;
            s.send(v1::ADVANCE, a, 0);
        },
        {5}, "ADVANCE before SETUP");
    fresh(
        "unexpected.unknown-type",
        [&](Session& s) { s.send(static_cast<v1::MessageType>(99), v1::Shutdown(), 0); }, {5},
        "a message of type 99");
    fresh(
        "unexpected.wrong-run-id",
        [&](Session& s) {
            s.stamp_run_id("another-run");
            s.send(v1::SETUP, setup, 0);
            s.stamp_run_id(s.run_id());
        },
        {5}, "a SETUP of another run");
    fresh(
        "unexpected.sequence-gap",
        [&](Session& s) {
            const std::string body = setup.SerializeAsString();
            v1::Envelope env;
            env.set_protocol_major(messaging::kProtocolMajor);
            env.set_protocol_minor(messaging::kProtocolMinor);
            env.set_type(v1::SETUP);
            env.set_run_id(s.run_id());
            env.set_sender("coordinator");
            env.set_sequence(s.next_sequence() + 1);  // one skipped: a lost message
            env.set_payload_length(body.size());
            env.set_payload_checksum(messaging::checksum(body, {}));
            s.send_raw({env.SerializeAsString(), body});
        },
        {5}, "a SETUP whose sequence number skips one");
    if (r.wanted("lost.coordinator")) {
        Session s(o);
        auto w = default_welcome();
        w.set_coordinator_timeout_s(1.0);
        if (!join(s, r, o.role, w, false)) return r.skip("lost.coordinator", "needs a HELLO");
        if (!set_up(s, r, setup, false)) return r.skip("lost.coordinator", "needs READY");
        s.stop_heartbeats();
        const auto t = Clock::now();
        const auto code = s.wait_exit(1.0 + s.options().timeout_s);
        const double took = std::chrono::duration<double>(Clock::now() - t).count();
        // 3 s after the timeout: a node looks at its clock between receives (granair's every
        // 20-100 ms); 3 s covers a loaded machine and is still 'soon' beside the timeout.
        std::string problem;
        if (!code)
            problem = concat("still running ", took,
                             " s after the coordinator went silent (coordinator_timeout_s 1)");
        else if (*code != 4)
            problem = concat("exit code ", *code, ", not 4");
        else if (took > 1.0 + 3.0)
            problem = concat("exit 4 only after ", took, " s (coordinator_timeout_s 1)");
        r.verdict("lost.coordinator", problem, concat("exit 4 after ", took, " s of silence"));
    }
}

// One serial run to tick 2n, saving the state at n on the way (or restoring it): the outputs
// at 2n.
struct Leg {
    std::string problem;
    std::optional<v1::NodeState> saved;
    std::optional<Message> out;
    std::vector<std::uint64_t> ids;  // DEM: the particles' ids at the save
};

Leg failed(std::string why) {
    Leg leg;
    leg.problem = std::move(why);
    return leg;
}

Leg checkpoint_leg(const Options& o, Report& r, const std::optional<v1::NodeState>& restore,
                   const std::vector<std::uint64_t>& restore_ids) {
    Leg leg;
    const bool dem = o.role == v1::ROLE_DEM;
    Session s(o);
    if (!join(s, r, o.role, default_welcome(), false)) return failed("no HELLO");
    auto setup = scene_setup(SceneKind::coupled, o.role);
    const std::int64_t n = setup.schedule().coupling_interval();
    const std::int64_t m = setup.schedule().cfd_steps_per_interval();
    const double dt = setup.schedule().dem_dt_s();
    const auto grid = dem ? core::GridShape{} : messaging::from_proto(setup.cfd().grid());
    std::vector<std::uint64_t> ids;
    std::int64_t tick = 0;
    auto step = [&](std::int64_t target) {
        v1::Advance a;
        a.set_target_tick(target);
        a.set_substeps(target == tick ? 0 : (dem ? target - tick : m));
        if (dem) {
            if (target > 0) send_fluid_forces(s, tick, ids, false);
            a.set_send_particle_state(true);
        } else {
            send_particles(s, target, dt, grid, 8);
            a.set_send_fluid_forces(true);
        }
        auto res = advance(s, a, tick, {dem ? v1::PARTICLE_STATE : v1::PARTICLE_FLUID_FORCES});
        if (res.problem.empty()) {
            leg.out = res.data.begin()->second;
            if (dem) ids = ids_of(*leg.out);
            tick = target;
        }
        return res.problem;
    };
    if (restore) {
        setup.set_restore(true);
        s.send(v1::SETUP, setup, 0);
        v1::RestoreState rs;
        rs.set_tick(restore->tick());
        rs.set_state(restore->state());
        rs.set_build(restore->build());
        s.send(v1::RESTORE_STATE, rs, 0);
        auto ready = s.expect(v1::READY);
        if (!ready) return failed(with_log(s, "no READY after Setup{restore} and RESTORE_STATE"));
        if (ready->parse<v1::Ready>().tick() != restore->tick())
            return failed(concat("Ready.tick ", ready->parse<v1::Ready>().tick(),
                                 " after a restore at ", restore->tick()));
        tick = restore->tick();
        ids = restore_ids;
    } else {
        if (!set_up(s, r, setup, false)) return failed("no READY");
        if (auto p = step(0); !p.empty()) return failed(p);
        if (auto p = step(n); !p.empty()) return failed(p);
        leg.ids = ids;
        v1::SaveState ss;
        ss.set_tick(n);
        s.send(v1::SAVE_STATE, ss, n);
        auto st = s.expect(v1::NODE_STATE);
        if (!st) return failed(with_log(s, "no NODE_STATE after SAVE_STATE"));
        leg.saved = st->parse<v1::NodeState>();
        if (leg.saved->tick() != n)
            return failed(concat("NodeState.tick ", leg.saved->tick(), ", not ", n));
        if (leg.saved->format().empty() || leg.saved->build().empty())
            return failed("NodeState without format or build");
    }
    if (auto p = step(2 * n); !p.empty()) return failed(p);
    shutdown(s, r, false);
    return leg;
}

void checkpoint_sessions(const Options& o, Report& r) {
    if (!r.wanted("checkpoint.round-trip")) return;
    {
        Session probe(o);
        auto h = probe.hello();
        if (!h) return r.skip("checkpoint.round-trip", "needs a HELLO");
        if (!has_model(*h, messaging::models::checkpoint))
            return r.skip("checkpoint.round-trip",
                          "the node does not declare the model 'checkpoint'");
    }
    const Leg a = checkpoint_leg(o, r, std::nullopt, {});
    if (!a.problem.empty() || !a.saved || !a.out)
        return r.fail("checkpoint.round-trip", "saving: " + a.problem);
    const Leg b = checkpoint_leg(o, r, a.saved, a.ids);
    if (!b.problem.empty() || !b.out)
        return r.fail("checkpoint.round-trip", "restoring: " + b.problem);
    // Bit for bit: the model 'checkpoint' promises a resumed run equal to the uninterrupted one
    // (common/messaging/names.hpp; protocol.md 'Checkpoints'), and both legs get the same inputs.
    std::string why;
    same_arrays(*a.out, *b.out, why);
    r.verdict("checkpoint.round-trip", why,
              concat("state of ", a.saved->state().size(), " bytes ('", a.saved->format(),
                     "'): the resumed run's outputs at tick ", 2 * 10, " are the same bits"));
}

// Shared memory allowed and arrays large enough for it: the data arrive whole, whichever way.
void shm_session(const Options& o, Report& r) {
    if (!r.wanted("shm.optional")) return;
    const bool dem = o.role == v1::ROLE_DEM;
    Session s(o);
    auto w = default_welcome();
    w.set_shared_memory(true);
    auto h = s.hello();
    if (!h) return r.skip("shm.optional", "needs a HELLO");
    s.allow_shared_memory(concat("/granair-", h->pid(), "-"));
    s.welcome(w);
    const auto setup = scene_setup(SceneKind::large, o.role);
    const auto ready = set_up(s, r, setup, false);
    if (!ready) return r.skip("shm.optional", "needs READY");
    const std::int64_t n = setup.schedule().coupling_interval();
    const std::int64_t m = setup.schedule().cfd_steps_per_interval();
    const double dt = setup.schedule().dem_dt_s();
    const auto grid = dem ? core::GridShape{} : messaging::from_proto(setup.cfd().grid());
    constexpr std::size_t kMany = 12000;  // 12000 x 3 x 8 bytes = 288 kB > 256 KiB
    std::string problem;
    int shared = 0, arrays = 0;
    std::vector<std::uint64_t> ids;
    const auto sent = dem ? std::vector<Array>{} : particle_arrays(grid, kMany);
    std::int64_t tick = 0;
    for (int k = 0; k < 3 && problem.empty(); ++k) {
        const std::int64_t target = k == 0 ? 0 : tick + n;
        v1::Advance a;
        a.set_target_tick(target);
        a.set_substeps(k == 0 ? 0 : (dem ? n : m));
        if (dem) {
            if (k > 0) send_fluid_forces(s, tick, ids, false);
            a.set_send_particle_state(true);
        } else {
            send_particles(s, target, dt, grid, kMany);
            a.set_send_fluid_forces(true);
            a.set_send_fields(true);
        }
        auto res =
            advance(s, a, tick,
                    dem ? std::set<v1::MessageType>{v1::PARTICLE_STATE}
                        : std::set<v1::MessageType>{v1::PARTICLE_FLUID_FORCES, v1::GRID_FIELDS},
                    4 * s.options().timeout_s);
        problem = res.problem;
        if (!problem.empty()) break;
        for (const auto& [type, msg] : res.data) {
            for (const auto& d : msg.envelope.arrays()) {
                ++arrays;
                if (d.has_shared()) ++shared;
            }
        }
        if (dem) {
            problem = particle_state_problem(res.data.at(v1::PARTICLE_STATE), setup,
                                             ready->particle_count());
            ids = ids_of(res.data.at(v1::PARTICLE_STATE));
        } else {
            problem = fluid_forces_problem(res.data.at(v1::PARTICLE_FLUID_FORCES), sent, false);
            if (problem.empty()) problem = grid_fields_problem(res.data.at(v1::GRID_FIELDS), setup);
        }
        tick = target;
    }
    if (!problem.empty()) return r.fail("shm.optional", problem);
    shutdown(s, r, false);
    std::string left;
    const std::string prefix = concat("granair-", h->pid(), "-");
    for (const auto& e : std::filesystem::directory_iterator("/dev/shm"))
        if (e.path().filename().string().starts_with(prefix))
            left = "/" + e.path().filename().string();
    r.verdict("shm.optional", left.empty() ? "" : "segment " + left + " left after the node exited",
              shared > 0
                  ? concat(shared, " of ", arrays, " arrays through shared memory, all released")
                  : concat("frames only (", arrays, " arrays; shared memory is optional)"));
}

}  // namespace

const std::vector<CheckInfo>& catalogue() {
    return kCatalogue;
}

Totals run_checks(const Options& o, const std::string& only, std::ostream& out) {
    Report r(o.role, only, out);
    const std::vector<
        std::pair<std::function<void(const Options&, Report&)>, std::vector<std::string>>>
        groups = {
            {main_session, {kMainChecks.begin(), kMainChecks.end()}},
            {parallel_session, {"advance.parallel", "advance.fluid-force-fixed"}},
            {vacuum_session, {"advance.vacuum", "physics.free-fall", "heartbeat.busy"}},
            {cfd_heartbeat_session, {"heartbeat.busy"}},
            {misbehaviour_sessions,
             {"handshake.reject", "setup.bad", "unexpected.advance-before-setup",
              "unexpected.unknown-type", "unexpected.wrong-run-id", "unexpected.sequence-gap",
              "lost.coordinator"}},
            {checkpoint_sessions, {"checkpoint.round-trip"}},
            {shm_session, {"shm.optional"}},
        };
    for (const auto& [run, names] : groups) {
        r.started(names);
        try {
            run(o, r);
        } catch (const std::exception& e) {
            r.fail_unreported(std::string("the exchange broke off: ") + e.what());
        }
    }
    return r.totals;
}

}  // namespace granair::conformance
