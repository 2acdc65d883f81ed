#pragma once
// Probes: values computed by the coordinator from one particle state (a ParticleState message,
// exchange.proto) and recorded as time series in results.h5 (/series/<probe name>/) and, for
// the last sample, in summary.json. Pure functions: no I/O, no state.
//
// Input (ParticleArrays): the arrays as they arrive in a ParticleState, for N particles:
//   id N (-), position 3N (m, xyz per particle), velocity 3N (m/s), radius N (m);
// and for masses the scene's particle density rho (kg/m^3).
//
// A particle is inside a box when its centre is inside the closed box
// [min.x, max.x] x [min.y, max.y] x [min.z, max.z]: a centre exactly on a face counts as inside.
// The particle's extent (its radius) does not matter.
//
// Kinds (config::ProbeKind):
//   count_in_box          count = particles inside; mass = sum over them of rho 4/3 pi r^3 (kg).
//   mean_velocity_in_box  count = particles inside; mean_velocity = the NUMBER average of their
//                         velocities (each particle weighs 1, whatever its mass; m/s); an empty
//                         box gives count 0 and mean_velocity (0, 0, 0).
//   particle              position (m) and velocity (m/s) of the particle with the probe's
//                         particle_id; a state without that id throws core::Error naming the
//                         probe and the id.
//   gas_pressure_in_box   from the gas fields instead (evaluate_gas_probe): count = gas cells
//                         whose centres are inside; pressure = the mean of their pressure (Pa);
//                         a box holding no cell centre throws core::Error naming the probe.
// Cost: O(N) per probe per sample.
#include <cstdint>
#include <span>
#include <string>

#include "common/config/scene.hpp"
#include "common/core/grid.hpp"
#include "common/core/types.hpp"

namespace granair::coordinator {

using core::Vec3;

// Views of one particle state; the spans must agree (id.size() = radius.size() = N,
// position.size() = velocity.size() = 3N), else the functions throw core::Error.
struct ParticleArrays {
    std::span<const std::uint64_t> id;
    std::span<const double> position;  // m, xyz per particle
    std::span<const double> velocity;  // m/s, xyz per particle
    std::span<const double> radius;    // m
};

struct BoxCount {
    std::int64_t count = 0;
    double mass = 0;  // kg
};

struct BoxMeanVelocity {
    std::int64_t count = 0;
    Vec3 mean_velocity = Vec3::Zero();  // m/s, number average; zero when count == 0
};

struct ParticleSample {
    Vec3 position = Vec3::Zero();  // m
    Vec3 velocity = Vec3::Zero();  // m/s
};

// Whether a point lies in the closed box [min, max].
bool inside_box(const config::Box& box, const Vec3& point);

BoxCount count_in_box(const ParticleArrays& state, const config::Box& box, double density);
BoxMeanVelocity mean_velocity_in_box(const ParticleArrays& state, const config::Box& box);
// `probe` names the probe in the error when the id is absent.
ParticleSample particle_probe(const ParticleArrays& state, std::uint64_t id,
                              const std::string& probe);

// One sample of any probe: the fields of its kind are set, the others stay zero.
struct ProbeValue {
    config::ProbeKind kind = config::ProbeKind::count_in_box;
    std::int64_t count = 0;  // count_in_box, mean_velocity_in_box; gas_pressure_in_box: cells
    double mass = 0;         // count_in_box, kg
    double pressure = 0;     // gas_pressure_in_box, Pa
    Vec3 mean_velocity = Vec3::Zero();  // mean_velocity_in_box, m/s
    Vec3 position = Vec3::Zero();       // particle, m
    Vec3 velocity = Vec3::Zero();       // particle, m/s
};

ProbeValue evaluate_probe(const config::ProbeScene& probe, const ParticleArrays& state,
                          double density);

// "count_in_box", "mean_velocity_in_box", "particle".
const char* probe_kind_name(config::ProbeKind kind);

// gas_pressure_in_box on a gas field frame: grid, and pressure (one value per cell, Pa).
ProbeValue evaluate_gas_probe(const config::ProbeScene& probe, const core::GridShape& grid,
                              std::span<const double> pressure);

}  // namespace granair::coordinator
