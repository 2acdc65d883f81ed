#pragma once
// The model options (common/core/model_options.hpp) <-> their protocol enums (scene.proto).
// to_proto is total; from_proto refuses UNSPECIFIED (a coordinator before protocol 1.4 sent
// the options as strings, which this build no longer reads) and any number this build does
// not know, naming the option, with core::InputError (the node reports it as its Error).
#include <cstddef>
#include <string>
#include <utility>

#include "common/core/check.hpp"
#include "common/core/model_options.hpp"
#include "granair/v1/scene.pb.h"

namespace granair::messaging {

namespace detail {

// Option's value whose protocol number is `wire` (the one entry of `pairs` holding it).
template <class Option, class Wire, std::size_t N>
Option option_from(Wire wire, const std::pair<Option, Wire> (&pairs)[N], const char* what) {
    for (const auto& [option, w] : pairs)
        if (w == wire) return option;
    throw core::InputError(std::string("the Setup names no known ") + what + " (protocol value " +
                           std::to_string(static_cast<int>(wire)) +
                           "): a coordinator of protocol 1.4 or later names every gas model "
                           "option");
}

template <class Option, class Wire, std::size_t N>
Wire option_to(Option option, const std::pair<Option, Wire> (&pairs)[N]) {
    for (const auto& [o, wire] : pairs)
        if (o == option) return wire;
    throw core::Error("no protocol value for the option '" +
                      std::string(core::option_name(option)) + "'");
}

inline constexpr std::pair<core::DragLaw, v1::DragLaw> kDragLaws[] = {
    {core::DragLaw::gidaspow, v1::GIDASPOW},
    {core::DragLaw::di_felice, v1::DI_FELICE},
    {core::DragLaw::gidaspow_blended, v1::GIDASPOW_BLENDED}};
inline constexpr std::pair<core::VoidFractionModel, v1::VoidFractionModel> kVoidFractionModels[] = {
    {core::VoidFractionModel::kernel, v1::KERNEL}, {core::VoidFractionModel::centre, v1::CENTRE}};
inline constexpr std::pair<core::ImmersedForcing, v1::ImmersedForcing> kImmersedForcings[] = {
    {core::ImmersedForcing::sharp, v1::SHARP}, {core::ImmersedForcing::blended, v1::BLENDED}};
inline constexpr std::pair<core::ContinuityForm, v1::ContinuityForm> kContinuityForms[] = {
    {core::ContinuityForm::void_fraction_rate, v1::VOID_FRACTION_RATE},
    {core::ContinuityForm::solids_flux, v1::SOLIDS_FLUX}};
inline constexpr std::pair<core::InletProfile, v1::GasBoundary::Profile> kInletProfiles[] = {
    {core::InletProfile::uniform, v1::GasBoundary::UNIFORM},
    {core::InletProfile::parabolic, v1::GasBoundary::PARABOLIC}};

}  // namespace detail

inline v1::DragLaw to_proto(core::DragLaw o) {
    return detail::option_to(o, detail::kDragLaws);
}
inline v1::VoidFractionModel to_proto(core::VoidFractionModel o) {
    return detail::option_to(o, detail::kVoidFractionModels);
}
inline v1::ImmersedForcing to_proto(core::ImmersedForcing o) {
    return detail::option_to(o, detail::kImmersedForcings);
}
inline v1::ContinuityForm to_proto(core::ContinuityForm o) {
    return detail::option_to(o, detail::kContinuityForms);
}
inline v1::GasBoundary::Profile to_proto(core::InletProfile o) {
    return detail::option_to(o, detail::kInletProfiles);
}

inline core::DragLaw from_proto(v1::DragLaw w) {
    return detail::option_from(w, detail::kDragLaws, "drag law (gas.drag)");
}
inline core::VoidFractionModel from_proto(v1::VoidFractionModel w) {
    return detail::option_from(w, detail::kVoidFractionModels,
                               "void fraction model (gas.void_fraction.model)");
}
inline core::ImmersedForcing from_proto(v1::ImmersedForcing w) {
    return detail::option_from(w, detail::kImmersedForcings,
                               "immersed forcing (gas.immersed_forcing)");
}
inline core::ContinuityForm from_proto(v1::ContinuityForm w) {
    return detail::option_from(w, detail::kContinuityForms, "continuity form (gas.continuity)");
}
// UNSPECIFIED is uniform: a face that is not an inlet has no profile.
inline core::InletProfile from_proto(v1::GasBoundary::Profile w) {
    if (w == v1::GasBoundary::PROFILE_UNSPECIFIED) return core::InletProfile::uniform;
    return detail::option_from(w, detail::kInletProfiles, "inlet profile (gas.boundaries)");
}

}  // namespace granair::messaging
