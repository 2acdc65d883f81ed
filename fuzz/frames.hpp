#pragma once
// The envelope fuzzer's input format, shared by the harness and the seed writer:
//   byte 0          flags (kToNode, kFixChecksum)
//   then frames     each a 2-byte little-endian length and that many bytes; a length past the
//                   end of the input takes what is left
// kToNode: the frames go coordinator -> node (the node's DEALER receives them), otherwise
// node -> coordinator (the ROUTER receives them). kFixChecksum: the harness puts the right
// checksum into a parsing envelope first, so that mutations reach the checks after it.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace granair::fuzz {

inline constexpr std::uint8_t kToNode = 1;
inline constexpr std::uint8_t kFixChecksum = 2;

inline std::vector<std::string> decode_frames(const std::uint8_t* data, std::size_t size) {
    std::vector<std::string> frames;
    std::size_t at = 0;
    while (at + 2 <= size) {
        std::size_t n = data[at] | (std::size_t{data[at + 1]} << 8);
        at += 2;
        if (n > size - at) n = size - at;
        frames.emplace_back(reinterpret_cast<const char*>(data + at), n);
        at += n;
    }
    return frames;
}

inline std::string encode_frames(std::uint8_t flags, const std::vector<std::string>& frames) {
    std::string out(1, static_cast<char>(flags));
    for (const auto& f : frames) {
        const std::size_t n = f.size() < 0xffff ? f.size() : 0xffff;
        out.push_back(static_cast<char>(n & 0xff));
        out.push_back(static_cast<char>(n >> 8));
        out.append(f, 0, n);
    }
    return out;
}

}  // namespace granair::fuzz
