#pragma once
// A program's build identity for checkpoints: the XXH3-64 of its executable file, in hex. Two
// builds that differ in any byte differ (a checkpoint is resumed bit for bit only by the build
// that wrote it); rebuilding the same sources to the same bytes keeps the identity.
#include <string>
#include <string_view>

namespace granair::messaging {

// The identity of the executable at `path` (a program name without '/' is looked up on PATH);
// "" when it cannot be read.
std::string build_id_of(const std::string& path);
// This process's own (/proc/self/exe), computed once.
const std::string& own_build_id();
// XXH3-64 of `bytes` in hex (16 digits): the checksums of a checkpoint's files.
std::string xxh3_hex(std::string_view bytes);

}  // namespace granair::messaging
