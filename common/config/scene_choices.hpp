#pragma once
// The words of the scene's own enums (scene.hpp), one table each, in the form of the model
// options' tables (core::OptionNames, common/core/model_options.hpp): the scene schema lists a
// table's names as its key's choices, in table order (the reference's), and the builder turns
// the word into the enum by the same table (Values::choice), so the two cannot drift apart.
// Also the names of the gas domain's faces.
//   dem.fluid_force          FluidForce        output.probes[].kind      ProbeKind
//   dem.load_balance         LoadBalance       nodes.launch              Launch
//   dem.thread_team          ThreadTeam
//   walls[].shape            WallShape         nodes.transport           Transport
//   walls[].op               CsgOp
//   gas.boundaries.*.type    GasBoundaryType   nodes.checksum_arrays,
//   coupling.order           CouplingOrder       nodes.shared_memory     AutoSwitch
//   coupling.feedback        Feedback
//   scene.on_lost_particles  OnLostParticles
//   scene.fidelity           Fidelity
#include <array>

#include "common/config/scene.hpp"
#include "common/core/model_options.hpp"

namespace granair::config {

// The faces of the gas domain, gas.boundaries.<face>, in the order of GasScene::boundaries.
inline constexpr std::array<const char*, 6> kGasFaces = {"x_min", "x_max", "y_min",
                                                         "y_max", "z_min", "z_max"};

}  // namespace granair::config

namespace granair::core {

template <>
struct OptionNames<config::OnLostParticles> {
    static constexpr std::array<OptionName<config::OnLostParticles>, 2> all{
        {{config::OnLostParticles::warn, "warn"}, {config::OnLostParticles::fail, "fail"}}};
};
template <>
struct OptionNames<config::Fidelity> {
    static constexpr std::array<OptionName<config::Fidelity>, 3> all{
        {{config::Fidelity::quick, "quick"},
         {config::Fidelity::design, "design"},
         {config::Fidelity::reference, "reference"}}};
};
template <>
struct OptionNames<config::FluidForce> {
    static constexpr std::array<OptionName<config::FluidForce>, 2> all{
        {{config::FluidForce::per_substep, "per_substep"}, {config::FluidForce::fixed, "fixed"}}};
};
template <>
struct OptionNames<config::Dashpot> {
    static constexpr std::array<OptionName<config::Dashpot>, 2> all{
        {{config::Dashpot::half_step, "half_step"}, {config::Dashpot::implicit, "implicit"}}};
};
template <>
struct OptionNames<config::LoadBalance> {
    static constexpr std::array<OptionName<config::LoadBalance>, 2> all{
        {{config::LoadBalance::speed, "speed"}, {config::LoadBalance::work, "work"}}};
};
template <>
struct OptionNames<config::ThreadTeam> {
    static constexpr std::array<OptionName<config::ThreadTeam>, 2> all{
        {{config::ThreadTeam::adaptive, "adaptive"}, {config::ThreadTeam::fixed, "fixed"}}};
};
template <>
struct OptionNames<config::WallShape> {
    static constexpr std::array<OptionName<config::WallShape>, 5> all{
        {{config::WallShape::plane, "plane"},
         {config::WallShape::box, "box"},
         {config::WallShape::cylinder, "cylinder"},
         {config::WallShape::sphere, "sphere"},
         {config::WallShape::csg, "csg"}}};
};
template <>
struct OptionNames<config::CsgOp> {
    static constexpr std::array<OptionName<config::CsgOp>, 3> all{
        {{config::CsgOp::union_of, "union"},
         {config::CsgOp::intersection, "intersection"},
         {config::CsgOp::difference, "difference"}}};
};
template <>
struct OptionNames<config::GasBoundaryType> {
    static constexpr std::array<OptionName<config::GasBoundaryType>, 4> all{
        {{config::GasBoundaryType::wall, "wall"},
         {config::GasBoundaryType::inlet, "inlet"},
         {config::GasBoundaryType::outlet, "outlet"},
         {config::GasBoundaryType::periodic, "periodic"}}};
};
template <>
struct OptionNames<config::CouplingOrder> {
    static constexpr std::array<OptionName<config::CouplingOrder>, 2> all{
        {{config::CouplingOrder::serial, "serial"}, {config::CouplingOrder::parallel, "parallel"}}};
};
template <>
struct OptionNames<config::Feedback> {
    static constexpr std::array<OptionName<config::Feedback>, 2> all{
        {{config::Feedback::two_way, "two_way"}, {config::Feedback::one_way, "one_way"}}};
};
template <>
struct OptionNames<config::ProbeKind> {
    static constexpr std::array<OptionName<config::ProbeKind>, 4> all{
        {{config::ProbeKind::count_in_box, "count_in_box"},
         {config::ProbeKind::mean_velocity_in_box, "mean_velocity_in_box"},
         {config::ProbeKind::particle, "particle"},
         {config::ProbeKind::gas_pressure_in_box, "gas_pressure_in_box"}}};
};
template <>
struct OptionNames<config::Launch> {
    static constexpr std::array<OptionName<config::Launch>, 2> all{
        {{config::Launch::spawn, "spawn"}, {config::Launch::external, "external"}}};
};
template <>
struct OptionNames<config::Transport> {
    static constexpr std::array<OptionName<config::Transport>, 2> all{
        {{config::Transport::ipc, "ipc"}, {config::Transport::tcp, "tcp"}}};
};
template <>
struct OptionNames<config::AutoSwitch> {
    static constexpr std::array<OptionName<config::AutoSwitch>, 3> all{
        {{config::AutoSwitch::automatic, "auto"},
         {config::AutoSwitch::on, "true"},
         {config::AutoSwitch::off, "false"}}};
};

}  // namespace granair::core
