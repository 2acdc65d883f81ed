// The envelope protocol over a real ipc socket pair: what arrives is what was sent, and every
// kind of damage is refused with a message that says what was wrong.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <random>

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
          dealer_(Endpoint::connect_dealer(ctx_, router_.endpoint(), "node-1", "dem")) {
        // node-1 may name any granair segment; node-2 (the tests of a stranger) none.
        router_.allow_shared_memory("node-1", "/granair-");
    }

    // frames() with its array moved into shared memory: the descriptor names `segment` of
    // `size` bytes at `offset`, declares `count` float64 values, and the frame is empty.
    std::vector<std::string> shared_frames(const std::string& segment, std::uint64_t size,
                                           std::uint64_t offset, std::uint64_t count) {
        auto f = frames(true);
        v1::Envelope env;
        EXPECT_TRUE(env.ParseFromString(f[0]));
        auto* d = env.mutable_arrays(0);
        d->set_count(count);
        d->set_components(1);
        d->mutable_shared()->set_segment(segment);
        d->mutable_shared()->set_size(size);
        d->mutable_shared()->set_offset(offset);
        f[0] = env.SerializeAsString();
        f[2].clear();
        return f;
    }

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

TEST_F(EndpointTest, RepeatedSequenceNumberIsReportedAsADuplicateNotALoss) {
    dealer_.send_raw(frames(true, 1));
    ASSERT_EQ(receive().status, ReceiveStatus::message);
    dealer_.send_raw(frames(true, 1));  // the same message again
    auto r = receive();
    ASSERT_EQ(r.status, ReceiveStatus::malformed);
    EXPECT_NE(r.error.find("a duplicated message: number 1 was already received"),
              std::string::npos)
        << r.error;
    EXPECT_EQ(r.error.find("lost"), std::string::npos) << r.error;
}

TEST_F(EndpointTest, ArrayWhoseByteCountWrapsAroundIsRefused) {
    // 2^61 float64 values are 2^64 bytes, which wraps around to 0: an empty frame must not
    // pass for them (a reader would trust the count).
    auto f = frames(false);
    v1::Envelope env;
    ASSERT_TRUE(env.ParseFromString(f[0]));
    env.mutable_arrays(0)->set_count(std::uint64_t{1} << 61);
    env.mutable_arrays(0)->set_components(1);
    f[0] = env.SerializeAsString();
    f[2].clear();
    dealer_.send_raw(f);
    auto r = receive();
    ASSERT_EQ(r.status, ReceiveStatus::malformed);
    EXPECT_NE(r.error.find("more bytes than can be addressed"), std::string::npos) << r.error;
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
    EXPECT_NE(r.error.find("speaks protocol 2.0, this process speaks 1." +
                           std::to_string(messaging::kProtocolMinor)),
              std::string::npos)
        << r.error;
}

