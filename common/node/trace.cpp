#include "common/node/trace.hpp"

#include <time.h>

#include <cerrno>
#include <cstring>

#include "granair/v1/exchange.pb.h"
#include "granair/v1/session.pb.h"

namespace granair::node {
namespace {
double monotonic_s() {
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}
}  // namespace

Trace::Trace(const std::string& path, std::string node) : node_(std::move(node)) {
    file_ = std::fopen(path.c_str(), "w");
    core::check(file_ != nullptr, "cannot write the trace file '", path,
                "': ", std::strerror(errno));
}

Trace::~Trace() {
    if (file_) std::fclose(file_);
}

void Trace::header(long pid) {
    if (!file_) return;
    std::lock_guard lock(mutex_);
    std::fprintf(file_, "{\"t\":%.9f,\"node\":\"%s\",\"dir\":\"start\",\"pid\":%ld}\n",
                 monotonic_s(), node_.c_str(), pid);
    std::fflush(file_);
}

void Trace::record(const char* dir, const messaging::Message& m) {
    record(dir, m.type(), m.tick(), m.envelope.sequence(), m.payload, m.arrays);
}

void Trace::record(const char* dir, v1::MessageType type, std::int64_t tick, std::uint64_t seq,
                   const std::string& payload, const std::vector<messaging::Array>& arrays) {
    if (!file_) return;
    std::string extra;
    if (type == v1::ADVANCE) {
        v1::Advance a;
        a.ParseFromString(payload);
        extra = core::detail::concat(",\"target_tick\":", a.target_tick(),
                                     ",\"substeps\":", a.substeps());
    } else if (type == v1::ADVANCED) {
        v1::Advanced a;
        a.ParseFromString(payload);
        extra = core::detail::concat(",\"tick_reached\":", a.tick_reached());
    } else if (type == v1::GRID_FIELDS) {
        v1::GridFields g;
        g.ParseFromString(payload);
        extra = core::detail::concat(",\"data_tick\":", g.tick());
    } else if (type == v1::PARTICLE_STATE) {
        v1::ParticleState p;
        p.ParseFromString(payload);
        extra = core::detail::concat(",\"data_tick\":", p.tick());
    } else if (type == v1::PARTICLE_FLUID_FORCES) {
        v1::ParticleFluidForces f;
        f.ParseFromString(payload);
        extra = core::detail::concat(",\"data_tick\":", f.tick());
    }
    if (!arrays.empty()) {
        extra += ",\"arrays\":[";
        for (std::size_t i = 0; i < arrays.size(); ++i)
            extra += (i ? ",\"" : "\"") + arrays[i].name() + "\"";
        extra += "]";
    }
    std::lock_guard lock(mutex_);
    std::fprintf(file_,
                 "{\"t\":%.9f,\"node\":\"%s\",\"dir\":\"%s\",\"type\":\"%s\",\"tick\":%lld,"
                 "\"seq\":%llu%s}\n",
                 monotonic_s(), node_.c_str(), dir, messaging::type_name(type).c_str(),
                 static_cast<long long>(tick), static_cast<unsigned long long>(seq), extra.c_str());
    std::fflush(file_);
}

}  // namespace granair::node
