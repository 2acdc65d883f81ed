// scene_loader.hpp: the loading pipeline. Each layer works on the output of the one before:
//  1. document.hpp     parse the YAML file into a flat Document of key paths, each value with
//                      where it was written; names checked against the scene schema (unknown
//                      keys with a suggestion, duplicates, a list or section where the schema
//                      has another);
//  2. document.hpp     apply the --set overrides onto it, in order;
//  3. validation.hpp   type- and range-check every key present, take the schema's defaults for
//                      the others, refuse missing required ones: the Values;
//  4. scene_builder.hpp  fill the Scene from the Values, checking the relations between keys,
//                      then dem.dt and the schedule (schedule.hpp).
// Every error is a core::InputError "<where>: <key>: <what>" (scene_loader.hpp).
#include "common/config/scene_loader.hpp"

#include <filesystem>
#include <fstream>
#include <sstream>

#include "common/config/document.hpp"
#include "common/config/fidelity.hpp"
#include "common/config/scene_builder.hpp"
#include "common/config/scene_schema.hpp"
#include "common/config/validation.hpp"
#include "common/core/check.hpp"

namespace granair::config {

Scene load_scene_text(const std::string& text, const std::string& source,
                      const std::vector<std::string>& overrides, const FileReader* reader) {
    // Every layer reports its errors as InputError with the place and key; anything else that
    // escapes one (a library's std::exception on input no check foresaw) is still bad input
    // of this file, reported as such instead of ending the process.
    try {
        Document document = Document::parse(text, source, scene_schema(), reader);
        for (const std::string& override_text : overrides)
            document.apply_override(override_text);
        // scene.fidelity's preset supplies the defaults of the knobs it names; a word that is
        // no preset supplies none and is refused, by name, when the key is typed.
        const Document::Leaf* fidelity = document.leaf("scene.fidelity");
        const Values values =
            validate(document, fidelity_defaults(fidelity && fidelity->value.IsScalar()
                                                     ? fidelity->value.Scalar()
                                                     : std::string("design")));
        return build_scene(document, values);
    } catch (const core::InputError&) {
        throw;
    } catch (const std::exception& e) {
        throw core::InputError(source +
                               ": the scene (with its --set overrides) could not be "
                               "loaded: " +
                               e.what());
    }
}

std::optional<std::string> read_scene_file(const std::string& path, std::string& why) {
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) {
        why = "no such file";
        return std::nullopt;
    }
    if (std::filesystem::is_directory(path, ec)) {
        why = "it is a folder";
        return std::nullopt;
    }
    std::ifstream file(path, std::ios::binary);
    if (!file.good()) {
        why = "it cannot be opened";
        return std::nullopt;
    }
    // Read in chunks up to one past the bound, which tells a file at the bound from a larger
    // one; a device such as /dev/zero stops there too.
    std::string text;
    char chunk[1 << 16];
    while (text.size() <= kMaxSceneFileBytes && file.read(chunk, sizeof chunk).gcount() > 0)
        text.append(chunk, static_cast<std::size_t>(file.gcount()));
    if (file.bad()) {
        why = "reading it failed";
        return std::nullopt;
    }
    if (text.size() > kMaxSceneFileBytes) {
        why = "it is larger than " + std::to_string(kMaxSceneFileBytes >> 20) + " MiB";
        return std::nullopt;
    }
    return text;
}

Scene load_scene(const std::string& path, const std::vector<std::string>& overrides) {
    std::string why;
    const std::optional<std::string> text = read_scene_file(path, why);
    core::check_input(text.has_value(), "cannot read scene file '", path, "': ", why);
    const FileReader reader = read_scene_file;
    return load_scene_text(*text, path, overrides, &reader);
}

}  // namespace granair::config
