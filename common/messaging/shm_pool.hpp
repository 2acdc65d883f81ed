#pragma once
// Shared-memory segments for bulk arrays between processes on one host.
//
// A sender with shared memory enabled (Welcome.shared_memory) copies a large array into a
// segment of its ShmPool instead of a frame; the envelope's ArrayDescriptor names the segment
// and offset and the frame stays empty. The receiver maps the segment once (ShmMaps) and reads
// the values in place; when it drops the last reference to the array it sends SHM_RELEASE, and
// the sender reuses the segment. Segments are POSIX shared memory ("/granair-<pid>-<n>"),
// created and unlinked by the sender; pages are faulted in once and then reused, which matters
// because first-touch page faults cost far more than a memcpy of the same bytes
// (bench/exchange.md).
//
// Thread-safety: all members may be called from any thread (an array's owner may die on
// ZeroMQ's I/O thread).
#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace granair::messaging {

class ShmPool : public std::enable_shared_from_this<ShmPool> {
  public:
    // Arrays smaller than this travel as frames (a segment per small array is not worth it).
    static constexpr std::size_t kMinBytes = 256 * 1024;

    static std::shared_ptr<ShmPool> create();
    ~ShmPool();  // unmaps and unlinks every segment

    // A buffer of `bytes` in a free segment (created if none fits). The returned owner keeps
    // the segment busy; once the array is sent, it stays busy until release(name).
    struct Slot {
        std::shared_ptr<ShmPool> pool;
        std::string name;
        std::size_t size = 0;  // segment size
        void* data = nullptr;
        bool sent = false;  // set by Endpoint::send; then only release() frees it
        ~Slot();
    };
    std::shared_ptr<Slot> allocate(std::size_t bytes);

    // The receiver is done with segment `name`.
    void release(const std::string& name);

    std::size_t segment_count() const;
    std::size_t busy_count() const;

  private:
    ShmPool() = default;
    void free_segment(const std::string& name);
    struct Segment {
        std::string name;
        void* base = nullptr;
        std::size_t size = 0;
        bool busy = false;
    };
    mutable std::mutex mutex_;
    std::map<std::string, Segment> segments_;
    std::uint64_t next_ = 0;
};

// The receiver's mappings of other processes' segments, each mapped once, read-only.
class ShmMaps {
  public:
    ~ShmMaps();
    // The address of segment `name`, which must hold at least `size` bytes; throws core::Error
    // naming it if it cannot be opened or mapped or is smaller. The whole segment is mapped,
    // and a mapping is never unmapped while the receiver lives (arrays may point into it).
    const void* map(const std::string& name, std::size_t size);

  private:
    std::mutex mutex_;
    std::map<std::string, std::pair<void*, std::size_t>> maps_;
    std::vector<std::pair<void*, std::size_t>> retired_;  // replaced by a larger mapping
};

// Segments a receiver is done with, per peer, waiting to be announced with SHM_RELEASE.
class ReleaseQueue {
  public:
    void push(const std::string& peer, const std::string& segment);
    std::map<std::string, std::vector<std::string>> take();

  private:
    std::mutex mutex_;
    std::map<std::string, std::vector<std::string>> pending_;
};

// Removes the segments a process left behind (it died before unlinking them).
void remove_segments_of(long pid);

}  // namespace granair::messaging
