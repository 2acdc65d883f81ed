// build_id.hpp: a program's build identity, the XXH3-64 of its executable.
#include "common/messaging/build_id.hpp"

#include <xxhash.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <vector>

namespace granair::messaging {
namespace {

std::string on_path(const std::string& name) {
    if (name.find('/') != std::string::npos) return name;
    const char* path = std::getenv("PATH");
    std::string dirs = path ? path : "";
    std::size_t from = 0;
    while (from <= dirs.size()) {
        const std::size_t end = std::min(dirs.find(':', from), dirs.size());
        const std::filesystem::path candidate =
            std::filesystem::path(dirs.substr(from, end - from)) / name;
        std::error_code ec;
        if (std::filesystem::is_regular_file(candidate, ec)) return candidate.string();
        from = end + 1;
    }
    return name;
}

}  // namespace

std::string build_id_of(const std::string& path) {
    std::ifstream file(on_path(path), std::ios::binary);
    if (!file) return "";
    XXH3_state_t* state = XXH3_createState();
    XXH3_64bits_reset(state);
    std::vector<char> buffer(1 << 20);
    while (file) {
        file.read(buffer.data(), static_cast<std::streamsize>(buffer.size()));
        XXH3_64bits_update(state, buffer.data(), static_cast<std::size_t>(file.gcount()));
    }
    const XXH64_hash_t digest = XXH3_64bits_digest(state);
    XXH3_freeState(state);
    char hex[17];
    std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(digest));
    return hex;
}

std::string xxh3_hex(std::string_view bytes) {
    char hex[17];
    std::snprintf(hex, sizeof hex, "%016llx",
                  static_cast<unsigned long long>(XXH3_64bits(bytes.data(), bytes.size())));
    return hex;
}

const std::string& own_build_id() {
    static const std::string id = build_id_of("/proc/self/exe");
    return id;
}

}  // namespace granair::messaging
