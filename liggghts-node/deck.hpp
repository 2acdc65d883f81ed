#pragma once
// How granair's DemScene maps onto LIGGGHTS 3.8 (docs/liggghts-node.md): the contact law's
// coefficients, the walls as triangle meshes, the walls' motion as equal-style variables, and the
// node's own files. Plain C++ (no LIGGGHTS, no MPI), so that the mapping is unit-tested alone.
#include <cstdint>
#include <string>
#include <vector>

#include "common/core/types.hpp"
#include "granair/v1/scene.pb.h"

namespace granair::lig {

using core::Vec3;

struct Aabb {
    Vec3 min = Vec3::Zero();
    Vec3 max = Vec3::Zero();
};

struct Triangle {
    Vec3 a, b, c;
};

// The surface of a wall as triangles (LIGGGHTS' fix mesh/surface reads them as an STL file):
//   PLANE: the plane cut by `domain` (the convex polygon where it crosses the box), as a fan;
//   BOX: its 12 faces' triangles (2 per face);
//   CYLINDER: `segments` sides and two capping fans;
//   SPHERE: an icosahedron subdivided `subdivisions` times, vertices on the sphere.
// Curved surfaces are polygons whose vertices lie at radius R' = R sqrt(theta / sin theta)
// (theta = 2 pi / segments): the polygon then has the circle's area, so that a container holds
// the volume the scene says (its faces lie within R (theta^2 / 12) of the true surface:
// 8e-4 R at 64 segments). A sphere's vertices lie on it (the faces within R / 2 (edge / 2R)^2).
// A mesh wall is two-sided in LIGGGHTS: `inverted` changes nothing. Throws core::InputError
// naming the wall for a shape LIGGGHTS cannot mesh (a plane that misses the domain).
std::vector<Triangle> wall_triangles(const v1::Wall& wall, const Aabb& domain, int segments = 64,
                                     int subdivisions = 3);

// An ASCII STL solid of the triangles (normals from the vertex order).
std::string stl_text(const std::vector<Triangle>& triangles, const std::string& name);

// One pairing's coefficients for `pair_style gran model hooke/stiffness tangential history
// absolute_damping on` between bodies of effective mass m_eff (kg): the force dem-node computes,
// F_n = k_n delta - gamma_n v_n, F_t = -k_t xi - gamma_t v_t, with dem-node's damping
// (contact_model.cpp): gamma_n = 2 zeta sqrt(m_eff k_n), gamma_t = 2 zeta sqrt(2/7 m_eff k_t),
// zeta = -ln e / sqrt(pi^2 + ln^2 e); k_t = tangential_stiffness, or 2/7 k_n when it is 0.
struct PairCoefficients {
    double k_n = 0, k_t = 0, gamma_n = 0, gamma_t = 0, friction = 0;
};
// Throws core::InputError naming `pairing` for values dem-node refuses too.
PairCoefficients pair_coefficients(const v1::ContactPairing& pairing, double m_eff,
                                   const char* what);

// Particle types: LIGGGHTS' damping is per pair of atom types, and gamma depends on the masses, so
// the radii are binned into types of equal width in radius (one type for a monodisperse scene);
// each type has the mass of its middle radius. The walls are the last type.
struct TypeTable {
    std::vector<double> radius;  // per particle type (1-based in LIGGGHTS: type k+1 is radius[k])
    double density = 0;
    int particle_types() const { return static_cast<int>(radius.size()); }
    int wall_type() const { return particle_types() + 1; }
    int type_of(double r) const;  // 1-based
    double mass(int type) const;  // kg; type 1..particle_types()
    double lo = 0, width = 0;     // bins: [lo + k width, lo + (k+1) width)
};
// Up to `max_types` bins for radii in [r_min, r_max] (one bin when r_max <= r_min (1 + 1e-12)).
TypeTable type_table(double r_min, double r_max, double density, int max_types = 8);

// The fix property/global commands and the pair style for the table's types: particle pairs
// get `particle_particle` with the two types' m_eff, particle-wall pairs `particle_wall` with the
// particle type's mass (a wall's mass is infinite), wall-wall pairs (never in contact) the
// particle-wall values.
std::vector<std::string> contact_commands(const TypeTable& types, const v1::ContactPairing& pp,
                                          const v1::ContactPairing& pw);

// An equal-style LIGGGHTS expression of one component of a wall's knot velocity, granair's
// piecewise-linear v(t) (common/geometry/motion.hpp), evaluated at the middle of the step that
// LIGGGHTS is in when fix move/mesh reads it: t = (step - step0 - 1/2) dt, where step0 is
// LIGGGHTS' step at granair's tick 0 (after the settle). Over a step within one linear piece
// that is the step's exact mean velocity, so the wall moves by the exact integral.
std::string velocity_expression(const v1::Wall& wall, int component, std::int64_t step0, double dt);

// Throws core::InputError unless `name` is a plain file name (not empty, no '/', not "." or
// "..", no NUL, no leading '-', at most 255 bytes): the node writes it into its temp dir only.
void check_file_name(const std::string& name);

// Formats a double for a LIGGGHTS command so that it reads back bit for bit (%.17g).
std::string num(double value);

}  // namespace granair::lig
