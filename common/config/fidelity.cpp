#include "common/config/fidelity.hpp"

#include <array>
#include <optional>
#include <string>

#include "common/config/scene_choices.hpp"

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
    const std::optional<Fidelity> preset = core::parse_option<Fidelity>(word);  // the words
    if (!preset) return out;                                                    // of the schema
    for (const FidelityKnob& k : kKnobs) {
        const std::string_view value = *preset == Fidelity::quick    ? k.quick
                                       : *preset == Fidelity::design ? k.design
                                                                     : k.reference;
        out.values.emplace(std::string(k.key), std::string(value));
    }
    out.place = "(scene.fidelity: " + std::string(word) + ")";
    return out;
}

}  // namespace granair::config
