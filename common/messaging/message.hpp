#pragma once
// One protocol message: envelope, payload bytes and bulk arrays (envelope.proto).
#include <cstdint>
#include <string>
#include <vector>

#include "common/core/check.hpp"
#include "common/messaging/array.hpp"
#include "granair/v1/envelope.pb.h"

namespace google::protobuf {
class MessageLite;
}

namespace granair::messaging {

// The protocol version this build speaks.
inline constexpr std::uint32_t kProtocolMajor = v1::PROTOCOL_MAJOR;
// 1.1: CFD ParticleFluidForces, CfdScene 5-11; 1.2: ParticleSet.positions;
// 1.3: DemScene.load_balance; 1.4: the gas model options (CfdScene 14-17, GasBoundary.profile)
// as enums in place of strings; 1.5: Hello.spawn_secret, checkpoints (SAVE_STATE, NODE_STATE,
// RESTORE_STATE, Setup.restore) and ParticleSet.radii; 1.6: Setup.node_config (a node's own
// files: a LIGGGHTS deck and its meshes); 1.7: CfdScene.particle_walls (the walls the particles
// cannot cross, for the gas node's void fraction), DemScene.dashpot (dem.contact.dashpot) and
// the other additions of docs/protocol.md; 1.8: periodic particle boundaries (DemScene
// periodic_x/y/z, CfdScene particle_periodic_x/y/z); 1.9: the interactions a scene switches off
// (CfdScene.one_way, DemScene/CfdScene drag_off, pressure_gradient_off) and
// Advance.kinematics_only, and DemScene.fixed_threads (dem.thread_team)
inline constexpr std::uint32_t kProtocolMinor = 9;

// Printable names ("ADVANCE") for logs and errors.
std::string type_name(v1::MessageType type);

// Sends protobuf's own log lines (it writes one to stderr for every string field that is not
// UTF-8 in a message it refuses: a stranger's garbage) through core::log, bounded: the first
// kLibraryLogLines in full, then one line counting them at every 1000th. Call once at start.
inline constexpr std::uint64_t kLibraryLogLines = 5;
void bound_protobuf_log();

// A message that breaks the protocol (bad frames, wrong content): the coordinator ends the
// run naming the sender; a node reports it as an Error.
class ProtocolError : public core::Error {
  public:
    using core::Error::Error;
};

struct Message {
    v1::Envelope envelope;
    std::string payload;        // serialized payload message (frame 1)
    std::vector<Array> arrays;  // frames 2..

    v1::MessageType type() const { return envelope.type(); }
    std::int64_t tick() const { return envelope.tick(); }
    const std::string& sender() const { return envelope.sender(); }

    // Parses the payload as P; throws ProtocolError naming the sender if it does not parse.
    template <typename P>
    P parse() const {
        P p;
        parse_into(p);
        return p;
    }
    void parse_into(google::protobuf::MessageLite& out) const;

    // The array called `name`, checked: dtype, components and (if expected_count >= 0) count.
    // Throws ProtocolError naming the sender, the message and what does not match.
    const Array& array(const std::string& name, v1::DType dtype, std::uint32_t components,
                       std::int64_t expected_count = -1) const;
    const Array* find(const std::string& name) const;
};

// The envelope's checksum (envelope.proto, "Integrity"): XXH3-64 of the payload followed,
// if with_arrays, by each array's digest as 8 little-endian bytes.
std::uint64_t checksum(const std::string& payload, const std::vector<Array>& arrays,
                       bool with_arrays = true);

}  // namespace granair::messaging
