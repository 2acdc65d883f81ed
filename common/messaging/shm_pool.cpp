#include "common/messaging/shm_pool.hpp"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <utility>

#include "common/core/check.hpp"

namespace granair::messaging {

std::shared_ptr<ShmPool> ShmPool::create() {
    return std::shared_ptr<ShmPool>(new ShmPool());
}

ShmPool::~ShmPool() {
    for (auto& [name, s] : segments_) {
        ::munmap(s.base, s.size);
        ::shm_unlink(name.c_str());
    }
}

ShmPool::Slot::~Slot() {
    if (pool && !sent) pool->free_segment(name);
}

std::shared_ptr<ShmPool::Slot> ShmPool::allocate(std::size_t bytes) {
    std::lock_guard lock(mutex_);
    Segment* best = nullptr;
    for (auto& [name, s] : segments_)
        if (!s.busy && s.size >= bytes && (!best || s.size < best->size)) best = &s;
    if (!best) {
        // Round up to 1 MiB so that arrays of slowly varying size reuse segments.
        const std::size_t size = (bytes + (1u << 20) - 1) & ~((std::size_t{1} << 20) - 1);
        const std::string name =
            "/granair-" + std::to_string(::getpid()) + "-" + std::to_string(next_++);
        const int fd = ::shm_open(name.c_str(), O_RDWR | O_CREAT | O_EXCL, 0600);
        core::check(fd >= 0, "cannot create shared memory '", name, "': ", std::strerror(errno));
        if (::ftruncate(fd, static_cast<off_t>(size)) != 0) {
            const int err = errno;
            ::close(fd);
            ::shm_unlink(name.c_str());
            throw core::Error("cannot size shared memory '" + name + "' to " +
                              std::to_string(size) + " bytes: " + std::strerror(err));
        }
        void* base = ::mmap(nullptr, size, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
        ::close(fd);
        if (base == MAP_FAILED) {
            ::shm_unlink(name.c_str());
            throw core::Error("cannot map shared memory '" + name + "': " + std::strerror(errno));
        }
        best = &(segments_[name] = Segment{name, base, size, false});
    }
    best->busy = true;
    auto slot = std::make_shared<Slot>();
    slot->pool = shared_from_this();
    slot->name = best->name;
    slot->size = best->size;
    slot->data = best->base;
    return slot;
}

void ShmPool::free_segment(const std::string& name) {
    std::lock_guard lock(mutex_);
    if (auto it = segments_.find(name); it != segments_.end()) it->second.busy = false;
}

void ShmPool::release(const std::string& name) {
    free_segment(name);
}

std::size_t ShmPool::segment_count() const {
    std::lock_guard lock(mutex_);
    return segments_.size();
}

std::size_t ShmPool::busy_count() const {
    std::lock_guard lock(mutex_);
    std::size_t n = 0;
    for (const auto& [name, s] : segments_)
        n += s.busy;
    return n;
}

ShmMaps::~ShmMaps() {
    for (auto& [name, m] : maps_)
        ::munmap(m.first, m.second);
    for (auto& m : retired_)
        ::munmap(m.first, m.second);
}

const void* ShmMaps::map(const std::string& name, std::size_t size) {
    std::lock_guard lock(mutex_);
    if (auto it = maps_.find(name); it != maps_.end() && size <= it->second.second)
        return it->second.first;
    const int fd = ::shm_open(name.c_str(), O_RDONLY, 0);
    core::check(fd >= 0, "cannot open shared memory '", name, "': ", std::strerror(errno));
    // The segment's own size, not the message's: pages past its end would fault (SIGBUS).
    struct stat st {};
    const bool sized = ::fstat(fd, &st) == 0;
    const auto actual = sized ? static_cast<std::size_t>(st.st_size) : 0;
    if (!sized || actual < size || actual == 0) {
        ::close(fd);
        core::check(false, "shared memory '", name, "' has ", actual, " bytes, the message says ",
                    size);
    }
    void* base = ::mmap(nullptr, actual, PROT_READ, MAP_SHARED, fd, 0);
    ::close(fd);
    core::check(base != MAP_FAILED, "cannot map shared memory '", name, "' (", actual,
                " bytes): ", std::strerror(errno));
    // A mapping arrays already received may still read stays until the end (the owner grew the
    // segment since).
    if (auto it = maps_.find(name); it != maps_.end()) retired_.push_back(it->second);
    maps_[name] = {base, actual};
    return base;
}

void ReleaseQueue::push(const std::string& peer, const std::string& segment) {
    std::lock_guard lock(mutex_);
    pending_[peer].push_back(segment);
}

std::map<std::string, std::vector<std::string>> ReleaseQueue::take() {
    std::lock_guard lock(mutex_);
    return std::exchange(pending_, {});
}

void remove_segments_of(long pid) {
    const std::string prefix = "granair-" + std::to_string(pid) + "-";
    std::error_code ec;
    for (const auto& e : std::filesystem::directory_iterator("/dev/shm", ec)) {
        const std::string n = e.path().filename().string();
        if (n.rfind(prefix, 0) == 0) ::shm_unlink(("/" + n).c_str());
    }
}

}  // namespace granair::messaging
