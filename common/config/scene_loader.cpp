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

#include <fstream>
#include <sstream>

#include "common/config/document.hpp"
#include "common/config/scene_builder.hpp"
#include "common/config/scene_schema.hpp"
#include "common/config/validation.hpp"
#include "common/core/check.hpp"

namespace granair::config {

Scene load_scene_text(const std::string& text, const std::string& source,
                      const std::vector<std::string>& overrides) {
    // Every layer reports its errors as InputError with the place and key; anything else that
    // escapes one (a library's std::exception on input no check foresaw) is still bad input
    // of this file, reported as such instead of ending the process.
    try {
        Document document = Document::parse(text, source, scene_schema());
        for (const std::string& override_text : overrides)
            document.apply_override(override_text);
        const Values values = validate(document);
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

Scene load_scene(const std::string& path, const std::vector<std::string>& overrides) {
    std::ifstream file(path, std::ios::binary);
    core::check_input(file.good(), "cannot read scene file '", path, "'");
    std::ostringstream text;
    text << file.rdbuf();
    core::check_input(!file.bad(), "cannot read scene file '", path, "'");
    return load_scene_text(text.str(), path, overrides);
}

}  // namespace granair::config
