// liggghts-node's mapping of the scene (deck.hpp), checked against the geometry of the shapes
// (closed surfaces, their enclosed volume by the divergence theorem, areas of plane sections) and
// against the restitution of a linear damped oscillator, e = exp(-pi zeta / sqrt(1 - zeta^2))
// with zeta = gamma / (2 sqrt(m k)), the textbook solution of m x'' + gamma x' + k x = 0, written
// out here rather than taken from dem-node.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <iterator>
#include <map>
#include <numbers>
#include <sstream>

#include "common/core/check.hpp"
#include "liggghts-node/deck.hpp"

namespace granair::lig {
namespace {

constexpr double kPi = std::numbers::pi;

v1::Vec3 vec(double x, double y, double z) {
    v1::Vec3 v;
    v.set_x(x);
    v.set_y(y);
    v.set_z(z);
    return v;
}

// Volume enclosed by a closed triangle surface, |sum over faces of a . (b x c)| / 6.
double enclosed_volume(const std::vector<Triangle>& t) {
    double v = 0;
    for (const Triangle& f : t)
        v += f.a.dot(f.b.cross(f.c));
    return std::abs(v) / 6;
}

double area(const std::vector<Triangle>& t) {
    double a = 0;
    for (const Triangle& f : t)
        a += 0.5 * (f.b - f.a).cross(f.c - f.a).norm();
    return a;
}

// Every edge of a closed, consistently oriented surface is used once in each direction.
bool closed_and_oriented(const std::vector<Triangle>& t) {
    auto key = [](const Vec3& p) {
        return std::array<long long, 3>{std::llround(p.x() * 1e12), std::llround(p.y() * 1e12),
                                        std::llround(p.z() * 1e12)};
    };
    std::map<std::pair<std::array<long long, 3>, std::array<long long, 3>>, int> edges;
    for (const Triangle& f : t) {
        const Vec3* v[3] = {&f.a, &f.b, &f.c};
        for (int k = 0; k < 3; ++k)
            ++edges[{key(*v[k]), key(*v[(k + 1) % 3])}];
    }
    for (const auto& [e, n] : edges) {
        if (n != 1) return false;
        const auto back = edges.find({e.second, e.first});
        if (back == edges.end() || back->second != 1) return false;
    }
    return true;
}

const Aabb kDomain{Vec3(-1, -1, -1), Vec3(2, 2, 2)};

TEST(LiggghtsWalls, BoxMeshIsTheClosedSurfaceOfTheBox) {
    v1::Wall w;
    w.set_name("box");
    w.set_shape(v1::Wall::BOX);
    *w.mutable_centre() = vec(0.5, 0.2, 0.1);
    *w.mutable_half_extents() = vec(0.5, 0.1, 0.3);
    const auto t = wall_triangles(w, kDomain);
    ASSERT_EQ(t.size(), 12u);
    EXPECT_TRUE(closed_and_oriented(t));
    // Exact: the triangles are the faces split in two (round-off only).
    EXPECT_NEAR(enclosed_volume(t), 1.0 * 0.2 * 0.6, 1e-15);
    EXPECT_NEAR(area(t), 2 * (1.0 * 0.2 + 1.0 * 0.6 + 0.2 * 0.6), 1e-14);
    // Every vertex on the box's surface: on one face plane, inside the others.
    for (const Triangle& f : t)
        for (const Vec3* p : {&f.a, &f.b, &f.c}) {
            const Vec3 d = (*p - Vec3(0.5, 0.2, 0.1)).cwiseAbs() - Vec3(0.5, 0.1, 0.3);
            EXPECT_NEAR(d.maxCoeff(), 0.0, 1e-15);
        }
}

TEST(LiggghtsWalls, CylinderMeshHoldsTheCylindersVolume) {
    v1::Wall w;
    w.set_name("can");
    w.set_shape(v1::Wall::CYLINDER);
    *w.mutable_centre() = vec(0.1, 0.2, 0.3);
    *w.mutable_axis() = vec(1, 1, 0);  // normalised by the mesher
    w.set_radius(0.05);
    w.set_half_length(0.2);
    for (int segments : {16, 64}) {
        const auto t = wall_triangles(w, kDomain, segments);
        EXPECT_TRUE(closed_and_oriented(t));
        // The polygon's vertex radius is chosen so that its area is pi R^2 (deck.hpp): the
        // volume is the cylinder's to round-off (1e-12 relative).
        EXPECT_NEAR(enclosed_volume(t) / (kPi * 0.05 * 0.05 * 0.4), 1.0, 1e-12) << segments;
        // And every vertex lies at the polygon radius from the axis, within the caps.
        const double r_poly = 0.05 * std::sqrt((2 * kPi / segments) / std::sin(2 * kPi / segments));
        const Vec3 a = Vec3(1, 1, 0).normalized();
        for (const Triangle& f : t)
            for (const Vec3* p : {&f.a, &f.b, &f.c}) {
                const Vec3 d = *p - Vec3(0.1, 0.2, 0.3);
                const double along = d.dot(a), across = (d - along * a).norm();
                EXPECT_LE(std::abs(along), 0.2 + 1e-15);
                if (across > 1e-12) {  // all but the caps' centres
                    EXPECT_NEAR(across, r_poly, 1e-15);
                }
            }
    }
}

TEST(LiggghtsWalls, SphereMeshIsClosedAndConvergesToTheSphere) {
    v1::Wall w;
    w.set_name("ball");
    w.set_shape(v1::Wall::SPHERE);
    *w.mutable_centre() = vec(0, 0, 0);
    w.set_radius(0.1);
    double previous_error = 1;
    for (int level : {1, 2, 3}) {
        const auto t = wall_triangles(w, kDomain, 64, level);
        EXPECT_EQ(t.size(), 20u << (2 * level));
        EXPECT_TRUE(closed_and_oriented(t));
        for (const Triangle& f : t)
            EXPECT_NEAR(f.a.norm(), 0.1, 1e-15);
        // An inscribed polyhedron: below the sphere's volume, the shortfall falling about 4x per
        // subdivision (second order in the edge length).
        const double error = 1 - enclosed_volume(t) / (4.0 / 3 * kPi * 1e-3);
        EXPECT_GT(error, 0);
        EXPECT_LT(error, previous_error / 3.5) << level;
        previous_error = error;
    }
    EXPECT_LT(previous_error, 0.01);  // level 3: within 1 % of the sphere's volume
}

TEST(LiggghtsWalls, PlaneMeshIsThePlanesSectionOfTheDomain) {
    v1::Wall w;
    w.set_name("floor");
    w.set_shape(v1::Wall::PLANE);
    *w.mutable_point() = vec(0, 0, 0.25);
    *w.mutable_normal() = vec(0, 0, 1);
    const Aabb box{Vec3(0, 0, 0), Vec3(1, 2, 1)};
    auto t = wall_triangles(w, box);
    EXPECT_NEAR(area(t), 2.0, 1e-14);  // the 1 x 2 section at z = 0.25
    for (const Triangle& f : t)
        for (const Vec3* p : {&f.a, &f.b, &f.c})
            EXPECT_NEAR(p->z(), 0.25, 1e-15);
    // x + z = 1: in the x-z section (the unit square) the diagonal of length sqrt(2), times the
    // box's 2 in y.
    *w.mutable_point() = vec(0.5, 1, 0.5);
    *w.mutable_normal() = vec(1, 0, 1);
    t = wall_triangles(w, box);
    EXPECT_NEAR(area(t), std::sqrt(2.0) * 2, 1e-13);
    // A plane that misses the domain is refused, naming the wall.
    *w.mutable_point() = vec(0, 0, 5);
    *w.mutable_normal() = vec(0, 0, 1);
    try {
        wall_triangles(w, box);
        FAIL() << "a plane outside the domain was meshed";
    } catch (const core::InputError& e) {
        EXPECT_NE(std::string(e.what()).find("wall 'floor'"), std::string::npos) << e.what();
    }
}

// The restitution of the linear spring-dashpot with LIGGGHTS' absolute gamma_n at m_eff.
double oscillator_restitution(double k, double m, double gamma) {
    const double zeta = gamma / (2 * std::sqrt(m * k));
    return std::exp(-kPi * zeta / std::sqrt(1 - zeta * zeta));
}

TEST(LiggghtsContact, DampingGivesTheScenesRestitutionAtEveryMass) {
    v1::ContactPairing c;
    c.set_stiffness(200);
    c.set_friction(0.4);
    for (double e : {0.1, 0.5, 0.9, 1.0})
        for (double m : {1e-9, 3e-6, 2.0}) {
            c.set_restitution(e);
            const PairCoefficients p = pair_coefficients(c, m, "particle-particle");
            EXPECT_NEAR(oscillator_restitution(200, m, p.gamma_n), e, 1e-12) << e << " " << m;
            EXPECT_DOUBLE_EQ(p.k_n, 200);
            EXPECT_DOUBLE_EQ(p.k_t, 200 * 2.0 / 7.0);  // the default, k_t = 2/7 k_n
            // The tangential dashpot damps the contact point's motion (mass 2/7 m_eff) with the
            // same ratio, so the same e.
            EXPECT_NEAR(oscillator_restitution(p.k_t, 2.0 / 7.0 * m, p.gamma_t), e, 1e-12);
            EXPECT_DOUBLE_EQ(p.friction, 0.4);
        }
    c.set_tangential_stiffness(30);
    EXPECT_DOUBLE_EQ(pair_coefficients(c, 1, "x").k_t, 30);
    c.set_restitution(0);  // dem-node refuses e = 0; so does the mapping, naming the pairing
    try {
        pair_coefficients(c, 1, "particle-wall");
        FAIL() << "e = 0 was accepted";
    } catch (const core::InputError& e) {
        EXPECT_NE(std::string(e.what()).find("particle-wall"), std::string::npos) << e.what();
    }
}

TEST(LiggghtsContact, RadiiAreBinnedIntoTypesOfTheirMass) {
    const TypeTable mono = type_table(1e-3, 1e-3, 2500);
    EXPECT_EQ(mono.particle_types(), 1);
    EXPECT_EQ(mono.wall_type(), 2);
    EXPECT_EQ(mono.type_of(1e-3), 1);
    EXPECT_NEAR(mono.mass(1), 2500 * 4.0 / 3 * kPi * 1e-9, 1e-20);
    const TypeTable poly = type_table(1e-3, 2e-3, 2500, 4);
    EXPECT_EQ(poly.particle_types(), 4);
    EXPECT_EQ(poly.wall_type(), 5);
    EXPECT_EQ(poly.type_of(1e-3), 1);
    EXPECT_EQ(poly.type_of(1.26e-3), 2);
    EXPECT_EQ(poly.type_of(2e-3), 4);  // the upper end belongs to the last bin
    EXPECT_NEAR(poly.radius[0], 1.125e-3, 1e-15);
    // The pair matrix: 5 x 5 entries per property, particle pairs with the two types' m_eff.
    v1::ContactPairing pp, pw;
    pp.set_stiffness(100);
    pp.set_restitution(0.5);
    pw.set_stiffness(300);
    pw.set_restitution(0.7);
    const auto cmds = contact_commands(poly, pp, pw);
    ASSERT_GE(cmds.size(), 5u);
    std::istringstream kn(cmds[0]);
    std::vector<std::string> words{std::istream_iterator<std::string>(kn), {}};
    // fix ID all property/global NAME peratomtypepair N, then the N x N values
    ASSERT_EQ(words.size(), 7u + 25u);
    EXPECT_EQ(words[4], "kn");
    EXPECT_EQ(std::stod(words[7]), 100);       // types 1-1
    EXPECT_EQ(std::stod(words[7 + 4]), 300);   // type 1 - wall
    EXPECT_EQ(std::stod(words[7 + 24]), 300);  // wall - wall (never in contact)
    std::istringstream gn(cmds[2]);
    std::vector<std::string> g{std::istream_iterator<std::string>(gn), {}};
    const double m1 = poly.mass(1), m2 = poly.mass(2);
    EXPECT_NEAR(oscillator_restitution(100, m1 * m2 / (m1 + m2), std::stod(g[7 + 1])), 0.5, 1e-12);
    EXPECT_NEAR(oscillator_restitution(300, m2, std::stod(g[7 + 5 + 4])), 0.7, 1e-12);
}

TEST(LiggghtsFiles, OnlyPlainFileNamesAreAccepted) {
    for (const char* ok : {"in.liggghts", "mesh.stl", "a b.txt", "..x"})
        EXPECT_NO_THROW(check_file_name(ok)) << ok;
    for (const char* bad : {"", ".", "..", "../x", "a/b", "/etc/passwd", "-in"})
        EXPECT_THROW(check_file_name(bad), core::InputError) << bad;
    EXPECT_THROW(check_file_name(std::string(256, 'a')), core::InputError);
    EXPECT_THROW(check_file_name(std::string("a\0b", 3)), core::InputError);
}

}  // namespace
}  // namespace granair::lig
