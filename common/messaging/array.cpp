#include "common/messaging/array.hpp"

#include <xxhash.h>

#include <cstring>

#include "common/core/check.hpp"

namespace granair::messaging {

std::size_t Array::element_size(v1::DType dtype) {
    switch (dtype) {
        case v1::FLOAT64:
        case v1::UINT64:
            return 8;
        case v1::FLOAT32:
            return 4;
        default:
            return 0;
    }
}

std::optional<std::size_t> Array::wire_bytes(const v1::ArrayDescriptor& descriptor) {
    std::size_t elements = 0, bytes = 0;
    if (__builtin_mul_overflow(descriptor.count(), std::size_t{descriptor.components()},
                               &elements) ||
        __builtin_mul_overflow(elements, element_size(descriptor.dtype()), &bytes))
        return std::nullopt;
    return bytes;
}

Array Array::f64(std::string name, std::vector<double>&& values, std::uint32_t components) {
    core::check(components > 0 && values.size() % components == 0, "array '", name,
                "': ", values.size(), " values are not a whole number of ", components,
                "-component elements");
    auto owned = std::make_shared<std::vector<double>>(std::move(values));
    Array a;
    a.descriptor_.set_name(std::move(name));
    a.descriptor_.set_dtype(v1::FLOAT64);
    a.descriptor_.set_components(components);
    a.descriptor_.set_count(owned->size() / components);
    a.data_ = owned->data();
    a.bytes_ = owned->size() * sizeof(double);
    a.owner_ = std::move(owned);
    return a;
}

Array Array::u64(std::string name, std::vector<std::uint64_t>&& values) {
    auto owned = std::make_shared<std::vector<std::uint64_t>>(std::move(values));
    Array a;
    a.descriptor_.set_name(std::move(name));
    a.descriptor_.set_dtype(v1::UINT64);
    a.descriptor_.set_components(1);
    a.descriptor_.set_count(owned->size());
    a.data_ = owned->data();
    a.bytes_ = owned->size() * sizeof(std::uint64_t);
    a.owner_ = std::move(owned);
    return a;
}

namespace {
// Copies `bytes` from src into a new buffer: a segment of `pool` for a large array, else
// uninitialised heap storage (the copy writes every byte, so no zeroing pass).
void copy_into(const void* src, std::size_t bytes, ShmPool* pool, const void*& data,
               std::shared_ptr<const void>& owner, std::shared_ptr<ShmPool::Slot>& slot) {
    if (pool && bytes >= ShmPool::kMinBytes) {
        slot = pool->allocate(bytes);
        std::memcpy(slot->data, src, bytes);
        data = slot->data;
        owner = slot;
        return;
    }
    std::shared_ptr<std::uint64_t[]> heap(new std::uint64_t[(bytes + 7) / 8]);
    std::memcpy(heap.get(), src, bytes);
    data = heap.get();
    owner = std::move(heap);
}
}  // namespace

Array Array::copy_f64(std::string name, const double* src, std::size_t count,
                      std::uint32_t components, ShmPool* pool) {
    core::check(components > 0, "array '", name, "' needs at least one component");
    Array a;
    a.descriptor_.set_name(std::move(name));
    a.descriptor_.set_dtype(v1::FLOAT64);
    a.descriptor_.set_components(components);
    a.descriptor_.set_count(count);
    a.bytes_ = count * components * sizeof(double);
    copy_into(src, a.bytes_, pool, a.data_, a.owner_, a.slot_);
    return a;
}

Array Array::copy_u64(std::string name, const std::uint64_t* src, std::size_t count,
                      ShmPool* pool) {
    Array a;
    a.descriptor_.set_name(std::move(name));
    a.descriptor_.set_dtype(v1::UINT64);
    a.descriptor_.set_components(1);
    a.descriptor_.set_count(count);
    a.bytes_ = count * sizeof(std::uint64_t);
    copy_into(src, a.bytes_, pool, a.data_, a.owner_, a.slot_);
    return a;
}

std::uint64_t Array::digest() const {
    if (!has_digest_) {
        digest_ = XXH3_64bits(data_, bytes_);
        has_digest_ = true;
    }
    return digest_;
}

Array Array::view(v1::ArrayDescriptor descriptor, std::shared_ptr<const void> owner,
                  const void* data, std::size_t bytes) {
    Array a;
    a.descriptor_ = std::move(descriptor);
    const std::size_t align = element_size(a.descriptor_.dtype());
    if (align != 0 && reinterpret_cast<std::uintptr_t>(data) % align != 0) {
        // ZeroMQ may place small frames at any offset of its receive buffer: copy those few
        // bytes into aligned storage rather than read misaligned values.
        auto copy = std::make_shared<std::vector<std::uint64_t>>((bytes + 7) / 8);
        std::memcpy(copy->data(), data, bytes);
        a.data_ = copy->data();
        a.owner_ = std::move(copy);
    } else {
        a.data_ = data;
        a.owner_ = std::move(owner);
    }
    a.bytes_ = bytes;
    return a;
}

std::span<const double> Array::as_f64() const {
    core::check(descriptor_.dtype() == v1::FLOAT64, "array '", name(), "' is not float64");
    return {static_cast<const double*>(data_), bytes_ / sizeof(double)};
}

std::span<const std::uint64_t> Array::as_u64() const {
    core::check(descriptor_.dtype() == v1::UINT64, "array '", name(), "' is not uint64");
    return {static_cast<const std::uint64_t*>(data_), bytes_ / sizeof(std::uint64_t)};
}

}  // namespace granair::messaging
