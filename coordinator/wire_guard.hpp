#pragma once
// What guards the coordinator's socket against peers that are not its nodes
// (docs/protocol.md, "Security"): the spawned nodes' secret, the frame size limit, and a
// bounded log of what strangers sent.
#include <chrono>
#include <cstdint>
#include <set>
#include <string>

#include "common/config/scene.hpp"
#include "common/messaging/curve.hpp"

namespace granair::coordinator {

// 32 random bytes from the kernel's generator, as 64 hex digits: the secret each spawned node
// must repeat in its Hello. Throws core::Error if the generator cannot be read.
std::string make_spawn_secret();

// a == b in a time that does not depend on where they first differ.
bool secrets_match(const std::string& a, const std::string& b);

// The largest frame a node may send in this scene (ZMQ_MAXMSGSIZE of the coordinator's
// socket): the largest array (3 float64 components per particle or per gas cell) plus
// 1 MiB for the envelope and payload frames, which are far smaller.
std::int64_t max_frame_bytes(const config::Scene& scene);

// The keys of nodes.curve: the coordinator's pair and the nodes' authorized public keys.
// Throws core::InputError naming the file that is missing or holds no key, and core::Error if
// this libzmq has no CURVE.
struct CurveKeys {
    messaging::KeyPair server;
    std::set<std::string> authorized;
};
CurveKeys load_curve_keys(const config::Nodes& nodes);

// Log lines about messages from peers that are not nodes of the run, bounded: the first
// kFirstLines in full, then one line every kSummaryEvery with how many were dropped since.
class StrangerLog {
  public:
    static constexpr int kFirstLines = 5;
    static constexpr std::chrono::seconds kSummaryEvery{5};

    // Counts one dropped message; logs `what` (a warning) if the bound allows.
    void dropped(const std::string& what);
    // Logs the count not yet reported, if any (at the end of the run).
    void flush();
    std::uint64_t total() const { return total_; }

  private:
    std::uint64_t total_ = 0, unreported_ = 0;
    std::chrono::steady_clock::time_point next_summary_{};
};

}  // namespace granair::coordinator
