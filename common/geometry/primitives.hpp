#pragma once
// Primitive solids with their exact signed Euclidean distance (sdf.hpp: negative inside, metres).
// Each factory checks its arguments and throws core::Error with a message naming the bad value.
// "Solid" is the region phi < 0; gradients are unit outward normals, analytic everywhere.
#include "common/geometry/sdf.hpp"

namespace granair::geometry {

// Half-space behind a plane through `point` with outward normal n (normalized here; |n| > 0):
//   phi(x) = n.(x - point),   grad phi = n.
// Smooth everywhere; the solid is the side opposite to n.
Sdf plane(const Vec3& point, const Vec3& normal);

// Axis-aligned box, centre c, half extents h (all > 0). With p = x - c and q = |p| - h (per axis):
//   phi(x) = |max(q, 0)| + min(max_a q_a, 0)
// Outside this is the distance to the nearest face, edge or corner; inside, minus the distance
// to the nearest face. Gradient: outside, sign(p) * max(q, 0) / |max(q, 0)| (from the nearest
// surface point towards x, rounding the edges and corners of the level sets); inside and on the
// surface, sign(p_k) e_k for the axis k of the largest q_k. Not differentiable inside where two
// q_a tie (the medial planes) and on the surface at edges and corners: there the gradient is the
// normalized sum of the tied faces' normals (the bisector on an edge, the diagonal at a corner),
// with sign(0) = +1.
Sdf box(const Vec3& centre, const Vec3& half_extents);

// Sphere, centre c, radius R > 0:   phi(x) = |x - c| - R,   grad phi = (x - c) / |x - c|.
// Singular only at x = c, where gradient() returns +z.
Sdf sphere(const Vec3& centre, double radius);

// Finite solid cylinder: centre c, axis a (normalized here), radius R > 0, half length H > 0.
// With h = (x - c).a, rho = |x - c - h a| and d = (rho - R, |h| - H), the 2D box distance in the
// (rho, h) half-plane:
//   phi(x) = |max(d, 0)| + min(max(d_1, d_2), 0)
// exact everywhere, including the two rims (circles where mantle and end caps meet), where the
// outside gradient is (max(d_1, 0) e_rho + max(d_2, 0) sign(h) a) / |max(d, 0)|. Inside the
// gradient is e_rho if d_1 > d_2 (mantle nearest), sign(h) a if d_2 > d_1 (sign(0) = +1), and their
// normalized sum on a tie (on the rim itself, and inside on the cone equidistant from both).
// On the axis (rho = 0) e_rho is undefined; a fixed unit vector normal to a is used.
Sdf cylinder(const Vec3& centre, const Vec3& axis, double radius, double half_length);

}  // namespace granair::geometry