TEST_F(EndpointTest, MessageOfAnotherRunIsRefusedNamingBothRuns) {
    router_.expect_run_id("run-b");
    dealer_.set_run_id("run-a");
    v1::ParticleState ps;
    ASSERT_TRUE(dealer_.send(v1::HEARTBEAT, ps, 0));
    auto r = receive();
    ASSERT_EQ(r.status, ReceiveStatus::malformed);
    EXPECT_NE(r.error.find("belongs to run 'run-a', this is run 'run-b'"), std::string::npos)
        << r.error;
    // A Hello is the one message sent before a run exists (a new connection: the refused
    // message above left a gap in the first one's sequence).
    auto fresh = Endpoint::connect_dealer(ctx_, router_.endpoint(), "node-3", "dem");
    ASSERT_TRUE(fresh.send(v1::HELLO, ps, 0));
    EXPECT_EQ(receive().status, ReceiveStatus::message);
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

// ---------------------------------------------------------------- shared memory

TEST_F(EndpointTest, LargeArrayGoesThroughSharedMemoryAndIsReleasedWhenDropped) {
    dealer_.enable_shared_memory(true);
    ASSERT_NE(dealer_.shm_pool(), nullptr);
    std::vector<double> values(100000);  // 800 kB: above ShmPool::kMinBytes
    for (std::size_t i = 0; i < values.size(); ++i)
        values[i] = 0.5 * static_cast<double>(i);
    auto send = [&] {
        v1::ParticleState ps;
        ASSERT_TRUE(dealer_.send(v1::PARTICLE_STATE, ps, 0,
                                 {Array::copy_f64("position", values.data(), values.size() / 2, 2,
                                                  dealer_.shm_pool())}));
    };
    send();
    {
        auto r = receive();
        ASSERT_EQ(r.status, ReceiveStatus::message) << r.error;
        EXPECT_TRUE(r.message.envelope.arrays(0).has_shared());  // no frame: a reference
        const auto got = r.message.array("position", v1::FLOAT64, 2, 50000).as_f64();
        EXPECT_EQ(std::vector<double>(got.begin(), got.end()), values);
        EXPECT_EQ(dealer_.shm_pool()->busy_count(), 1u);  // the receiver still holds it
    }
    // Dropped: the router announces the release with its next call; the dealer takes it in.
    (void)router_.receive(1ms);
    ASSERT_TRUE(testing::wait_until(
        [&] {
            (void)dealer_.receive(1ms);
            return dealer_.shm_pool()->busy_count() == 0;
        },
        5s));
    send();  // the segment is reused, not a new one
    EXPECT_EQ(dealer_.shm_pool()->segment_count(), 1u);
    EXPECT_EQ(receive().status, ReceiveStatus::message);
}

TEST_F(EndpointTest, SmallArraysAndDisabledSharedMemoryUseFrames) {
    std::vector<double> small(100, 1.0), large(100000, 2.0);
    v1::ParticleState ps;
    dealer_.enable_shared_memory(true);
    ASSERT_TRUE(dealer_.send(v1::PARTICLE_STATE, ps, 0,
                             {Array::copy_f64("a", small.data(), 100, 1, dealer_.shm_pool())}));
    EXPECT_FALSE(receive().message.envelope.arrays(0).has_shared());
    dealer_.enable_shared_memory(false);
    EXPECT_EQ(dealer_.shm_pool(), nullptr);
    ASSERT_TRUE(dealer_.send(v1::PARTICLE_STATE, ps, 0,
                             {Array::copy_f64("b", large.data(), large.size(), 1, nullptr)}));
    auto r = receive();
    ASSERT_EQ(r.status, ReceiveStatus::message);
    EXPECT_FALSE(r.message.envelope.arrays(0).has_shared());
    EXPECT_EQ(r.message.array("b", v1::FLOAT64, 1, 100000).as_f64()[99999], 2.0);
}

TEST_F(EndpointTest, ForwardedSharedArrayTravelsOnAsAFrame) {
    auto other = Endpoint::connect_dealer(ctx_, router_.endpoint(), "node-2", "cfd");
    v1::ParticleState hello;
    ASSERT_TRUE(other.send(v1::HEARTBEAT, hello, 0));
    ASSERT_EQ(receive().status, ReceiveStatus::message);  // the router now knows node-2
    dealer_.enable_shared_memory(true);
    std::vector<double> values(100000, 3.25);
    ASSERT_TRUE(dealer_.send(
        v1::GRID_FIELDS, hello, 0,
        {Array::copy_f64("pressure", values.data(), values.size(), 1, dealer_.shm_pool())}));
    auto r = receive();
    ASSERT_EQ(r.status, ReceiveStatus::message);
    ASSERT_TRUE(router_.forward(r.message, "node-2"));
    auto f = other.receive(5s);
    ASSERT_EQ(f.status, ReceiveStatus::message) << f.error;
    EXPECT_FALSE(f.message.envelope.arrays(0).has_shared());
    EXPECT_EQ(f.message.array("pressure", v1::FLOAT64, 1, 100000).as_f64()[12345], 3.25);
}

TEST_F(EndpointTest, MissingSegmentIsRefusedNamingIt) {
    auto f = frames(false);
    v1::Envelope env;
    ASSERT_TRUE(env.ParseFromString(f[0]));
    auto* sh = env.mutable_arrays(0)->mutable_shared();
    sh->set_segment("/granair-test-no-such-segment");
    sh->set_size(1 << 20);
    f[0] = env.SerializeAsString();
    f[2].clear();  // a shared array's frame is empty
    dealer_.send_raw(f);
    auto r = receive();
    ASSERT_EQ(r.status, ReceiveStatus::malformed);
    EXPECT_NE(r.error.find("cannot open shared memory '/granair-test-no-such-segment'"),
              std::string::npos)
        << r.error;
}

// A segment of this test, named for its size.
testing::ShmSegment own_segment(std::size_t bytes) {
    return testing::ShmSegment(
        "/granair-test-" + std::to_string(::getpid()) + "-" + std::to_string(bytes), bytes);
}

// A descriptor that claims more bytes than its segment has would be mapped past the segment's
// end, where reading raises SIGBUS: refused against the segment's real size before mapping.
TEST_F(EndpointTest, SharedArrayLargerThanItsSegmentIsRefusedBeforeItIsRead) {
    const auto seg = own_segment(4096);
    dealer_.send_raw(shared_frames(seg.name(), 1 << 20, 0, (1 << 20) / 8));
    auto r = receive();
    ASSERT_EQ(r.status, ReceiveStatus::malformed);
    EXPECT_NE(r.error.find("has 4096 bytes, the message says 1048576"), std::string::npos)
        << r.error;
}

// offset + bytes wraps around 2^64 to a small number: the bounds check must not be fooled.
TEST_F(EndpointTest, SharedArrayAtAnOffsetNearTwoToThe64IsRefused) {
    const auto seg = own_segment(1 << 20);
    dealer_.send_raw(shared_frames(seg.name(), 1 << 20, ~std::uint64_t{0} - 15, 6));
    auto r = receive();
    ASSERT_EQ(r.status, ReceiveStatus::malformed);
    EXPECT_NE(r.error.find("does not fit"), std::string::npos) << r.error;
}

// A peer not allowed shared memory (not an admitted node) maps nothing, even a segment that
// exists and fits; an allowed one only its own segments.
TEST_F(EndpointTest, SharedArrayOfAPeerNotAllowedItIsRefusedBeforeMapping) {
    const auto seg = own_segment(1 << 20);
    auto stranger = Endpoint::connect_dealer(ctx_, router_.endpoint(), "node-2", "dem");
    stranger.send_raw(shared_frames(seg.name(), 1 << 20, 0, 6));
    auto r = receive();
    ASSERT_EQ(r.status, ReceiveStatus::malformed);
    EXPECT_EQ(r.peer, "node-2");
    EXPECT_NE(r.error.find("which is not one this peer may share (it may share none)"),
              std::string::npos)
        << r.error;
    router_.allow_shared_memory("node-1", "/granair-1-");
    dealer_.send_raw(shared_frames(seg.name(), 1 << 20, 0, 6));
    r = receive();
    ASSERT_EQ(r.status, ReceiveStatus::malformed);
    EXPECT_NE(r.error.find("its own are /granair-1-*"), std::string::npos) << r.error;
}

TEST_F(EndpointTest, RandomlyDamagedMessagesAreRefusedNeverMisread) {
    // 3000 mutations of a valid message (bit flips, truncations, extensions, dropped or extra
    // frames): the receiver must either refuse the message or, when the damage happens to keep
    // it valid (a flipped bit in an unchecked array with array checksums off), deliver arrays
    // of exactly the declared sizes. Run under ASan+UBSan in CI, this is also a memory-safety
    // check of the decoder.
    std::mt19937_64 rng(12345);
    int refused = 0, delivered = 0;
    for (int trial = 0; trial < 3000; ++trial) {
        auto f = frames(trial % 2 == 0, static_cast<std::uint64_t>(delivered + 1));
        const int kind = static_cast<int>(rng() % 5);
        auto& frame = f[rng() % f.size()];
        if (kind == 0 && !frame.empty()) {
            frame[rng() % frame.size()] ^= static_cast<char>(1 << (rng() % 8));
        } else if (kind == 1 && !frame.empty()) {
            frame.resize(rng() % frame.size());
        } else if (kind == 2) {
            frame += std::string(1 + rng() % 16, static_cast<char>(rng()));
        } else if (kind == 3) {
            f.pop_back();
        } else {
            f.push_back(std::string(8, '\0'));
        }
        dealer_.send_raw(f);
        auto r = router_.receive(5s);
        ASSERT_NE(r.status, ReceiveStatus::timeout);
        if (r.status == ReceiveStatus::malformed) {
            ++refused;
            // The sender is one connection: a refused message does not advance its sequence.
            continue;
        }
        ++delivered;
        for (const auto& a : r.message.arrays)
            ASSERT_EQ(a.bytes(),
                      a.count() * a.components() * Array::element_size(a.descriptor().dtype()));
    }
    EXPECT_GT(refused, 2500) << delivered << " delivered";  // nearly every mutation is caught
}

TEST(ShmPool, SegmentsOfAProcessThatDiedAreRemoved) {
    auto count_of = [](pid_t pid) {
        int n = 0;
        const std::string prefix = "granair-" + std::to_string(pid) + "-";
        for (const auto& e : std::filesystem::directory_iterator("/dev/shm"))
            n += e.path().filename().string().rfind(prefix, 0) == 0;
        return n;
    };
    const auto child = testing::run_in_child(
        []() -> int {
            auto pool = ShmPool::create();
            auto a = pool->allocate(1 << 20), b = pool->allocate(1 << 20);
            std::_Exit(0);  // dies without unlinking, as a killed node would
        },
        30s);
    ASSERT_EQ(child.code, 0);
    EXPECT_EQ(count_of(child.pid), 2);
    remove_segments_of(child.pid);
    EXPECT_EQ(count_of(child.pid), 0);
}

}  // namespace
}  // namespace granair::messaging
