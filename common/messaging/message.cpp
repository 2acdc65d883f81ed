#include "common/messaging/message.hpp"

#include <xxhash.h>

#include <google/protobuf/message_lite.h>
#include <google/protobuf/stubs/logging.h>

#include "common/core/log.hpp"

namespace granair::messaging {

std::string type_name(v1::MessageType type) {
    const std::string& n = v1::MessageType_Name(type);
    return n.empty() ? "type " + std::to_string(static_cast<int>(type)) : n;
}

void bound_protobuf_log() {
    google::protobuf::SetLogHandler([](google::protobuf::LogLevel level, const char* file, int line,
                                       const std::string& message) {
        static core::BoundedCount lines(kLibraryLogLines, 1000);
        const auto n = lines.count();
        if (level == google::protobuf::LOGLEVEL_FATAL || (n != 0 && n <= lines.first()))
            core::log_warn("protobuf (", file, ":", line, "): ", message);
        else if (n != 0)
            core::log_warn("protobuf: ", n, " lines so far, the last: ", message);
    });
}

void Message::parse_into(google::protobuf::MessageLite& out) const {
    if (!out.ParseFromString(payload)) {
        throw ProtocolError(core::detail::concat("node '", sender(), "' sent a ", type_name(type()),
                                                 " whose payload (", payload.size(),
                                                 " bytes) does not parse"));
    }
}

const Array* Message::find(const std::string& name) const {
    for (const auto& a : arrays)
        if (a.name() == name) return &a;
    return nullptr;
}

const Array& Message::array(const std::string& name, v1::DType dtype, std::uint32_t components,
                            std::int64_t expected_count) const {
    const Array* a = find(name);
    auto fail = [&](const std::string& what) {
        throw ProtocolError(core::detail::concat("node '", sender(), "' sent a ", type_name(type()),
                                                 " at tick ", tick(), " ", what));
    };
    if (!a) fail("without the array '" + name + "'");
    if (a->descriptor().dtype() != dtype)
        fail("whose array '" + name + "' has dtype " + v1::DType_Name(a->descriptor().dtype()) +
             ", expected " + v1::DType_Name(dtype));
    if (a->components() != components)
        fail(core::detail::concat("whose array '", name, "' has ", a->components(),
                                  " components, expected ", components));
    if (expected_count >= 0 && a->count() != static_cast<std::uint64_t>(expected_count))
        fail(core::detail::concat("whose array '", name, "' has ", a->count(),
                                  " elements, expected ", expected_count));
    return *a;
}

std::uint64_t checksum(const std::string& payload, const std::vector<Array>& arrays,
                       bool with_arrays) {
    std::string buf = payload;
    if (with_arrays) {
        for (const auto& a : arrays) {
            const std::uint64_t d = a.digest();  // little-endian host (array.hpp)
            buf.append(reinterpret_cast<const char*>(&d), sizeof d);
        }
    }
    return XXH3_64bits(buf.data(), buf.size());
}

}  // namespace granair::messaging
