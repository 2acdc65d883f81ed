#pragma once
// Validation: the values of a Document against its Schema (document.hpp, schema.hpp), typed
// into Values (values.hpp). Generic: every rule comes from the schema table.
//
// For each key of the schema that applies (the keys of an optional top-level section only when
// the section is present; item keys once per item of each list present), in this order: the
// keys outside lists in schema order, then each list present by sorted path (a list before the
// lists in its items), item by item, key by key in schema order. The first error in that order
// is the one reported:
//   - written: parsed as its type (a number is finite; an integer is whole, written 100 or 1e6,
//     within +-2^53 when written as a real; a choice is one of its words, else with the closest
//     as a suggestion), and every component checked against the range;
//   - not written: its default (from `defaults` where it names the key, else the schema's), or
//     "required key is missing" naming the enclosing section or item that is present;
//   - conditional (KeySpec::when_key): required where its sibling choice is one of when_values,
//     refused where it is not, naming the keys that choice takes.
// Every error is a core::InputError "<where>: <key>: <what>", <where> being where the value was
// written (document.hpp), and <key> the concrete path ("walls[2].radius").
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>

#include "common/config/document.hpp"
#include "common/config/values.hpp"

namespace granair::config {

// Defaults that replace the schema's for keys not written (a preset of the scene's, e.g.
// scene.fidelity): key path -> the value as YAML text, typed and range-checked as if written,
// an error placed at `place`.
struct DefaultOverrides {
    std::map<std::string, std::string> values;
    std::string place;  // e.g. "(scene.fidelity: quick)"
};

Values validate(const Document& document, const DefaultOverrides& defaults = {});

// A finite real, the whole text ("1e-5", "+3"; not "1e400", "nan", "0x1p3" or " 1"), or nullopt.
std::optional<double> parse_number(std::string_view text);
// A whole number, written "100", "-3" or "1e6"; within +-2^53 when written as a real.
std::optional<std::int64_t> parse_integer(std::string_view text);

}  // namespace granair::config
