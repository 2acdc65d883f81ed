#include "common/config/fidelity.hpp"

#include <array>
#include <string>

namespace granair::config {

namespace {

// The presets, from the trade study (bench/trade_study.md): `quick` takes the settings that
// cost the reference scenes little accuracy for their time, `reference` the finest each
// knob was swept at. The knobs a scene must choose by its physics (drag law, void-fraction
// model, cell size, coarse-grain ratio) are not in them.
constexpr std::array<FidelityKnob, 3> kKnobs{{
    // t_c/N with dem.dt: auto (a numeric dem.dt is the scene's own choice and stays).
    {"dem.steps_per_contact", "20", "50", "200"},
    {"gas.pressure_tolerance", "1e-6", "1e-10", "1e-12"},
    {"coupling.order", "parallel", "serial", "serial"},
}};

}  // namespace

std::span<const FidelityKnob> fidelity_knobs() {
    return kKnobs;
}

DefaultOverrides fidelity_defaults(std::string_view word) {
    DefaultOverrides out;
    std::string_view FidelityKnob::*which = nullptr;
    if (word == "quick") which = &FidelityKnob::quick;
    if (word == "design") which = &FidelityKnob::design;
    if (word == "reference") which = &FidelityKnob::reference;
    if (which == nullptr) return out;
    for (const FidelityKnob& k : kKnobs)
        out.values.emplace(std::string(k.key), std::string(k.*which));
    out.place = "(scene.fidelity: " + std::string(word) + ")";
    return out;
}

}  // namespace granair::config
