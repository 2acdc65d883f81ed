// node_files.hpp: a node's own files (dem.liggghts.*) and the node programs (nodes.*.program).
#include "common/config/node_files.hpp"

#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <string>

namespace granair::config {

namespace {

// `written` at key `key`, relative to the file that wrote the key (the scene file, or the
// section's own file: dem: {file: ...}).
std::filesystem::path beside_scene(const Document& document, const std::string& key,
                                   const std::string& written) {
    std::filesystem::path path(written);
    if (path.is_relative()) path = std::filesystem::path(document.directory_of(key)) / path;
    return path;
}

// The bytes of the file `written` (key `key`), at most `limit` of them.
std::string read_bounded(const Document& document, const std::string& key,
                         const std::string& written, std::size_t limit) {
    const Place place = document.place_of(key);
    const std::filesystem::path path = beside_scene(document, key, written);
    std::error_code ec;
    // Only a regular file: a directory reads as empty, a device or a pipe could be read for ever.
    if (!std::filesystem::exists(path, ec))
        fail(place, key, "the file '" + path.string() + "' does not exist");
    if (!std::filesystem::is_regular_file(path, ec))
        fail(place, key, "'" + path.string() + "' is not a regular file");
    const auto size = std::filesystem::file_size(path, ec);
    if (ec) fail(place, key, "cannot read '" + path.string() + "': " + ec.message());
    if (size > limit)
        fail(place, key,
             "'" + path.string() + "' is " + std::to_string(size) + " bytes, above the limit of " +
                 std::to_string(limit) + " bytes");
    std::ifstream file(path, std::ios::binary);
    std::string content(static_cast<std::size_t>(size), '\0');
    if (!file.read(content.data(), static_cast<std::streamsize>(size)))
        fail(place, key, "cannot read '" + path.string() + "'");
    return content;
}

}  // namespace

NodeFiles read_liggghts_files(const Document& document, const Values& values) {
    NodeFiles out;
    const std::string input_key = "dem.liggghts.input", files_key = "dem.liggghts.files";
    const std::string& input = values.text(input_key);
    const Strings& files = values.strings(files_key);
    if (input.empty()) {
        if (!files.empty())
            fail(document.place_of(files_key), files_key,
                 "needs dem.liggghts.input (the deck that reads these files)");
        return out;
    }
    if (files.size() + 1 > kMaxNodeFiles)
        fail(document.place_of(files_key), files_key,
             std::to_string(files.size()) + " files; at most " + std::to_string(kMaxNodeFiles - 1) +
                 " besides the deck");
    std::map<std::string, std::string> seen;  // plain name -> the path it came from
    std::size_t total = 0;
    const auto add = [&](const std::string& key, const std::string& written) {
        if (written.empty()) fail(document.place_of(key), key, "an empty file name");
        const std::string name = std::filesystem::path(written).filename().string();
        if (name.empty() || name == "." || name == "..")
            fail(document.place_of(key), key, "'" + written + "' does not name a file");
        if (const auto [it, fresh] = seen.emplace(name, written); !fresh)
            fail(document.place_of(key), key,
                 "'" + written + "' has the file name '" + name + "' of '" + it->second +
                     "': the node gets each file under its plain name, so names must be unique");
        NodeFile f{name, read_bounded(document, key, written, kMaxNodeFileBytes)};
        total += f.content.size();
        if (total > kMaxNodeConfigBytes)
            fail(document.place_of(key), key,
                 "the deck and its files exceed " + std::to_string(kMaxNodeConfigBytes) +
                     " bytes in all");
        out.files.push_back(std::move(f));
    };
    add(input_key, input);
    out.input = out.files.front().name;
    for (const std::string& f : files)
        add(files_key, f);
    return out;
}

void read_node_programs(const Document& document, const Values& values, Nodes& nodes) {
    const auto read = [&](const std::string& key, NodeProgram& p) {
        const std::string& written = values.text(key);
        if (written.empty()) fail(document.place_of(key), key, "must not be empty");
        // A bare name is the coordinator's to find (next to itself); a path is the scene's.
        p.bare = written.find('/') == std::string::npos;
        p.program = p.bare ? written : beside_scene(document, key, written).string();
        p.key = key;
        p.where = document.place_of(key).prefix();
    };
    read("nodes.dem.program", nodes.dem);
    read("nodes.cfd.program", nodes.cfd);
    nodes.dem.mpi_ranks = values.integer("nodes.dem.mpi_ranks");
    nodes.dem.ranks_where = document.place_of("nodes.dem.mpi_ranks").prefix();
}

}  // namespace granair::config
