// Declared sizes the decoder must not trust (found by fuzz/envelope_fuzzer): an element count
// whose byte size overflows, a shared-array offset past the segment, a segment smaller than
// the message says, and one segment referenced with two sizes. Each is sent over a real ipc
// socket pair as raw frames, with a valid checksum, so that only the size checks can refuse it.
#include <gtest/gtest.h>

#include <cstring>
#include <limits>

#include "common/messaging/endpoint.hpp"
#include "granair/v1/exchange.pb.h"
#include "tests/support/test_support.hpp"

namespace granair::messaging {
namespace {

using namespace std::chrono_literals;

class DecoderLimitsTest : public ::testing::Test {
  protected:
    DecoderLimitsTest()
        : router_(Endpoint::bind_router(ctx_, "ipc://" + (dir_ / "d.sock"), "coordinator")),
          dealer_(Endpoint::connect_dealer(ctx_, router_.endpoint(), "node-1", "dem")) {
        // An admitted peer, allowed shared memory (as the coordinator allows a node it
        // admitted), so that the size checks are what refuses these messages.
        router_.allow_shared_memory("node-1", "/granair-");
    }

    // A PARTICLE_STATE of `count` particles with these descriptors and array frames, its
    // checksum over the payload only (as a same-host run sends it), sent as raw frames.
    Received send(std::uint64_t count, const std::vector<v1::ArrayDescriptor>& descriptors,
                  const std::vector<std::string>& array_frames) {
        v1::ParticleState ps;
        ps.set_count(count);
        const std::string body = ps.SerializeAsString();
        v1::Envelope env;
        env.set_protocol_major(kProtocolMajor);
        env.set_type(v1::PARTICLE_STATE);
        env.set_sender("dem");
        env.set_sequence(1);
        env.set_payload_length(body.size());
        env.set_arrays_checksummed(false);
        env.set_payload_checksum(checksum(body, {}, false));
        for (const auto& d : descriptors)
            *env.add_arrays() = d;
        std::vector<std::string> frames = {env.SerializeAsString(), body};
        frames.insert(frames.end(), array_frames.begin(), array_frames.end());
        dealer_.send_raw(frames);
        auto r = router_.receive(5s);
        EXPECT_NE(r.status, ReceiveStatus::timeout);
        return r;
    }

    static v1::ArrayDescriptor descriptor(const std::string& name, std::uint64_t count,
                                          std::uint32_t components) {
        v1::ArrayDescriptor d;
        d.set_name(name);
        d.set_dtype(v1::FLOAT64);
        d.set_count(count);
        d.set_components(components);
        return d;
    }
    static v1::ArrayDescriptor shared(v1::ArrayDescriptor d, const std::string& segment,
                                      std::uint64_t size, std::uint64_t offset) {
        d.mutable_shared()->set_segment(segment);
        d.mutable_shared()->set_size(size);
        d.mutable_shared()->set_offset(offset);
        return d;
    }

    testing::TempDir dir_;
    Context ctx_;
    Endpoint router_;
    Endpoint dealer_;
    std::shared_ptr<ShmPool> pool_ = ShmPool::create();
};

// 2^61 elements x 8 bytes = 2^64, which wraps to 0 in 64-bit arithmetic: an empty frame would
// match and the receiver would read 2^61 values from it. The product is checked for overflow.
TEST_F(DecoderLimitsTest, ElementCountWhoseByteSizeOverflowsIsRefused) {
    const std::uint64_t count = std::uint64_t{1} << 61;
    auto r = send(count, {descriptor("radius", count, 1)}, {""});
    ASSERT_EQ(r.status, ReceiveStatus::malformed);
    EXPECT_NE(r.error.find("array 'radius' declares"), std::string::npos) << r.error;
    EXPECT_NE(r.error.find("more bytes than can be addressed"), std::string::npos) << r.error;
}

// The same wrap through components: 2^62 elements x 2 components x 8 bytes.
TEST_F(DecoderLimitsTest, ComponentsWhoseByteSizeOverflowsIsRefused) {
    const std::uint64_t count = std::uint64_t{1} << 62;
    auto r = send(count, {descriptor("position", count, 2)}, {""});
    ASSERT_EQ(r.status, ReceiveStatus::malformed);
    EXPECT_NE(r.error.find("array 'position' declares"), std::string::npos) << r.error;
    EXPECT_NE(r.error.find("more bytes than can be addressed"), std::string::npos) << r.error;
}

// offset + bytes wraps past 2^64 and would land inside the segment's size.
TEST_F(DecoderLimitsTest, SharedOffsetPastTheSegmentIsRefused) {
    auto slot = pool_->allocate(ShmPool::kMinBytes);
    const std::uint64_t offset = std::numeric_limits<std::uint64_t>::max() - 7;
    auto r = send(2, {shared(descriptor("radius", 2, 1), slot->name, slot->size, offset)}, {""});
    ASSERT_EQ(r.status, ReceiveStatus::malformed);
    EXPECT_NE(r.error.find("shared array 'radius'"), std::string::npos) << r.error;
    EXPECT_NE(r.error.find("does not fit"), std::string::npos) << r.error;
}

// A segment smaller than the size its reference declares: the pages past its end would fault
// (SIGBUS) when read.
TEST_F(DecoderLimitsTest, SegmentSmallerThanDeclaredIsRefused) {
    auto slot = pool_->allocate(ShmPool::kMinBytes);
    const std::uint64_t declared = 64 * slot->size;
    const std::uint64_t count = 1000;
    auto r = send(
        count, {shared(descriptor("radius", count, 1), slot->name, declared, declared / 2)}, {""});
    ASSERT_EQ(r.status, ReceiveStatus::malformed);
    EXPECT_NE(r.error.find("shared memory '" + slot->name + "' has " + std::to_string(slot->size) +
                           " bytes, the message says " + std::to_string(declared)),
              std::string::npos)
        << r.error;
}

// Two arrays in one segment, the second referenced with a smaller size: the first array's
// mapping must stay valid (it was unmapped and mapped again at the second size), so both read
// back what the sender wrote.
TEST_F(DecoderLimitsTest, OneSegmentReferencedWithTwoSizesKeepsBothArraysReadable) {
    auto slot = pool_->allocate(ShmPool::kMinBytes);
    const std::size_t n = slot->size / sizeof(double);
    auto* values = static_cast<double*>(slot->data);
    for (std::size_t i = 0; i < n; ++i)
        values[i] = static_cast<double>(i) + 0.25;
    const std::uint64_t half = n / 2;
    auto r = send(half,
                  {shared(descriptor("radius", half, 1), slot->name, slot->size, 0),
                   shared(descriptor("position", half / 3, 3), slot->name, slot->size / 2, 0)},
                  {"", ""});
    ASSERT_EQ(r.status, ReceiveStatus::message) << r.error;
    const auto radius = r.message.array("radius", v1::FLOAT64, 1, static_cast<std::int64_t>(half));
    const auto position = r.message.array("position", v1::FLOAT64, 3);
    for (std::size_t i = 0; i < half; ++i)
        ASSERT_EQ(radius.as_f64()[i], static_cast<double>(i) + 0.25) << i;
    for (std::size_t i = 0; i < position.as_f64().size(); ++i)
        ASSERT_EQ(position.as_f64()[i], static_cast<double>(i) + 0.25) << i;
}

}  // namespace
}  // namespace granair::messaging
