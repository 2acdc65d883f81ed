#pragma once
// A bulk array travelling as its own frame (envelope.proto): a name, a dtype, count x
// components values, little-endian. An Array shares its bytes: sending one hands the buffer to
// ZeroMQ without copying, and a received one is read where ZeroMQ put it.
#include <bit>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "common/messaging/shm_pool.hpp"
#include "granair/v1/envelope.pb.h"

namespace granair::messaging {

static_assert(std::endian::native == std::endian::little,
              "granair's wire arrays are little-endian; a big-endian host needs byte swapping "
              "in Array (not implemented)");

class Array {
  public:
    Array() = default;
    // Takes the vector (no copy). size must be a multiple of components.
    static Array f64(std::string name, std::vector<double>&& values, std::uint32_t components);
    static Array u64(std::string name, std::vector<std::uint64_t>&& values);
    // Copies count x components values from `src` into a new frame buffer (one memcpy; the
    // buffer is not zeroed first).
    // With a pool, a large array (ShmPool::kMinBytes or more) goes into a shared-memory
    // segment of it, so a sender with shared memory enabled sends it without a frame.
    static Array copy_f64(std::string name, const double* src, std::size_t count,
                          std::uint32_t components, ShmPool* pool = nullptr);
    static Array copy_u64(std::string name, const std::uint64_t* src, std::size_t count,
                          ShmPool* pool = nullptr);
    // Shares bytes kept alive by `owner`; used by the receiver (owner = the ZeroMQ message).
    static Array view(v1::ArrayDescriptor descriptor, std::shared_ptr<const void> owner,
                      const void* data, std::size_t bytes);

    const v1::ArrayDescriptor& descriptor() const { return descriptor_; }
    const std::string& name() const { return descriptor_.name(); }
    std::uint64_t count() const { return descriptor_.count(); }
    std::uint32_t components() const { return descriptor_.components(); }
    std::size_t bytes() const { return bytes_; }
    const void* data() const { return data_; }
    const std::shared_ptr<const void>& owner() const { return owner_; }

    // Typed views; throw core::Error if the dtype differs.
    std::span<const double> as_f64() const;
    std::span<const std::uint64_t> as_u64() const;

    static std::size_t element_size(v1::DType dtype);
    // count x components x element_size(dtype) of a descriptor: the bytes its values take;
    // nullopt when the product overflows (a declared count no frame or segment can hold).
    static std::optional<std::size_t> wire_bytes(const v1::ArrayDescriptor& descriptor);

    // XXH3-64 (seed 0) of the frame's bytes; computed once and remembered.
    std::uint64_t digest() const;

    // The shared-memory slot holding the values, if they were copied into a pool.
    const std::shared_ptr<ShmPool::Slot>& shm_slot() const { return slot_; }

  private:
    v1::ArrayDescriptor descriptor_;
    std::shared_ptr<const void> owner_;
    const void* data_ = nullptr;
    std::size_t bytes_ = 0;
    std::shared_ptr<ShmPool::Slot> slot_;
    mutable std::uint64_t digest_ = 0;
    mutable bool has_digest_ = false;
};

}  // namespace granair::messaging
