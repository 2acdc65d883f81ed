// libFuzzer harness: scene text -> load_scene_text, the pipeline of `coordinator --check`
// (parse, --set overrides, validation, the builder and the schedule).
//
// Input: YAML text. Each line "#set KEY=VALUE" (a comment to YAML) is also passed as the
// override "KEY=VALUE", in order, as --set would. A core::InputError is the loader's answer to
// bad input (coordinator/main.cpp turns it into exit code 2); any other exception escaping is
// a crash, as it would abort the coordinator.
//
// Included files (`dem: {file: NAME}`) come from the input too, never from the disk: a line
// "#file NAME" starts the text of the file NAME (up to the next such line); the scene is the
// text before the first. The reader serves only those names.
//
// Not read: files named by the input. Inputs that mention positions_file (or hold a backslash,
// with which a quoted YAML key could spell it) are skipped, so the loader never opens a
// path the fuzzer chose (/dev/zero, a FIFO).
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "common/config/scene_loader.hpp"
#include "common/core/check.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string text(reinterpret_cast<const char*>(data), size);
    if (text.find("positions_file") != std::string::npos || text.find('\\') != std::string::npos)
        return 0;
    std::vector<std::string> overrides;
    constexpr std::string_view kSet = "#set ";
    constexpr std::string_view kFile = "#file ";
    std::string scene;
    std::map<std::string, std::string> files;
    std::string* into = &scene;
    for (std::size_t at = 0; at < text.size();) {
        std::size_t end = text.find('\n', at);
        if (end == std::string::npos) end = text.size();
        const std::string_view line(text.data() + at, end - at);
        if (line.substr(0, kSet.size()) == kSet) overrides.emplace_back(line.substr(kSet.size()));
        if (line.substr(0, kFile.size()) == kFile)
            into = &files[std::string(line.substr(kFile.size()))];
        else
            into->append(text, at, end + 1 - at);
        at = end + 1;
    }
    const granair::config::FileReader reader =
        [&files](const std::string& path, std::string& why) -> std::optional<std::string> {
        const auto it = files.find(path);
        if (it != files.end()) return it->second;
        why = "not in the input";
        return std::nullopt;
    };
    try {
        (void)granair::config::load_scene_text(scene, "fuzz.yaml", overrides, &reader);
    } catch (const granair::core::InputError&) {
        // bad input, named: what the loader must do
    }
    return 0;
}
