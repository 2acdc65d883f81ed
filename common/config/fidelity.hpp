#pragma once
// scene.fidelity: one word that picks the knobs a scene leaves out (docs/scene.md, "Presets";
// the values from bench/trade_study.md). A key the scene writes, or a --set, overrides its
// preset value; `design` is the schema's defaults, so a scene without the key runs as before.
#include <span>
#include <string_view>

#include "common/config/validation.hpp"

namespace granair::config {

// One knob of the presets: its key and its value (YAML text) under each.
struct FidelityKnob {
    std::string_view key;
    std::string_view quick, design, reference;
};

std::span<const FidelityKnob> fidelity_knobs();

// The preset `word` names ("quick", "design", "reference") as defaults for validate(), placed
// at "(scene.fidelity: WORD)"; nothing for another word (validation then refuses it by name).
DefaultOverrides fidelity_defaults(std::string_view word);

}  // namespace granair::config
