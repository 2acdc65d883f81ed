#pragma once
// The document layer: a YAML text as a flat map of dotted key paths, each value with the place
// it was written, and --set overrides applied onto it. It checks the document's names against a
// Schema (unknown keys, with a suggestion; duplicates; a list, section or key where the schema
// has another) but not its values: types, ranges, choices and required keys are validation's
// (validation.hpp). It knows nothing of scenes beyond the schema it is given.
//
// A list of records flattens into indexed paths: walls: [{shape: box}] gives the leaf
// "walls[0].shape", the item "walls[0]" and the list "walls" (1 item). Contract: parse() and
// apply_override() either leave a Document whose every leaf path is a key of the schema (in
// concrete form) or throw core::InputError "<where>: <key>: <what>", <where> being "file:line",
// the file alone, or "--set key=value", and <key> carrying item indices ("walls[2].radius").
//
// Included files: a top-level section the schema marks includable (SectionSpec::includable)
// may be written `name: {file: PATH}`, PATH relative to the directory of the document's file;
// that file's YAML is the section (a mapping, or for a list the list). Its keys are named and
// placed as if written in the document, with the included file's name and lines: "dem.yaml:7:
// dem.contact.particle_particle.stiffness: ...". Refused, at the `file:` line of the document:
// a section the schema does not mark, `file:` beside other keys, a file that cannot be read or
// holds no section of the right kind, the document's own file (a cycle) or a file two sections
// name; and a `file:` at the top of an included file (includes do not nest).
#include <yaml-cpp/yaml.h>

#include <cstddef>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "common/config/schema.hpp"

namespace granair::config {

// Where something was written.
struct Place {
    std::string origin;        // the file name, or "--set key=value"
    int line = 0;              // 1-based; 0: no line (an override, or the file as a whole)
    bool is_override = false;  // origin is "--set key=value", not a file

    // "file:line", or the origin alone when there is no line.
    std::string prefix() const { return line > 0 ? origin + ":" + std::to_string(line) : origin; }
};

// Throws core::InputError "<place>: <key>: <what>".
[[noreturn]] void fail(const Place& place, std::string_view key, const std::string& what);

// What a YAML node is, for messages: "'abc'", "a list of 2 items", "a mapping", "nothing".
std::string describe(const YAML::Node& node);

// Reads a file a document includes: its text, or nullopt with `why` set ("no such file", "a
// folder", ...). `path` is as the messages name it (relative to the working directory).
using FileReader =
    std::function<std::optional<std::string>(const std::string& path, std::string& why)>;

class Document {
  public:
    struct Leaf {
        YAML::Node value;  // as written: a scalar, a sequence (vec3, int3), or anything wrong
        Place place;
    };
    struct List {
        std::size_t count = 0;  // items
        Place place;            // where the list was written
    };

    // A section kept in a file of its own: "dem" and "configs/split/dem.yaml".
    struct Included {
        std::string section;
        std::string file;
    };

    // Parses YAML `text`, named `source` in messages (the file's path: its directory is where
    // relative file names in the document are found), against `schema`, which must outlive
    // the Document. An empty text is an empty document. Included files are read by `reader`;
    // without one (nullptr) a `file:` is refused.
    static Document parse(const std::string& text, const std::string& source, const Schema& schema,
                          const FileReader* reader = nullptr);

    // Applies one override "path.to.key=value". The value is YAML ("[1, 2, 3]", "{dt: 1e-4}");
    // a section or item path takes a mapping, merged into it; a list path takes a whole list,
    // replacing the file's; an indexed path reaches only items the file wrote. Sections a new
    // key needs are created. A later override wins over an earlier one and over the file.
    void apply_override(const std::string& text);

    const Schema& schema() const { return *schema_; }
    const std::string& source() const { return source_; }
    // The included files, in the order the document names them.
    const std::vector<Included>& included() const { return included_; }
    // The folder relative file names written at `path` are found in: that of the file `path`
    // was written in (the document's or an included one); the document's for an override.
    std::string directory_of(const std::string& path) const;

    // The leaf written at `path` (concrete form), or nullptr.
    const Leaf* leaf(const std::string& path) const;
    bool written(const std::string& path) const { return leaf(path) != nullptr; }
    // Whether section or item `path` is present (written, or created by an override).
    bool has_section(const std::string& path) const { return sections_.count(path) > 0; }
    // Every list present (nested ones too: "walls[0].motion"), by concrete path; the sorted
    // order puts a list before the lists inside its items.
    const std::map<std::string, List>& lists() const { return lists_; }
    // The items of list `path`; 0 when absent.
    std::size_t item_count(const std::string& path) const;

    // The closest section or item enclosing `path` that is present; "" when none.
    std::string enclosing_section(const std::string& path) const;
    // Where to point for `path`: where it was written, else where its closest enclosing
    // section was, else the file as a whole.
    Place place_of(const std::string& path) const;
    // Where to point for a relation between `key` (the one the message names) and `other`: at
    // `key`, unless only `other` came from an override (what the user changed last).
    Place place_of_pair(const std::string& key, const std::string& other) const;
    // Where section or item `path` begins, else the file as a whole.
    Place section_place(const std::string& path) const;

  private:
    Document(const Schema& schema, std::string source)
        : schema_(&schema), source_(std::move(source)) {}

    void include(const std::string& name, const YAML::Node& value, const Place& place);

    void add_node(const std::string& path, const YAML::Node& value, const Place& place,
                  bool from_file);
    void add_mapping(const std::string& prefix, const YAML::Node& map, const std::string& origin,
                     bool from_file);
    void add_list(const std::string& path, const YAML::Node& value, const Place& place,
                  bool from_file);
    void note_ancestors(const std::string& path, const Place& place);
    void check_indices(const std::string& path, const Place& place) const;
    void erase_list(const std::string& path);

    const Schema* schema_;
    std::string source_;                     // the file name
    std::map<std::string, Leaf> leaves_;     // key path -> value
    std::map<std::string, Place> sections_;  // sections and list items present -> their start
    std::map<std::string, List> lists_;      // lists present
    std::vector<Included> included_;
    const FileReader* reader_ = nullptr;  // during parse() only
};

}  // namespace granair::config
