#pragma once
// The model options a scene chooses among, one enum each, and the one table of their names.
//
// The names are the scene's words (gas.drag: di_felice); the scene schema lists them as the
// key's choices, the loader turns the word into the enum, and the protocol's model capability
// names are built from them ("drag_" + name, common/messaging/names.hpp). Past the scene loader
// only the enums travel: in config::Scene, on the wire as the protocol's own enums
// (scene.proto, mapped in common/messaging/model_options_proto.hpp) and in the physics.
#include <array>
#include <optional>
#include <string_view>
#include <vector>

namespace granair::core {

// gas.drag: the inter-phase momentum transfer coefficient beta of eq. (7).
enum class DragLaw {
    gidaspow,   // Ergun (eps <= 0.8) + Wen-Yu (eps > 0.8): eq. (8) (docs/references.md)
    di_felice,  // Di Felice (1994)
    // Ergun and Wen-Yu blended by the arctan weight of Huilin & Gidaspow (2003), continuous at
    // eps = 0.8 (cfd-node/physics/drag.hpp)
    gidaspow_blended,
};

// gas.void_fraction.model: how a particle's volume is shared among the gas cells.
enum class VoidFractionModel {
    centre,  // all of a particle's volume in the cell holding its centre
    kernel,  // smooth: separable tent kernel, half-width max(d, one cell) per axis
};

// gas.immersed_forcing: how immersed walls act on the gas (cfd-node/physics/gas_solver.hpp).
enum class ImmersedForcing { sharp, blended };

// gas.continuity: the d(eps)/dt of the gas continuity equation (gas_solver.hpp, "Continuity").
enum class ContinuityForm { void_fraction_rate, solids_flux };

// gas.boundaries.<face>.profile: the profile of an inlet's speed across its face.
enum class InletProfile { uniform, parabolic };

template <class Option>
struct OptionName {
    Option value;
    std::string_view name;
};

// OptionNames<Option>::all: every value of Option with its name, in the order the scene
// reference lists them.
template <class Option>
struct OptionNames;

template <>
struct OptionNames<DragLaw> {
    static constexpr std::array<OptionName<DragLaw>, 3> all{
        {{DragLaw::gidaspow, "gidaspow"},
         {DragLaw::di_felice, "di_felice"},
         {DragLaw::gidaspow_blended, "gidaspow_blended"}}};
};
template <>
struct OptionNames<VoidFractionModel> {
    static constexpr std::array<OptionName<VoidFractionModel>, 2> all{
        {{VoidFractionModel::kernel, "kernel"}, {VoidFractionModel::centre, "centre"}}};
};
template <>
struct OptionNames<ImmersedForcing> {
    static constexpr std::array<OptionName<ImmersedForcing>, 2> all{
        {{ImmersedForcing::sharp, "sharp"}, {ImmersedForcing::blended, "blended"}}};
};
template <>
struct OptionNames<ContinuityForm> {
    static constexpr std::array<OptionName<ContinuityForm>, 2> all{
        {{ContinuityForm::void_fraction_rate, "void_fraction"},
         {ContinuityForm::solids_flux, "solids_flux"}}};
};
template <>
struct OptionNames<InletProfile> {
    static constexpr std::array<OptionName<InletProfile>, 2> all{
        {{InletProfile::uniform, "uniform"}, {InletProfile::parabolic, "parabolic"}}};
};

// The scene's name of `value` ("di_felice").
template <class Option>
constexpr std::string_view option_name(Option value) {
    for (const auto& o : OptionNames<Option>::all)
        if (o.value == value) return o.name;
    return "?";  // unreachable: every enumerator is in its table (model_options_test)
}

// The value named `name`; nullopt for a name not in the table.
template <class Option>
constexpr std::optional<Option> parse_option(std::string_view name) {
    for (const auto& o : OptionNames<Option>::all)
        if (o.name == name) return o.value;
    return std::nullopt;
}

// Every name, in table order (the scene schema's choices). The views are of string literals.
template <class Option>
std::vector<std::string_view> option_names() {
    std::vector<std::string_view> names;
    for (const auto& o : OptionNames<Option>::all)
        names.push_back(o.name);
    return names;
}

}  // namespace granair::core
