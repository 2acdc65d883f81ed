#include "common/config/scene_loader.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <variant>

#include "common/config/scene_schema.hpp"
#include "common/core/check.hpp"

namespace granair::config {

namespace {

// Loading runs in four passes, each on the output of the one before:
//  1. parse the YAML file and flatten it into a Tree: dotted key path -> YAML value + where it
//     was written (unknown keys, duplicates and non-mapping sections are refused here);
//  2. apply the --set overrides onto the Tree (creating sections as needed);
//  3. type- and range-check every schema key present, take defaults for the others, refuse
//     missing required ones;
//  4. fill the Scene, then check the relations between keys and the schedule.
// Every error is an InputError "<where>: <key>: <what>", <where> being "file:line", the file
// alone, or "--set key=value".

using core::InputError;
using Int3 = std::array<std::int64_t, 3>;
using Value = std::variant<double, std::int64_t, std::string, Vec3, Int3>;

constexpr const char* kAxis[3] = {"x", "y", "z"};

// Where something was written.
struct Place {
    std::string origin;  // the file name, or "--set key=value"
    int line = 0;        // 1-based; 0: no line (an override, or the file as a whole)

    std::string prefix() const { return line > 0 ? origin + ":" + std::to_string(line) : origin; }
};

[[noreturn]] void fail(const Place& place, std::string_view key, const std::string& what) {
    throw InputError(place.prefix() + ": " + std::string(key) + ": " + what);
}

struct Entry {
    YAML::Node value;
    Place place;
};

// The scene as written: flat, not yet typed.
struct Tree {
    std::string source;                     // the file name
    std::map<std::string, Entry> leaves;    // key path -> value
    std::map<std::string, Place> sections;  // sections present -> where they begin
};

// ---- Suggestions ---------------------------------------------------------------------------

std::size_t edit_distance(std::string_view a, std::string_view b) {
    std::vector<std::size_t> row(b.size() + 1);
    for (std::size_t j = 0; j <= b.size(); ++j)
        row[j] = j;
    for (std::size_t i = 1; i <= a.size(); ++i) {
        std::size_t diagonal = row[0];
        row[0] = i;
        for (std::size_t j = 1; j <= b.size(); ++j) {
            std::size_t above = row[j];
            row[j] =
                std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
            diagonal = above;
        }
    }
    return row[b.size()];
}

// The candidate closest to `word`, if it is close enough to be a likely typo.
std::optional<std::string> closest(std::string_view word, const std::vector<std::string>& all) {
    std::optional<std::string> best;
    std::size_t best_distance = 0;
    for (const std::string& candidate : all) {
        std::size_t d = edit_distance(word, candidate);
        if (!best || d < best_distance) {
            best = candidate;
            best_distance = d;
        }
    }
    std::size_t limit = std::clamp<std::size_t>(word.size() / 4, 2, 4);
    if (best && best_distance <= limit) return best;
    return std::nullopt;
}

std::string parent_of(std::string_view path) {
    auto dot = path.rfind('.');
    return dot == std::string_view::npos ? std::string() : std::string(path.substr(0, dot));
}

std::string unknown_key_message(const std::string& path) {
    std::vector<std::string> known = section_paths();
    for (const KeySpec& key : scene_keys())
        known.emplace_back(key.path);
    if (auto suggestion = closest(path, known)) {
        return "unknown key (did you mean '" + *suggestion + "'?)";
    }
    // No likely typo: list what the enclosing section does hold, in reference order.
    std::string parent = parent_of(path);
    std::string prefix = parent.empty() ? "" : parent + ".";
    std::vector<std::string> names;
    for (const KeySpec& key : scene_keys()) {
        if (key.path.substr(0, prefix.size()) != prefix) continue;
        std::string_view rest = key.path.substr(prefix.size());
        std::string name(rest.substr(0, rest.find('.')));
        if (std::find(names.begin(), names.end(), name) == names.end()) names.push_back(name);
    }
    if (names.empty()) return "unknown key";
    std::string list;
    for (const std::string& name : names)
        list += (list.empty() ? "" : ", ") + name;
    return parent.empty() ? "unknown section (the sections are: " + list + ")"
                          : "unknown key (section '" + parent + "' holds: " + list + ")";
}

// ---- Pass 1 and 2: the flat tree -----------------------------------------------------------

std::string join(const std::string& prefix, const std::string& name) {
    return prefix.empty() ? name : prefix + "." + name;
}

// Records every enclosing section of `path` as present (an override creates them).
void note_ancestors(Tree& tree, const std::string& path, const Place& place) {
    for (std::size_t dot = path.find('.'); dot != std::string::npos;
         dot = path.find('.', dot + 1)) {
        tree.sections.emplace(path.substr(0, dot), place);
    }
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

void add_node(Tree& tree, const std::string& path, const YAML::Node& value, const Place& place,
              bool from_file);

// Adds the keys of mapping `map` (the section `prefix`, or the document when empty).
void add_mapping(Tree& tree, const std::string& prefix, const YAML::Node& map,
                 const std::string& origin, bool from_file) {
    for (const auto& item : map) {
        // Copies: yaml-cpp's iterator yields a temporary pair, and Nodes are handles anyway.
        const YAML::Node key = item.first;
        const YAML::Node value = item.second;
        Place place{origin, from_file ? key.Mark().line + 1 : 0};
        std::string where = prefix.empty() ? "(top level)" : prefix;
        if (!key.IsScalar() || key.Scalar().empty()) {
            fail(place, where, "keys must be plain names, got " + describe(key));
        }
        if (from_file && key.Scalar().find('.') != std::string::npos) {
            fail(place, join(prefix, key.Scalar()),
                 "dotted keys are for --set; in a file, nest the sections");
        }
        add_node(tree, join(prefix, key.Scalar()), value, place, from_file);
    }
}

void add_node(Tree& tree, const std::string& path, const YAML::Node& value, const Place& place,
              bool from_file) {
    if (find_key(path)) {
        auto existing = tree.leaves.find(path);
        if (from_file && existing != tree.leaves.end()) {
            fail(place, path,
                 "duplicate key (first at line " + std::to_string(existing->second.place.line) +
                     ")");
        }
        note_ancestors(tree, path, place);
        tree.leaves[path] = {value, place};
    } else if (is_section(path)) {
        if (!value.IsMap() && !value.IsNull()) {
            fail(place, path, "expected a section (a mapping of keys), got " + describe(value));
        }
        auto existing = tree.sections.find(path);
        if (from_file && existing != tree.sections.end()) {
            fail(place, path,
                 "duplicate section (first at line " + std::to_string(existing->second.line) + ")");
        }
        note_ancestors(tree, path, place);
        tree.sections.emplace(path, place);
        if (value.IsMap()) add_mapping(tree, path, value, place.origin, from_file);
    } else {
        fail(place, path, unknown_key_message(path));
    }
}

Tree parse_file(const std::string& text, const std::string& source) {
    Tree tree;
    tree.source = source;
    YAML::Node root;
    try {
        root = YAML::Load(text);
    } catch (const YAML::ParserException& e) {
        throw InputError(source + ":" + std::to_string(e.mark.line + 1) +
                         ": YAML syntax error at column " + std::to_string(e.mark.column + 1) +
                         ": " + e.msg);
    } catch (const YAML::Exception& e) {
        throw InputError(source + ": YAML error: " + e.msg);
    }
    if (root.IsNull()) return tree;  // an empty file: every required key will be missing
    if (!root.IsMap()) {
        throw InputError(source + ":" + std::to_string(root.Mark().line + 1) +
                         ": expected a mapping of sections (scene:, dem:, ...), got " +
                         describe(root));
    }
    add_mapping(tree, "", root, source, true);
    return tree;
}

std::string trim(std::string_view text) {
    auto first = text.find_first_not_of(" \t");
    if (first == std::string_view::npos) return {};
    auto last = text.find_last_not_of(" \t");
    return std::string(text.substr(first, last - first + 1));
}

// "path.to.key=value": the value is YAML ("[1, 2, 3]", "{dt: 1e-4}"); a section path takes a
// mapping, merged into the section. Later overrides win.
void apply_override(Tree& tree, const std::string& text) {
    Place place{"--set " + text, 0};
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
    add_node(tree, path, value, place, false);
}

// ---- Pass 3: typed values ------------------------------------------------------------------

std::optional<double> parse_number(std::string_view text) {
    if (!text.empty() && text.front() == '+') text.remove_prefix(1);
    if (text.empty()) return std::nullopt;
    double value = 0;
    auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
    if (error != std::errc() || end != text.data() + text.size() || !std::isfinite(value)) {
        return std::nullopt;
    }
    return value;
}

// A whole number, written "100", "-3" or "1e6"; within +-2^53 when written as a real.
std::optional<std::int64_t> parse_integer(std::string_view text) {
    std::string_view digits = text;
    if (!digits.empty() && digits.front() == '+') digits.remove_prefix(1);
    std::int64_t value = 0;
    auto [end, error] = std::from_chars(digits.data(), digits.data() + digits.size(), value);
    if (!digits.empty() && error == std::errc() && end == digits.data() + digits.size()) {
        return value;
    }
    auto real = parse_number(text);
    if (real && std::trunc(*real) == *real && std::abs(*real) <= 9007199254740992.0) {
        return static_cast<std::int64_t>(*real);
    }
    return std::nullopt;
}

std::string unit_suffix(const KeySpec& spec) {
    return spec.unit.empty() ? std::string() : " (" + std::string(spec.unit) + ")";
}

void check_range(const KeySpec& spec, double value, const std::string& written, const Place& place,
                 const std::string& component) {
    if (spec.range.contains(value)) return;
    fail(place, spec.path,
         component + written + " is out of range " + spec.range.to_string() + unit_suffix(spec));
}

std::string choices_text(const KeySpec& spec) {
    // Appends only: GCC 12 warns falsely (-Wrestrict, PR 105651) on "'" + std::string(...).
    std::string text;
    for (std::string_view choice : spec.choices) {
        if (!text.empty()) text += ", ";
        text += '\'';
        text += choice;
        text += '\'';
    }
    return text;
}

Value parse_value(const KeySpec& spec, const YAML::Node& node, const Place& place) {
    switch (spec.type) {
        case ValueType::number: {
            auto value = node.IsScalar() ? parse_number(node.Scalar()) : std::nullopt;
            if (!value) fail(place, spec.path, "expected a number, got " + describe(node));
            check_range(spec, *value, node.Scalar(), place, "");
            return *value;
        }
        case ValueType::integer: {
            auto value = node.IsScalar() ? parse_integer(node.Scalar()) : std::nullopt;
            if (!value) fail(place, spec.path, "expected an integer, got " + describe(node));
            check_range(spec, static_cast<double>(*value), node.Scalar(), place, "");
            return *value;
        }
        case ValueType::string: {
            if (!node.IsScalar())
                fail(place, spec.path, "expected a string, got " + describe(node));
            return node.Scalar();
        }
        case ValueType::choice: {
            std::string what = "expected one of " + choices_text(spec) + ", got " + describe(node);
            if (!node.IsScalar()) fail(place, spec.path, what);
            const std::string& text = node.Scalar();
            if (std::find(spec.choices.begin(), spec.choices.end(), text) != spec.choices.end()) {
                return text;
            }
            std::vector<std::string> choices(spec.choices.begin(), spec.choices.end());
            if (auto suggestion = closest(text, choices)) {
                what += " (did you mean '" + *suggestion + "'?)";
            }
            fail(place, spec.path, what);
        }
        case ValueType::vec3:
        case ValueType::int3: {
            bool integers = spec.type == ValueType::int3;
            std::string what = std::string("expected a list of 3 ") +
                               (integers ? "integers [i, j, k]" : "numbers [x, y, z]") + ", got ";
            if (!node.IsSequence() || node.size() != 3)
                fail(place, spec.path, what + describe(node));
            Vec3 real = Vec3::Zero();
            Int3 whole{};
            for (std::size_t i = 0; i < 3; ++i) {
                const YAML::Node item = node[i];
                std::string component = std::string("component ") + kAxis[i] + " = ";
                if (integers) {
                    auto value = item.IsScalar() ? parse_integer(item.Scalar()) : std::nullopt;
                    if (!value) fail(place, spec.path, what + describe(item) + " as " + kAxis[i]);
                    check_range(spec, static_cast<double>(*value), item.Scalar(), place, component);
                    whole[i] = *value;
                } else {
                    auto value = item.IsScalar() ? parse_number(item.Scalar()) : std::nullopt;
                    if (!value) fail(place, spec.path, what + describe(item) + " as " + kAxis[i]);
                    check_range(spec, *value, item.Scalar(), place, component);
                    real[static_cast<Eigen::Index>(i)] = *value;
                }
            }
            if (integers) return whole;
            return real;
        }
    }
    fail(place, spec.path, "unsupported type");
}

// Where to point for `path`: where it was written, else where its closest enclosing section
// was, else the file as a whole.
Place place_of(const Tree& tree, const std::string& path) {
    if (auto leaf = tree.leaves.find(path); leaf != tree.leaves.end()) return leaf->second.place;
    for (std::string section = parent_of(path); !section.empty(); section = parent_of(section)) {
        if (auto it = tree.sections.find(section); it != tree.sections.end()) return it->second;
    }
    return {tree.source, 0};
}

bool section_present(const Tree& tree, std::string_view name) {
    return tree.sections.count(std::string(name)) > 0;
}

std::map<std::string, Value> typed_values(const Tree& tree) {
    std::map<std::string, Value> values;
    for (const KeySpec& spec : scene_keys()) {
        std::string path(spec.path);
        std::string top = path.substr(0, path.find('.'));
        const SectionSpec* section = find_section(top);
        if (section && section->optional && !section_present(tree, top)) continue;

        if (auto leaf = tree.leaves.find(path); leaf != tree.leaves.end()) {
            values.emplace(path, parse_value(spec, leaf->second.value, leaf->second.place));
        } else if (spec.required()) {
            std::string enclosing;
            for (std::string s = parent_of(path); !s.empty(); s = parent_of(s)) {
                if (section_present(tree, s)) {
                    enclosing = s;
                    break;
                }
            }
            fail(place_of(tree, path), path,
                 "required key is missing" +
                     (enclosing.empty() ? std::string() : " (in section '" + enclosing + "')"));
        } else {
            // Defaults come from the schema; a unit test checks that each one is valid.
            values.emplace(path, parse_value(spec, YAML::Load(std::string(*spec.default_yaml)),
                                             Place{"(default)", 0}));
        }
    }
    return values;
}

// ---- Pass 4: the Scene and its consistency -------------------------------------------------

std::string format_vec(const Vec3& v) {
    std::ostringstream text;
    text << '[' << format_number(v.x()) << ", " << format_number(v.y()) << ", "
         << format_number(v.z()) << ']';
    return text.str();
}

// Where to point for a relation between `key` (the one the message names) and `other`: at
// `key`, unless only `other` came from an override (what the user changed last).
Place place_of_pair(const Tree& tree, const std::string& key, const std::string& other) {
    Place place = place_of(tree, key);
    if (place.origin != tree.source) return place;
    Place other_place = place_of(tree, other);
    return other_place.origin != tree.source ? other_place : place;
}

void check_box(const Tree& tree, const std::string& prefix, const Box& box) {
    for (int i = 0; i < 3; ++i) {
        if (box.min[i] < box.max[i]) continue;
        fail(place_of_pair(tree, prefix + ".max", prefix + ".min"), prefix,
             "min " + format_vec(box.min) + " must be below max " + format_vec(box.max) +
                 " in every component, but " + kAxis[i] + ": " + format_number(box.min[i]) +
                 " >= " + format_number(box.max[i]) + " (m)");
    }
}

// The whole number `ratio` is within kScheduleTolerance of, or nullopt.
std::optional<std::int64_t> whole(double ratio) {
    if (!(ratio >= 0.5 && ratio < 9.0e15)) return std::nullopt;
    auto n = std::llround(ratio);
    if (std::abs(ratio - static_cast<double>(n)) > kScheduleTolerance * static_cast<double>(n)) {
        return std::nullopt;
    }
    return n;
}

std::string format_ratio(double ratio) {
    char buffer[40];
    std::snprintf(buffer, sizeof buffer, "%.12g", ratio);
    return buffer;
}

std::string tolerance_note() {
    return " (to a relative " + format_number(kScheduleTolerance) + ")";
}

void check_schedule(const Tree& tree, Scene& scene) {
    const double dt = scene.dem.dt;
    const double ticks = scene.duration / dt;
    constexpr double kMaxTicks = 1e15;
    if (ticks > kMaxTicks) {
        fail(place_of_pair(tree, "scene.duration", "dem.dt"), "scene.duration",
             format_number(scene.duration) + " s is " + format_ratio(ticks) +
                 " ticks of dem.dt = " + format_number(dt) + " s, more than " +
                 format_number(kMaxTicks));
    }
    auto end_tick = whole(ticks);
    if (!end_tick) {
        double n = std::max(1.0, std::round(ticks));
        fail(place_of_pair(tree, "scene.duration", "dem.dt"), "scene.duration",
             format_number(scene.duration) + " s is not a whole number of dem.dt = " +
                 format_number(dt) + " s steps (ratio " + format_ratio(ticks) + ")" +
                 tolerance_note() + "; e.g. scene.duration = " + format_number(n * dt) + " s");
    }
    scene.end_tick = *end_tick;

    const std::int64_t interval = scene.coupling.interval;
    if (scene.end_tick % interval != 0) {
        std::int64_t below = scene.end_tick / interval * interval;
        std::int64_t above = below + interval;
        std::string suggestion =
            below > 0 ? format_number(static_cast<double>(below) * dt) + " s or " : "";
        suggestion += format_number(static_cast<double>(above) * dt) + " s";
        fail(place_of_pair(tree, "scene.duration", "coupling.interval"), "scene.duration",
             format_number(scene.duration) + " s is " + std::to_string(scene.end_tick) +
                 " ticks of dem.dt = " + format_number(dt) +
                 " s, not a multiple of coupling.interval = " + std::to_string(interval) +
                 " ticks; e.g. scene.duration = " + suggestion);
    }

    scene.cfd_steps_per_interval = 0;
    if (scene.gas) {
        const double interval_s = static_cast<double>(interval) * dt;
        const double gas_dt = scene.gas->dt;
        const double ratio = interval_s / gas_dt;
        const std::string product = "coupling.interval x dem.dt = " + std::to_string(interval) +
                                    " x " + format_number(dt) +
                                    " s = " + format_number(interval_s) + " s";
        auto steps = whole(ratio);
        if (!steps && ratio < 1) {
            fail(place_of_pair(tree, "gas.dt", "coupling.interval"), "gas.dt",
                 format_number(gas_dt) + " s is longer than one coupling interval: " + product);
        }
        if (!steps) {
            double more = std::ceil(ratio);
            fail(place_of_pair(tree, "gas.dt", "coupling.interval"), "gas.dt",
                 product + " is not a whole multiple of gas.dt = " + format_number(gas_dt) +
                     " s (ratio " + format_ratio(ratio) + ")" + tolerance_note() +
                     "; e.g. gas.dt = " + format_number(interval_s / more) + " s (" +
                     format_number(more) + " steps per interval)");
        }
        scene.cfd_steps_per_interval = *steps;
    }

    const std::pair<const char*, std::int64_t> outputs[] = {
        {"output.particle_interval", scene.output.particle_interval},
        {"output.field_interval", scene.output.field_interval},
    };
    for (const auto& [key, every] : outputs) {
        if (every % interval != 0) {
            fail(place_of_pair(tree, key, "coupling.interval"), key,
                 std::to_string(every) + " ticks is not a multiple of coupling.interval = " +
                     std::to_string(interval) + " ticks (0 turns this output off)");
        }
    }
}

Scene build_scene(const Tree& tree) {
    const std::map<std::string, Value> values = typed_values(tree);
    auto number = [&](const char* path) { return std::get<double>(values.at(path)); };
    auto integer = [&](const char* path) { return std::get<std::int64_t>(values.at(path)); };
    auto text = [&](const char* path) { return std::get<std::string>(values.at(path)); };
    auto vec = [&](const char* path) { return std::get<Vec3>(values.at(path)); };

    Scene scene;
    scene.source = tree.source;
    scene.name = text("scene.name");
    scene.duration = number("scene.duration");

    scene.dem.dt = number("dem.dt");
    scene.dem.gravity = vec("dem.gravity");
    ParticleSet& particles = scene.dem.particles;
    particles.count = integer("dem.particles.count");
    particles.radius = number("dem.particles.radius");
    particles.density = number("dem.particles.density");
    particles.region = {vec("dem.particles.region.min"), vec("dem.particles.region.max")};
    particles.seed = static_cast<std::uint64_t>(integer("dem.particles.seed"));
    check_box(tree, "dem.particles.region", particles.region);

    if (section_present(tree, "gas")) {
        GasScene gas;
        gas.density = number("gas.density");
        gas.viscosity = number("gas.viscosity");
        gas.dt = number("gas.dt");
        const Int3 cells = std::get<Int3>(values.at("gas.grid.cells"));
        std::copy(cells.begin(), cells.end(), gas.grid.cells);
        gas.grid.box = {vec("gas.grid.min"), vec("gas.grid.max")};
        check_box(tree, "gas.grid", gas.grid.box);
        scene.gas = gas;
    }

    scene.coupling.interval = integer("coupling.interval");
    scene.coupling.order =
        text("coupling.order") == "parallel" ? CouplingOrder::parallel : CouplingOrder::serial;

    scene.output.particle_interval = integer("output.particle_interval");
    scene.output.field_interval = integer("output.field_interval");

    Nodes& nodes = scene.nodes;
    nodes.launch = text("nodes.launch") == "external" ? Launch::external : Launch::spawn;
    nodes.transport = text("nodes.transport") == "tcp" ? Transport::tcp : Transport::ipc;
    nodes.endpoint = text("nodes.endpoint");
    nodes.handshake_timeout = number("nodes.handshake_timeout");
    nodes.heartbeat_interval = number("nodes.heartbeat_interval");
    nodes.heartbeat_timeout = number("nodes.heartbeat_timeout");
    nodes.progress_timeout = number("nodes.progress_timeout");
    const std::string sums = text("nodes.checksum_arrays");
    nodes.checksum_arrays = sums == "auto"   ? AutoSwitch::automatic
                            : sums == "true" ? AutoSwitch::on
                                             : AutoSwitch::off;
    const std::string shm = text("nodes.shared_memory");
    nodes.shared_memory = shm == "auto"   ? AutoSwitch::automatic
                          : shm == "true" ? AutoSwitch::on
                                          : AutoSwitch::off;
    if (nodes.launch == Launch::external && nodes.endpoint.empty()) {
        // Point at the endpoint if it is written (empty), else at where 'external' is.
        Place place = tree.leaves.count("nodes.endpoint")
                          ? place_of(tree, "nodes.endpoint")
                          : place_of_pair(tree, "nodes.launch", "nodes.endpoint");
        fail(place, "nodes.endpoint",
             "required when nodes.launch is 'external' (where the coordinator binds)");
    }
    if (!(nodes.heartbeat_timeout > nodes.heartbeat_interval)) {
        fail(place_of_pair(tree, "nodes.heartbeat_timeout", "nodes.heartbeat_interval"),
             "nodes.heartbeat_timeout",
             format_number(nodes.heartbeat_timeout) + " s must exceed nodes.heartbeat_interval = " +
                 format_number(nodes.heartbeat_interval) + " s");
    }

    check_schedule(tree, scene);
    return scene;
}

}  // namespace

Scene load_scene_text(const std::string& text, const std::string& source,
                      const std::vector<std::string>& overrides) {
    Tree tree = parse_file(text, source);
    for (const std::string& override_text : overrides)
        apply_override(tree, override_text);
    return build_scene(tree);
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
