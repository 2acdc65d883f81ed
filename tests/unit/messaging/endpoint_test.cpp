// The envelope protocol over a real ipc socket pair: what arrives is what was sent, and every
// kind of damage is refused with a message that says what was wrong.
#include <gtest/gtest.h>

#include "common/messaging/endpoint.hpp"
#include "granair/v1/exchange.pb.h"
#include "tests/support/test_support.hpp"

namespace granair::messaging {
namespace {

using namespace std::chrono_literals;

class EndpointTest : public ::testing::Test {
  protected:
    EndpointTest()
        : router_(Endpoint::bind_router(ctx_, "ipc://" + (dir_ / "e.sock"), "coordinator")),
          dealer_(Endpoint::connect_dealer(ctx_, router_.endpoint(), "node-1", "dem")) {}

    Received receive() {
        auto r = router_.receive(5s);
        EXPECT_NE(r.status, ReceiveStatus::timeout);
        return r;
    }
    // A valid PARTICLE_STATE's frames (envelope, payload, arrays), for tampering with.
    std::vector<std::string> frames(bool arrays_checksummed, std::uint64_t sequence = 1) {
        v1::ParticleState ps;
        ps.set_count(2);
        std::vector<Array> arrays = {Array::f64("position", {1, 2, 3, 4, 5, 6}, 3)};
        const std::string body = ps.SerializeAsString();
        v1::Envelope env;
        env.set_protocol_major(kProtocolMajor);
        env.set_type(v1::PARTICLE_STATE);
        env.set_sender("dem");
        env.set_sequence(sequence);
        env.set_payload_length(body.size());
        env.set_arrays_checksummed(arrays_checksummed);
        env.set_payload_checksum(checksum(body, arrays, arrays_checksummed));
        *env.add_arrays() = arrays[0].descriptor();
        const auto* bytes = static_cast<const char*>(arrays[0].data());
        return {env.SerializeAsString(), body, std::string(bytes, arrays[0].bytes())};
    }

