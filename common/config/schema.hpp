#pragma once
// A schema: the one table a document is validated against, and the lookups over it. It owns
// the table's types (ValueType, Range, KeySpec, ListSpec, SectionSpec); it knows no particular
// document (the scene's table is scene_schema.cpp).
//
// Sections are implied by the key paths: "dem.particles.region.min" makes "dem",
// "dem.particles" and "dem.particles.region" sections. Top-level sections are listed in
// Schema::sections(); an optional one (gas) switches its feature off when absent, and its
// required keys are required only when it is present.
//
// Lists of records are implied the same way by "[]": "walls[].shape" makes "walls" a list
// whose items are mappings holding "shape"; "walls[].motion[].time" nests a list in each item.
// Each list is described in Schema::lists(). In a loaded document (and in messages) an item's
// keys carry its index: "walls[2].radius" (key_path.hpp). A required item key is required in
// every item; a key with `when_key` set is required in the items whose `when_key` sibling (a
// choice) is one of `when_values`, and refused in the others (a plane has no radius).
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "common/config/format.hpp"  // Range::to_string() writes its ends by format_number()
#include "common/config/key_path.hpp"

namespace granair::config {

enum class ValueType {
    number,          // a finite real
    integer,         // a whole number (written 100 or 1e6)
    string,          // any scalar
    choice,          // one of KeySpec::choices
    vec3,            // [x, y, z], three numbers
    int3,            // [i, j, k], three integers
    number_or_auto,  // a finite real, or the word auto (the loader computes the value)
    string_list,     // [a, b, ...], a list of scalars (file names); [] when empty
    interval,        // [lo, hi], two numbers (the builder checks their order)
};

// "number", "integer", "string", "choice", "vec3", "int3", "number or auto", "list of strings",
// "interval".
std::string_view type_name(ValueType type);

// An interval of allowed values; an absent end is unbounded. For vec3/int3 it applies to each
// component.
struct Range {
    std::optional<double> min;
    std::optional<double> max;
    bool min_open = false;  // true: min itself is excluded, "(min, ..."
    bool max_open = false;  // true: max itself is excluded, "..., max)"

    bool unbounded() const { return !min && !max; }
    bool contains(double value) const;
    // Interval notation: "(0, 0.01]", "[0, inf)", "(-inf, inf)".
    std::string to_string() const;
};

struct KeySpec {
    std::string_view path;  // "dem.dt"
    ValueType type;
    std::string_view unit;                         // SI; "" when dimensionless
    std::optional<std::string_view> default_yaml;  // the default as YAML text; nullopt: required
    Range range;
    std::vector<std::string_view> choices;  // ValueType::choice only
    std::string_view description;           // one line
    // Conditional keys (default_yaml nullopt): required only where the sibling `when_key` of
    // the same section or list item is one of `when_values`, refused elsewhere.
    std::string_view when_key = {};
    std::vector<std::string_view> when_values = {};
    // Why the range stops where it does and what to write instead, added to the message of a
    // value out of range ("" when the range says enough).
    std::string_view range_why = {};

    bool conditional() const { return !when_key.empty(); }
    bool required() const { return !default_yaml.has_value() && !conditional(); }
};

// A list of records (see the top of this file): "walls", "walls[].motion", "output.probes".
struct ListSpec {
    std::string_view path;  // in schema form, "walls[].motion"
    std::string_view description;
};

struct SectionSpec {
    std::string_view name;  // top-level section, "gas"
    bool optional;          // true: absent means the feature is off (gas absent: vacuum)
    std::string_view description;
    // true: the document may keep this section in a file of its own, `name: {file: PATH}`
    // (document.hpp, "Included files").
    bool includable = false;
};

// Examples the document layer's messages give, in the words of this schema.
struct SchemaWording {
    std::string_view top_level;  // what the top level holds: "scene:, dem:, ..."
    std::string_view item_key;   // a key of a list item, named by its index: "walls[0].radius"
};

// The table. Lookups are by schema-form path ("walls[].radius", not "walls[2].radius"). The
// views in the specs must outlive the schema (string literals, or static storage).
class Schema {
  public:
    // `keys` in reference order, grouped by top-level section in `sections` order.
    Schema(std::vector<KeySpec> keys, std::vector<SectionSpec> sections,
           std::vector<ListSpec> lists, SchemaWording wording);

    const std::vector<KeySpec>& keys() const { return keys_; }
    const std::vector<SectionSpec>& sections() const { return sections_; }
    const std::vector<ListSpec>& lists() const { return lists_; }
    const SchemaWording& wording() const { return wording_; }

    // The key, list or top-level section at `path`, or nullptr.
    const KeySpec* find_key(std::string_view path) const;
    const ListSpec* find_list(std::string_view path) const;
    const SectionSpec* find_section(std::string_view name) const;
    // Whether `path` is a section: a proper prefix, at a dot, of some key path. A list item
    // ("walls[]") is a section; the list itself ("walls") is not.
    bool is_section(std::string_view path) const;
    // Every section and list path, top-level and nested ("dem", "dem.particles", "walls",
    // "walls[]", "walls[].motion", ...), in reference order.
    const std::vector<std::string>& section_paths() const { return section_paths_; }
    // The names directly inside section or item `prefix` ("" for the top level), in reference
    // order: "dt, gravity, ..." for "dem", "name, shape, ..., motion" for "walls[]".
    std::vector<std::string> names_in(const std::string& prefix) const;

  private:
    std::vector<KeySpec> keys_;
    std::vector<SectionSpec> sections_;
    std::vector<ListSpec> lists_;
    SchemaWording wording_;
    std::vector<std::string> section_paths_;
};

}  // namespace granair::config
