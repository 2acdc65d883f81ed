// validation.hpp: a Document's values typed and checked against its Schema.
#include "common/config/validation.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <string>
#include <vector>

#include "common/config/suggestions.hpp"

namespace granair::config {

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

namespace {

std::string unit_suffix(const KeySpec& spec) {
    return spec.unit.empty() ? std::string() : " (" + std::string(spec.unit) + ")";
}

void check_range(const KeySpec& spec, const std::string& key, double value,
                 const std::string& written, const Place& place, const std::string& component) {
    if (spec.range.contains(value)) return;
    fail(place, key,
         component + written + " is out of range " + spec.range.to_string() + unit_suffix(spec) +
             (spec.range_why.empty() ? std::string() : ": " + std::string(spec.range_why)));
}

// `key` is the concrete path the messages name ("walls[2].radius" for spec "walls[].radius").
Value parse_value(const KeySpec& spec, const std::string& key, const YAML::Node& node,
                  const Place& place) {
    switch (spec.type) {
        case ValueType::number: {
            auto value = node.IsScalar() ? parse_number(node.Scalar()) : std::nullopt;
            if (!value) fail(place, key, "expected a number, got " + describe(node));
            check_range(spec, key, *value, node.Scalar(), place, "");
            return *value;
        }
        case ValueType::number_or_auto: {
            if (node.IsScalar() && node.Scalar() == "auto") return std::string("auto");
            auto value = node.IsScalar() ? parse_number(node.Scalar()) : std::nullopt;
            if (!value) fail(place, key, "expected a number or 'auto', got " + describe(node));
            check_range(spec, key, *value, node.Scalar(), place, "");
            return *value;
        }
        case ValueType::integer: {
            auto value = node.IsScalar() ? parse_integer(node.Scalar()) : std::nullopt;
            if (!value) fail(place, key, "expected an integer, got " + describe(node));
            check_range(spec, key, static_cast<double>(*value), node.Scalar(), place, "");
            return *value;
        }
        case ValueType::string: {
            if (!node.IsScalar()) fail(place, key, "expected a string, got " + describe(node));
            return node.Scalar();
        }
        case ValueType::choice: {
            std::string what =
                "expected one of " + quoted_list(spec.choices) + ", got " + describe(node);
            if (!node.IsScalar()) fail(place, key, what);
            const std::string& text = node.Scalar();
            if (std::find(spec.choices.begin(), spec.choices.end(), text) != spec.choices.end()) {
                return text;
            }
            std::vector<std::string> choices(spec.choices.begin(), spec.choices.end());
            if (auto suggestion = closest(text, choices)) {
                what += " (did you mean '" + *suggestion + "'?)";
            }
            fail(place, key, what);
        }
        case ValueType::vec3:
        case ValueType::int3: {
            bool integers = spec.type == ValueType::int3;
            std::string what = std::string("expected a list of 3 ") +
                               (integers ? "integers [i, j, k]" : "numbers [x, y, z]") + ", got ";
            if (!node.IsSequence() || node.size() != 3) fail(place, key, what + describe(node));
            core::Vec3 real = core::Vec3::Zero();
            Int3 whole{};
            for (std::size_t i = 0; i < 3; ++i) {
                const YAML::Node item = node[i];
                std::string component = std::string("component ") + kAxis[i] + " = ";
                if (integers) {
                    auto value = item.IsScalar() ? parse_integer(item.Scalar()) : std::nullopt;
                    if (!value) fail(place, key, what + describe(item) + " as " + kAxis[i]);
                    check_range(spec, key, static_cast<double>(*value), item.Scalar(), place,
                                component);
                    whole[i] = *value;
                } else {
                    auto value = item.IsScalar() ? parse_number(item.Scalar()) : std::nullopt;
                    if (!value) fail(place, key, what + describe(item) + " as " + kAxis[i]);
                    check_range(spec, key, *value, item.Scalar(), place, component);
                    real[static_cast<Eigen::Index>(i)] = *value;
                }
            }
            if (integers) return whole;
            return real;
        }
        case ValueType::interval: {
            const std::string what = "expected a list of 2 numbers [lo, hi], got ";
            if (!node.IsSequence() || node.size() != 2) fail(place, key, what + describe(node));
            Interval ends{};
            for (std::size_t i = 0; i < 2; ++i) {
                const YAML::Node item = node[i];
                auto value = item.IsScalar() ? parse_number(item.Scalar()) : std::nullopt;
                if (!value)
                    fail(place, key, what + describe(item) + (i == 0 ? " as lo" : " as hi"));
                check_range(spec, key, *value, item.Scalar(), place, i == 0 ? "lo = " : "hi = ");
                ends[i] = *value;
            }
            return ends;
        }
        case ValueType::string_list: {
            const std::string what = "expected a list of strings [a, b, ...], got ";
            if (!node.IsSequence()) fail(place, key, what + describe(node));
            Strings items;
            for (std::size_t i = 0; i < node.size(); ++i) {
                const YAML::Node item = node[i];
                if (!item.IsScalar())
                    fail(place, key, what + describe(item) + " as item " + std::to_string(i));
                items.push_back(item.Scalar());
            }
            return items;
        }
    }
    fail(place, key, "unsupported type");
}

// The names of the keys in the same section or item as `spec` that apply when its `when_key`
// is `which`: "centre, radius" for a sphere.
std::string conditional_names(const Schema& schema, const KeySpec& spec, const std::string& which) {
    const std::string parent = parent_of(spec.path);
    std::vector<std::string> names;
    for (const KeySpec& key : schema.keys()) {
        if (key.when_key != spec.when_key || parent_of(key.path) != parent) continue;
        if (std::find(key.when_values.begin(), key.when_values.end(), which) ==
            key.when_values.end()) {
            continue;
        }
        names.push_back(std::string(key.path.substr(parent.size() + 1)));
    }
    return names.empty() ? "none of these" : comma_list(names);
}

// Types key `path` (concrete) of schema key `spec` into `values`: as written, else its default,
// else (a required key) an error. A conditional key is typed after its `when_key` sibling.
void type_key(const Document& document, const KeySpec& spec, const std::string& path,
              Values& values, const DefaultOverrides& defaults) {
    const Document::Leaf* leaf = document.leaf(path);
    const bool written = leaf != nullptr;
    if (spec.conditional()) {
        const Schema& schema = document.schema();
        const std::string sibling = join(parent_of(path), std::string(spec.when_key));
        const Value* sibling_value = values.find(sibling);
        const std::string which = sibling_value ? std::get<std::string>(*sibling_value) : "";
        const bool applies = std::find(spec.when_values.begin(), spec.when_values.end(), which) !=
                             spec.when_values.end();
        const std::string when = std::string(spec.when_key) + " '" + which + "'";
        if (written && !applies) {
            fail(leaf->place, path,
                 "not used by " + when + " (it takes " + conditional_names(schema, spec, which) +
                     ")");
        }
        if (!written && applies) {
            fail(document.place_of(path), path,
                 "required key is missing (" + when + " needs " +
                     conditional_names(schema, spec, which) + ")");
        }
        if (!written) return;
    }
    if (written) {
        values.add(path, parse_value(spec, path, leaf->value, leaf->place));
    } else if (spec.required()) {
        const std::string enclosing = document.enclosing_section(path);
        fail(document.place_of(path), path,
             "required key is missing" +
                 (enclosing.empty()
                      ? std::string()
                      : std::string(is_item(enclosing) ? " (in item '" : " (in section '") +
                            enclosing + "')"));
    } else if (const auto preset = defaults.values.find(path); preset != defaults.values.end()) {
        values.add(path,
                   parse_value(spec, path, YAML::Load(preset->second), Place{defaults.place, 0}));
    } else {
        // Defaults come from the schema; a unit test checks that each one is valid.
        values.add(path, parse_value(spec, path, YAML::Load(std::string(*spec.default_yaml)),
                                     Place{"(default)", 0}));
    }
}

}  // namespace

Values validate(const Document& document, const DefaultOverrides& defaults) {
    const Schema& schema = document.schema();
    Values values;
    for (const KeySpec& spec : schema.keys()) {
        if (spec.path.find('[') != std::string_view::npos) continue;  // list items: below
        std::string path(spec.path);
        std::string top(top_section(path));
        const SectionSpec* section = schema.find_section(top);
        if (section && section->optional && !document.has_section(top)) continue;
        type_key(document, spec, path, values, defaults);
    }
    // Each list written (nested ones too: walls[0].motion), item by item, key by key in schema
    // order. Sorted paths put a list before the lists inside its items.
    for (const auto& [list, entry] : document.lists()) {
        const std::string prefix = *schema_path(list) + "[].";
        for (std::size_t i = 0; i < entry.count; ++i) {
            const std::string item = item_path(list, i);
            for (const KeySpec& spec : schema.keys()) {
                if (spec.path.substr(0, prefix.size()) != prefix) continue;
                const std::string rest(spec.path.substr(prefix.size()));
                if (rest.find('[') != std::string::npos) continue;  // a nested list's key
                type_key(document, spec, item + "." + rest, values, defaults);
            }
        }
    }
    return values;
}

}  // namespace granair::config
