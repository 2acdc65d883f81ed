// document.hpp: YAML text -> the flat Document, --set overrides, places.
#include "common/config/document.hpp"

#include <cstdint>
#include <filesystem>

#include "common/config/suggestions.hpp"
#include "common/core/check.hpp"

namespace granair::config {

using core::InputError;

void fail(const Place& place, std::string_view key, const std::string& what) {
    throw InputError(place.prefix() + ": " + std::string(key) + ": " + what);
}

std::string describe(const YAML::Node& node) {
    switch (node.Type()) {
        case YAML::NodeType::Scalar:
            return "'" + node.Scalar() + "'";
        case YAML::NodeType::Sequence:
            return "a list of " + std::to_string(node.size()) +
                   (node.size() == 1 ? " item" : " items");
        case YAML::NodeType::Map:
            return "a mapping";
        case YAML::NodeType::Null:
        case YAML::NodeType::Undefined:
            return "nothing";
    }
    return "?";
}

// ---- Reading -------------------------------------------------------------------------------

namespace {

// YAML `text` of the file `name`; a syntax error names the file and line.
YAML::Node load_yaml(const std::string& text, const std::string& name) {
    try {
        return YAML::Load(text);
    } catch (const YAML::ParserException& e) {
        throw InputError(name + ":" + std::to_string(e.mark.line + 1) +
                         ": YAML syntax error at column " + std::to_string(e.mark.column + 1) +
                         ": " + e.msg);
    } catch (const YAML::Exception& e) {
        throw InputError(name + ": YAML error: " + e.msg);
    }
}

// Whether `value` is an include, {file: ...} (with or without other keys beside it).
bool is_include(const YAML::Node& value) {
    return value.IsMap() && value["file"];
}

// "line N" for a place in the file `origin`, else the place in full ("dem.yaml:3").
std::string first_at(const Place& first, const std::string& origin) {
    return "first at " +
           (first.origin == origin ? "line " + std::to_string(first.line) : first.prefix());
}

}  // namespace

Document Document::parse(const std::string& text, const std::string& source, const Schema& schema,
                         const FileReader* reader) {
    Document document(schema, source);
    const YAML::Node root = load_yaml(text, source);
    if (root.IsNull()) return document;  // an empty file: every required key will be missing
    if (!root.IsMap()) {
        throw InputError(source + ":" + std::to_string(root.Mark().line + 1) +
                         ": expected a mapping of sections (" +
                         std::string(schema.wording().top_level) + "), got " + describe(root));
    }
    document.reader_ = reader;
    document.add_mapping("", root, source, true);
    document.reader_ = nullptr;
    return document;
}

// Top-level section `name` written {file: PATH} at `place` (of the document's file): the file's
// YAML becomes the section, placed in that file.
void Document::include(const std::string& name, const YAML::Node& value, const Place& place) {
    const SectionSpec* section = schema_->find_section(name);
    std::string includable;
    for (const SectionSpec& s : schema_->sections())
        if (s.includable) includable += (includable.empty() ? "" : ", ") + std::string(s.name);
    if (!section->includable)
        fail(place, name,
             "only " + includable + " may be kept in a file of their own ({file: PATH}); write " +
                 name + " here");
    for (const auto& item : value) {
        const YAML::Node other = item.first;
        if (other.IsScalar() && other.Scalar() == "file") continue;
        fail(Place{place.origin, other.Mark().line + 1}, name,
             "'file:' names the file that holds the whole section; it cannot stand beside other "
             "keys (here " +
                 describe(other) + "): write them in that file");
    }
    const YAML::Node file = value["file"];
    const std::string key = name + ".file";
    const Place file_place{place.origin, file.Mark().line + 1};
    if (!file.IsScalar() || file.Scalar().empty())
        fail(file_place, key, "expected the path of a YAML file, got " + describe(file));
    if (!reader_)
        fail(file_place, key,
             "this scene is not read from a file, so it cannot include one ('" + file.Scalar() +
                 "')");
    namespace fs = std::filesystem;
    fs::path path(file.Scalar());
    if (path.is_relative()) path = fs::path(source_).parent_path() / path;
    const std::string shown = path.lexically_normal().string();
    // The same file: the same path once normalized, or (another spelling, a link) the same
    // file on disk.
    const auto same = [&](const std::string& other) {
        std::error_code ec;
        return fs::path(other).lexically_normal() == path.lexically_normal() ||
               fs::equivalent(path, other, ec);
    };
    if (same(source_))
        fail(file_place, key, "'" + shown + "' is this scene file itself: an include cycle");
    for (const Included& earlier : included_)
        if (same(earlier.file))
            fail(file_place, key, "'" + shown + "' is already the file of " + earlier.section);
    std::string why;
    const std::optional<std::string> text = (*reader_)(shown, why);
    if (!text) fail(file_place, key, "cannot read '" + shown + "': " + why);
    const YAML::Node root = load_yaml(*text, shown);
    const bool list = schema_->find_list(name) != nullptr;
    if (root.IsMap() && root["file"]) {
        for (const auto& item : root)
            if (item.first.IsScalar() && item.first.Scalar() == "file")
                fail(Place{shown, item.first.Mark().line + 1}, key,
                     "includes do not nest: this file (the " + name + " of " + place.prefix() +
                         ") holds the section itself, not the name of another file");
    }
    if (list ? !root.IsSequence() && !root.IsNull() : !root.IsMap() && !root.IsNull())
        fail(file_place, key,
             "'" + shown + "' holds " + describe(root) + "; as the file of " + name +
                 " it must hold " +
                 (list ? "the list (items written '- {...}')" : "the section's keys (a mapping)"));
    included_.push_back({name, shown});
    add_node(name, root, Place{shown, 0}, true);
}

namespace {

std::string trim(std::string_view text) {
    auto first = text.find_first_not_of(" \t");
    if (first == std::string_view::npos) return {};
    auto last = text.find_last_not_of(" \t");
    return std::string(text.substr(first, last - first + 1));
}

}  // namespace

void Document::apply_override(const std::string& text) {
    Place place{"--set " + text, 0, true};
    auto eq = text.find('=');
    if (eq == std::string::npos) {
        throw InputError(place.origin + ": expected path.to.key=value");
    }
    std::string path = trim(std::string_view(text).substr(0, eq));
    if (path.empty()) throw InputError(place.origin + ": the key before '=' is empty");
    YAML::Node value;
    try {
        value = YAML::Load(text.substr(eq + 1));
    } catch (const YAML::Exception& e) {
        fail(place, path, "the value is not valid YAML: " + e.msg);
    }
    add_node(path, value, place, false);
}

// Adds the keys of mapping `map` (the section or item `prefix`, or the document when empty).
void Document::add_mapping(const std::string& prefix, const YAML::Node& map,
                           const std::string& origin, bool from_file) {
    for (const auto& item : map) {
        // Copies: yaml-cpp's iterator yields a temporary pair, and Nodes are handles anyway.
        const YAML::Node key = item.first;
        const YAML::Node value = item.second;
        Place place{origin, from_file ? key.Mark().line + 1 : 0, !from_file};
        std::string where = prefix.empty() ? "(top level)" : prefix;
        if (!key.IsScalar() || key.Scalar().empty()) {
            fail(place, where, "keys must be plain names, got " + describe(key));
        }
        if (from_file && key.Scalar().find('.') != std::string::npos) {
            fail(place, join(prefix, key.Scalar()),
                 "dotted keys are for --set; in a file, nest the sections");
        }
        if (from_file && key.Scalar().find_first_of("[]") != std::string::npos) {
            fail(place, join(prefix, key.Scalar()),
                 "indexed keys are for --set; in a file, write the items as a YAML list");
        }
        if (prefix.empty() && from_file && is_include(value) &&
            schema_->find_section(key.Scalar()) && !schema_->find_key(key.Scalar() + ".file")) {
            include(key.Scalar(), value, place);
            continue;
        }
        add_node(join(prefix, key.Scalar()), value, place, from_file);
    }
}

// One key, section, item or list at `path`, as the schema says `path` is.
void Document::add_node(const std::string& path, const YAML::Node& value, const Place& place,
                        bool from_file) {
    const std::optional<std::string> schema = schema_path(path);
    if (!schema) {
        fail(place, path,
             "unknown key (an item of a list is named by its index from 0: " +
                 std::string(schema_->wording().item_key) + ")");
    }
    const KeySpec* key = schema_->find_key(*schema);
    const ListSpec* list = schema_->find_list(*schema);
    if (!key && !list && !schema_->is_section(*schema)) {
        fail(place, path, unknown_key_message(*schema_, path));
    }
    if (!from_file) check_indices(path, place);
    // An override changes keys; which file holds a section is the scene file's to say.
    if (!from_file && parent_of(path).empty() && is_include(value) &&
        !schema_->find_key(path + ".file"))
        fail(place, path + ".file",
             "only the scene file names the file of a section; --set changes its keys");
    if (list) {
        add_list(path, value, place, from_file);
    } else if (key) {
        auto existing = leaves_.find(path);
        if (from_file && existing != leaves_.end()) {
            fail(place, path,
                 "duplicate key (" + first_at(existing->second.place, place.origin) + ")");
        }
        note_ancestors(path, place);
        leaves_[path] = {value, place};
    } else {
        if (!value.IsMap() && !value.IsNull()) {
            fail(place, path, "expected a section (a mapping of keys), got " + describe(value));
        }
        // A null override of a section merges nothing: it would look like a change and do none.
        if (!from_file && value.IsNull()) {
            fail(place, path,
                 "a section takes a mapping ({key: value, ...}) to merge; nothing (~ or null) "
                 "changes nothing");
        }
        auto existing = sections_.find(path);
        if (from_file && existing != sections_.end()) {
            fail(place, path,
                 "duplicate section (" + first_at(existing->second, place.origin) + ")");
        }
        note_ancestors(path, place);
        sections_.emplace(path, place);
        if (value.IsMap()) add_mapping(path, value, place.origin, from_file);
    }
}

void Document::add_list(const std::string& path, const YAML::Node& value, const Place& place,
                        bool from_file) {
    if (!value.IsSequence() && !value.IsNull()) {
        fail(place, path,
             "expected a list (items written '- {...}' or [{...}, ...]), got " + describe(value));
    }
    auto existing = lists_.find(path);
    if (existing != lists_.end()) {
        if (from_file) {
            fail(place, path,
                 "duplicate list (" + first_at(existing->second.place, place.origin) + ")");
        }
        erase_list(path);  // an override replaces the whole list
    }
    note_ancestors(path, place);
    const std::size_t count = value.IsSequence() ? value.size() : 0;
    lists_[path] = {count, place};
    for (std::size_t i = 0; i < count; ++i) {
        const YAML::Node node = value[i];
        const std::string item = item_path(path, i);
        Place item_place{place.origin, from_file ? node.Mark().line + 1 : 0, !from_file};
        if (!node.IsMap()) {
            fail(item_place, item,
                 "expected a mapping of keys (an item {key: value, ...}), got " + describe(node));
        }
        sections_.emplace(item, item_place);
        add_mapping(item, node, place.origin, from_file);
    }
}

// Records every enclosing section of `path` as present (an override creates them).
void Document::note_ancestors(const std::string& path, const Place& place) {
    for (std::size_t dot = path.find('.'); dot != std::string::npos;
         dot = path.find('.', dot + 1)) {
        sections_.emplace(path.substr(0, dot), place);
    }
}

// An override may only reach into items the file wrote: each index of `path` must be below
// its list's length.
void Document::check_indices(const std::string& path, const Place& place) const {
    for (std::size_t open = path.find('['); open != std::string::npos;
         open = path.find('[', open + 1)) {
        const std::size_t close = path.find(']', open);
        const std::string list = path.substr(0, open);
        const std::string digits = path.substr(open + 1, close - open - 1);  // schema_path: digits
        const std::size_t index = digits.size() > 9 ? SIZE_MAX : std::stoul(digits);
        const std::size_t count = item_count(list);
        if (index >= count) {
            fail(place, path.substr(0, close + 1),
                 "no such item: " + list + " has " + std::to_string(count) +
                     (count == 1 ? " item" : " items") +
                     " (add items in the file, or set the whole list: --set '" + list +
                     "=[{...}, ...]')");
        }
    }
}

// Removes every entry under list `path` ("walls": "walls[0].name", "walls[0].motion", ...).
void Document::erase_list(const std::string& path) {
    const std::string prefix = path + "[";
    auto erase_under = [&](auto& map) {
        for (auto it = map.lower_bound(prefix); it != map.end() && it->first.rfind(prefix, 0) == 0;)
            it = map.erase(it);
    };
    erase_under(leaves_);
    erase_under(sections_);
    erase_under(lists_);
    lists_.erase(path);
}

// ---- Queries -------------------------------------------------------------------------------

const Document::Leaf* Document::leaf(const std::string& path) const {
    auto it = leaves_.find(path);
    return it == leaves_.end() ? nullptr : &it->second;
}

std::size_t Document::item_count(const std::string& path) const {
    auto it = lists_.find(path);
    return it == lists_.end() ? 0 : it->second.count;
}

std::string Document::enclosing_section(const std::string& path) const {
    for (std::string section = parent_of(path); !section.empty(); section = parent_of(section))
        if (has_section(section)) return section;
    return "";
}

Place Document::place_of(const std::string& path) const {
    if (const Leaf* written = leaf(path)) return written->place;
    const std::string section = enclosing_section(path);
    return section.empty() ? Place{source_, 0} : sections_.at(section);
}

Place Document::place_of_pair(const std::string& key, const std::string& other) const {
    Place place = place_of(key);
    if (place.is_override) return place;
    Place other_place = place_of(other);
    return other_place.is_override ? other_place : place;
}

std::string Document::directory_of(const std::string& path) const {
    const Place place = place_of(path);
    const std::string& file = place.is_override ? source_ : place.origin;
    return std::filesystem::path(file).parent_path().string();
}

Place Document::section_place(const std::string& path) const {
    auto it = sections_.find(path);
    return it == sections_.end() ? Place{source_, 0} : it->second;
}

}  // namespace granair::config
