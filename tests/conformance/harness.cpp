// The coordinator's side of one node under test (harness.hpp).
#include "tests/conformance/harness.hpp"

#include <unistd.h>

#include <csignal>

#include <cstdlib>
#include <random>
#include <sstream>
#include <thread>

#include "common/messaging/spawn_secret.hpp"

namespace granair::conformance {
namespace {

using namespace std::chrono_literals;

std::string random_hex(int digits) {
    std::random_device rd;
    std::ostringstream s;
    s << std::hex;
    for (int i = 0; i < digits; ++i)
        s << (rd() & 0xf);
    return s.str();
}

std::chrono::milliseconds ms(double seconds) {
    return std::chrono::milliseconds(static_cast<long long>(seconds * 1000));
}

// Starts the node as coordinator/session.cpp does: its words, then --connect and --name; the
// spawn secret in its environment only (spawn_secret.hpp says why not on the command line).
testing::Process spawn(const Options& o, const std::string& endpoint, const std::string& log,
                       const std::string& secret) {
    std::vector<std::string> argv = o.command;
    argv.insert(argv.end(), {"--connect", endpoint, "--name", role_name(o.role)});
    ::setenv(messaging::kSpawnSecretVariable, secret.c_str(), 1);
    testing::Process p(argv, log);
    ::unsetenv(messaging::kSpawnSecretVariable);
    return p;
}

}  // namespace

std::string role_name(v1::Role role) {
    return role == v1::ROLE_CFD ? "cfd" : "dem";
}

Session::Session(const Options& options)
    : options_(options),
      router_(messaging::Endpoint::bind_router(context_, "ipc://" + dir_.path() + "/c.sock",
                                               "coordinator")),
      node_(spawn(options_, router_.endpoint(), dir_ / "node.log", "secret-" + random_hex(16))),
      run_id_("conformance-" + random_hex(8)) {}

Session::~Session() {
    node_.signal(SIGKILL);
    node_.wait(5000ms);
}

void Session::pump(std::chrono::milliseconds wait) {
    const auto now = Clock::now();
    if (pumping_ && now >= next_beat_) {
        v1::Heartbeat hb;
        router_.send(v1::HEARTBEAT, hb, 0, {}, peer_ + std::string(messaging::kHeartbeatSuffix));
        next_beat_ = now + ms(welcome_.heartbeat_interval_s());
    }
    auto r = router_.receive(wait);
    if (r.status == messaging::ReceiveStatus::timeout) return;
    if (r.status == messaging::ReceiveStatus::malformed) {
        refused_.push_back(r.error);
        return;
    }
    envelopes_.push_back({r.peer, r.message.envelope, Clock::now()});
    if (peer_.empty() && r.message.type() == v1::HELLO) peer_ = r.peer;
    if (r.peer == peer_) {
        inbox_.push_back(std::move(r.message));
    } else if (!peer_.empty() && r.peer == peer_ + std::string(messaging::kHeartbeatSuffix)) {
        if (r.message.type() == v1::HEARTBEAT)
            heartbeats_.push_back({Clock::now(), r.message.parse<v1::Heartbeat>()});
    } else {
        strangers_.push_back(r.peer + " sent " + messaging::type_name(r.message.type()));
    }
}

std::optional<messaging::Message> Session::next(double seconds) {
    const auto deadline = Clock::now() + ms(seconds < 0 ? options_.timeout_s : seconds);
    while (inbox_.empty() && Clock::now() < deadline)
        pump(10ms);
    if (inbox_.empty()) return std::nullopt;
    auto m = std::move(inbox_.front());
    inbox_.pop_front();
    return m;
}

std::optional<messaging::Message> Session::expect(v1::MessageType type, double seconds) {
    const auto deadline = Clock::now() + ms(seconds < 0 ? options_.timeout_s : seconds);
    while (true) {
        const double left = std::chrono::duration<double>(deadline - Clock::now()).count();
        if (left <= 0) return std::nullopt;
        auto m = next(left);
        if (!m) return std::nullopt;
        if (m->type() == type) return m;
        skipped_.push_back(std::move(*m));
    }
}

std::optional<v1::Hello> Session::hello() {
    auto m = next();
    if (!m || m->type() != v1::HELLO) {
        if (m) skipped_.push_back(std::move(*m));
        return std::nullopt;
    }
    return m->parse<v1::Hello>();
}

void Session::welcome(v1::Welcome w) {
    w.set_run_id(run_id_);
    welcome_ = w;
    if (!shm_prefix_.empty()) {
        router_.allow_shared_memory(peer_, shm_prefix_);
        router_.allow_shared_memory(peer_ + std::string(messaging::kHeartbeatSuffix), shm_prefix_);
    }
    router_.set_run_id(run_id_);
    router_.set_checksum_arrays(w.checksum_arrays());
    send(v1::WELCOME, w, 0);
    welcome_at_ = Clock::now();
    pumping_ = true;
    next_beat_ = Clock::now();
}

void Session::send(v1::MessageType type, const google::protobuf::MessageLite& payload,
                   std::int64_t tick, std::vector<messaging::Array> arrays) {
    router_.send(type, payload, tick, std::move(arrays), peer_);
}

void Session::send_raw(const std::vector<std::string>& frames) {
    router_.send_raw(frames, peer_);
}

std::optional<int> Session::wait_exit(double seconds) {
    const auto deadline = Clock::now() + ms(seconds);
    while (Clock::now() < deadline) {
        if (auto code = node_.wait(0ms)) return code;
        pump(10ms);
    }
    return node_.wait(0ms);
}

void Session::idle(double seconds) {
    const auto deadline = Clock::now() + ms(seconds);
    while (Clock::now() < deadline)
        pump(10ms);
}

std::string Session::log_tail() const {
    std::string log = node_.log();
    while (!log.empty() && (log.back() == '\n' || log.back() == ' '))
        log.pop_back();
    const auto nl = log.rfind('\n');
    std::string last = nl == std::string::npos ? log : log.substr(nl + 1);
    if (last.size() > 300) last = last.substr(0, 300) + "...";
    return last;
}

}  // namespace granair::conformance
