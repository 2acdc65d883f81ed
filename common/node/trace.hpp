#pragma once
// A protocol trace: one JSON object per line for every message a node sends or receives on
// its command connection (heartbeats excluded), e.g.
//   {"t":1234.5678,"node":"dem","dir":"recv","type":"ADVANCE","tick":0,"seq":4,
//    "target_tick":10,"substeps":10}
// "t" is CLOCK_MONOTONIC seconds, comparable across processes on one host. Data messages add
// "data_tick" (the tick their payload describes) and "arrays". Enabled by --trace FILE.
#include <cstdio>
#include <mutex>
#include <string>

#include "common/messaging/message.hpp"

namespace granair::node {

class Trace {
  public:
    Trace() = default;
    explicit Trace(const std::string& path, std::string node);  // throws naming the path
    ~Trace();
    Trace(const Trace&) = delete;
    Trace& operator=(const Trace&) = delete;
    bool enabled() const { return file_ != nullptr; }
    void header(long pid);
    // dir: "send" or "recv"
    void record(const char* dir, const messaging::Message& message);
    void record(const char* dir, v1::MessageType type, std::int64_t tick, std::uint64_t seq,
                const std::string& payload, const std::vector<messaging::Array>& arrays);

  private:
    std::FILE* file_ = nullptr;
    std::string node_;
    std::mutex mutex_;
};

}  // namespace granair::node
