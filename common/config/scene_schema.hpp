#pragma once
// The scene schema: the one table of every key a scene file may hold, with its dotted path,
// type, SI unit, default (or "required"), allowed range and a one-line description.
// The loader (scene_loader.cpp) validates against this table and the reference
// (scene_reference_markdown(), docs/scene.md) is rendered from it, so they cannot drift apart.
//
// Sections are implied by the key paths: "dem.particles.region.min" makes "dem",
// "dem.particles" and "dem.particles.region" sections. Top-level sections are listed in
// scene_sections(); an optional one (gas) switches its feature off when absent, and its
// required keys are required only when it is present.
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace granair::config {

enum class ValueType {
    number,   // a finite real
    integer,  // a whole number (written 100 or 1e6)
    string,   // any scalar
    choice,   // one of KeySpec::choices
    vec3,     // [x, y, z], three numbers
    int3,     // [i, j, k], three integers
};

// "number", "integer", "string", "choice", "vec3", "int3".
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

    bool required() const { return !default_yaml.has_value(); }
};

struct SectionSpec {
    std::string_view name;  // top-level section, "gas"
    bool optional;          // true: absent means the feature is off (gas absent: vacuum)
    std::string_view description;
};

// Every key, in reference order (grouped by top-level section, in scene_sections() order).
const std::vector<KeySpec>& scene_keys();
// The top-level sections, in reference order.
const std::vector<SectionSpec>& scene_sections();

// The key at `path`, or nullptr.
const KeySpec* find_key(std::string_view path);
// The top-level section `name`, or nullptr.
const SectionSpec* find_section(std::string_view name);
// Whether `path` is a section: a proper prefix (at a dot) of some key path.
bool is_section(std::string_view path);
// Every section path, top-level and nested ("dem", "dem.particles", ...), in reference order.
std::vector<std::string> section_paths();

// Schedule ratios (scene.duration / dem.dt, coupling.interval x dem.dt / gas.dt) must be within
// this relative distance of a whole number: far above floating-point rounding (~1e-16), far below
// one step in any realistic run (1e-9 of 1e8 ticks is 0.1 tick).
inline constexpr double kScheduleTolerance = 1e-9;

// A number as the reference and messages write it: 12 significant digits, no float noise,
// short exponents ("1e-5", "0.00105", "100000000").
std::string format_number(double value);

// A complete example scene (with gas), shown in the reference; the unit tests load it.
std::string_view example_scene_yaml();

}  // namespace granair::config