    testing::TempDir dir_;
    Context ctx_;
    Endpoint router_;
    Endpoint dealer_;
};

TEST_F(EndpointTest, PayloadAndArraysArriveIntactWithSenderTickAndSequence) {
    v1::ParticleState ps;
    ps.set_tick(42);
    ps.set_count(2);
    const std::vector<double> pos = {0.5, -1.25, 3e-7, 7, 8, 9};
    ASSERT_TRUE(
        dealer_.send(v1::PARTICLE_STATE, ps, 42,
                     {Array::u64("id", {11, 12}), Array::copy_f64("position", pos.data(), 2, 3)}));
    auto r = receive();
    ASSERT_EQ(r.status, ReceiveStatus::message) << r.error;
    EXPECT_EQ(r.peer, "node-1");
    EXPECT_EQ(r.message.sender(), "dem");
    EXPECT_EQ(r.message.tick(), 42);
    EXPECT_EQ(r.message.envelope.sequence(), 1u);
    EXPECT_EQ(r.message.parse<v1::ParticleState>().count(), 2u);
    const auto p = r.message.array("position", v1::FLOAT64, 3, 2).as_f64();
    EXPECT_EQ(std::vector<double>(p.begin(), p.end()), pos);
    const auto id = r.message.array("id", v1::UINT64, 1, 2).as_u64();
    EXPECT_EQ(id[1], 12u);
    // The next message is numbered 2.
    ASSERT_TRUE(dealer_.send(v1::HEARTBEAT, v1::ParticleState(), 43));
    EXPECT_EQ(receive().message.envelope.sequence(), 2u);
}

TEST_F(EndpointTest, ArrayOfTheWrongShapeIsNamedWhenRead) {
    v1::ParticleState ps;
    ASSERT_TRUE(dealer_.send(v1::PARTICLE_STATE, ps, 0, {Array::f64("position", {1, 2, 3}, 1)}));
    auto r = receive();
    ASSERT_EQ(r.status, ReceiveStatus::message);
    try {
        r.message.array("position", v1::FLOAT64, 3);
        FAIL() << "a 1-component array was accepted as 3-component";
    } catch (const ProtocolError& e) {
        EXPECT_NE(std::string(e.what()).find("'position' has 1 components, expected 3"),
                  std::string::npos)
            << e.what();
    }
}

TEST_F(EndpointTest, CorruptedArrayBytesFailTheChecksum) {
    auto f = frames(true);
    f[2][5] ^= 0x10;
    dealer_.send_raw(f);
    auto r = receive();
    ASSERT_EQ(r.status, ReceiveStatus::malformed);
    EXPECT_NE(r.error.find("fails its checksum"), std::string::npos) << r.error;
}

TEST_F(EndpointTest, WithoutArrayChecksumsOnlyLengthsAreChecked) {
    auto f = frames(false);
    f[2][5] ^= 0x10;  // not detected: the sender chose not to checksum arrays
    dealer_.send_raw(f);
    EXPECT_EQ(receive().status, ReceiveStatus::message);
    auto g = frames(false, 2);
    g[1][0] ^= 0x01;  // the payload is still covered
    dealer_.send_raw(g);
    auto r = receive();
    ASSERT_EQ(r.status, ReceiveStatus::malformed);
    EXPECT_NE(r.error.find("fails its checksum"), std::string::npos) << r.error;
}

TEST_F(EndpointTest, ShortArrayFrameIsRefusedWithBothSizes) {
    auto f = frames(true);
    f[2].resize(40);
    dealer_.send_raw(f);
    auto r = receive();
    ASSERT_EQ(r.status, ReceiveStatus::malformed);
    EXPECT_NE(r.error.find("array 'position' has 40 bytes"), std::string::npos) << r.error;
    EXPECT_NE(r.error.find("needs 48"), std::string::npos) << r.error;
}

TEST_F(EndpointTest, MissingArrayFrameIsRefused) {
    auto f = frames(true);
    f.pop_back();
    dealer_.send_raw(f);
    auto r = receive();
    ASSERT_EQ(r.status, ReceiveStatus::malformed);
    EXPECT_NE(r.error.find("0 array frame(s), the envelope declares 1"), std::string::npos)
        << r.error;
}

TEST_F(EndpointTest, SequenceGapIsReportedAsALostMessage) {
    dealer_.send_raw(frames(true, 3));
    auto r = receive();
    ASSERT_EQ(r.status, ReceiveStatus::malformed);
    EXPECT_NE(r.error.find("sequence number 3, expected 1"), std::string::npos) << r.error;
}

TEST_F(EndpointTest, OtherMajorVersionIsRefusedNamingBoth) {
    auto f = frames(true);
    v1::Envelope env;
    ASSERT_TRUE(env.ParseFromString(f[0]));
    env.set_protocol_major(kProtocolMajor + 1);
    f[0] = env.SerializeAsString();
    dealer_.send_raw(f);
    auto r = receive();
    ASSERT_EQ(r.status, ReceiveStatus::malformed);
    EXPECT_NE(r.error.find("speaks protocol 2.0, this process speaks 1.0"), std::string::npos)
        << r.error;
}

TEST_F(EndpointTest, BytesThatAreNoEnvelopeAreRefused) {
    dealer_.send_raw({std::string("\xff\xff\xff\xff\xff\xff", 6), "x"});
    auto r = receive();
    ASSERT_EQ(r.status, ReceiveStatus::malformed);
    EXPECT_NE(r.error.find("does not parse"), std::string::npos) << r.error;
    dealer_.send_raw({"only one frame"});
    auto r2 = receive();
    ASSERT_EQ(r2.status, ReceiveStatus::malformed);
    EXPECT_NE(r2.error.find("1 frame(s)"), std::string::npos) << r2.error;
}

TEST_F(EndpointTest, SendingToAPeerThatIsGoneReturnsFalse) {
    EXPECT_FALSE(router_.send(v1::SHUTDOWN, v1::ParticleState(), 0, {}, "nobody"));
}

}  // namespace
}  // namespace granair::messaging
