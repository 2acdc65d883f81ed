// Secrets, frame limits and the strangers' log (wire_guard.hpp).
#include "coordinator/wire_guard.hpp"

#include <algorithm>
#include <cstdio>
#include <fstream>

#include "common/core/check.hpp"
#include "common/core/log.hpp"

namespace granair::coordinator {

std::string make_spawn_secret() {
    std::ifstream in("/dev/urandom", std::ios::binary);
    unsigned char bytes[32] = {};
    in.read(reinterpret_cast<char*>(bytes), sizeof bytes);
    core::check(in.gcount() == static_cast<std::streamsize>(sizeof bytes),
                "cannot read /dev/urandom for the nodes' secret");
    std::string hex;
    for (unsigned char b : bytes) {
        char two[3];
        std::snprintf(two, sizeof two, "%02x", b);
        hex += two;
    }
    return hex;
}

bool secrets_match(const std::string& a, const std::string& b) {
    if (a.size() != b.size()) return false;
    unsigned char diff = 0;
    for (std::size_t i = 0; i < a.size(); ++i)
        diff |= static_cast<unsigned char>(a[i] ^ b[i]);
    return diff == 0;
}

std::int64_t max_frame_bytes(const config::Scene& scene) {
    std::int64_t rows = scene.dem.particles.count;
    if (scene.gas) rows = std::max(rows, scene.gas->grid.cell_count());
    return rows * 3 * 8 + (std::int64_t{1} << 20);
}

CurveKeys load_curve_keys(const config::Nodes& nodes) {
    core::check(messaging::curve_available(),
                "nodes.curve: this libzmq has no CURVE (it was "
                "built without libsodium)");
    return {messaging::read_secret_key(nodes.curve_secret_key),
            messaging::read_authorized_keys(nodes.curve_authorized_keys)};
}

void StrangerLog::dropped(const std::string& what) {
    ++total_;
    const auto now = std::chrono::steady_clock::now();
    if (total_ <= kFirstLines) {
        core::log_warn("ignored ", what);
        if (total_ == kFirstLines) {
            core::log_warn(
                "further messages from peers that are not nodes of this run are "
                "counted, and reported every ",
                kSummaryEvery.count(), " s");
            next_summary_ = now + kSummaryEvery;
        }
        return;
    }
    ++unreported_;
    if (now >= next_summary_) flush();
}

void StrangerLog::flush() {
    if (unreported_ == 0) return;
    core::log_warn("ignored ", unreported_,
                   " more message(s) from peers that are not nodes of "
                   "this run (",
                   total_, " in all); the last: see above");
    unreported_ = 0;
    next_summary_ = std::chrono::steady_clock::now() + kSummaryEvery;
}

}  // namespace granair::coordinator
