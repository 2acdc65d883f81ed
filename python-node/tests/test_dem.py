"""Unit tests of python-dem-node's DEM parts (python-node/granair_pynode/dem.py), each against an
independent reference: the pair search against testing every pair, a wall's displacement
against the integral of its knots worked out by hand, the lattice against the guide's rules.
Run by CTest (label unit) with the generated protocol modules on PYTHONPATH."""

import math
import unittest

import numpy as np

from granair.v1 import scene_pb2 as sc
from granair_pynode import dem


class CandidatePairs(unittest.TestCase):
    def test_equals_every_pair_closer_than_the_cutoff(self):
        rng = np.random.default_rng(3)
        # Dense, sparse, and one particle far out (cell keys of very different sizes).
        for n, size, cutoff in ((50, 1.0, 0.2), (500, 1.0, 0.05), (1500, 0.3, 0.01)):
            x = rng.uniform(0, size, size=(n, 3))
            x[0] = [1e6, -1e6, 5e5]
            i, j = dem.candidate_pairs(x, cutoff)
            d = np.linalg.norm(x[:, None] - x[None], axis=2)
            bi, bj = np.nonzero(np.triu(d < cutoff, k=1))
            found = list(zip(i.tolist(), j.tolist()))
            self.assertEqual(len(found), len(set(found)), "a pair listed twice")
            self.assertEqual(set(found), set(zip(bi.tolist(), bj.tolist())))
            self.assertGreater(len(found), 0)

    def test_fewer_than_two_particles_have_no_pairs(self):
        i, j = dem.candidate_pairs(np.zeros((1, 3)), 1.0)
        self.assertEqual(len(i), 0)


class VerletList(unittest.TestCase):
    def test_holds_every_touching_pair_while_particles_move(self):
        # 200 spheres of 1 mm packed at 2.2 mm spacing, moving in random directions at up to
        # 0.5 m/s with the block as a whole drifting at 2 m/s (the list must not be fooled by
        # the common motion), no gravity, soft contacts: at every step, the pairs the list
        # holds that touch must be every pair that touches (tested against every pair).
        from granair.v1 import session_pb2 as ses
        rng = np.random.default_rng(5)
        st = ses.Setup()
        st.schedule.dem_dt_s = 1e-5
        ps = st.dem.particles
        ps.count, ps.radius, ps.density = 200, 1e-3, 2500
        grid = np.stack(np.meshgrid(*[np.arange(6)] * 3, indexing="ij"), -1).reshape(-1, 3)[:200]
        ps.positions.extend((grid * 2.2e-3).ravel().tolist())
        for c in (st.dem.particle_particle, st.dem.particle_wall):
            c.stiffness, c.restitution, c.friction = 1.0, 0.5, 0.3
        model = dem.Dem(st)
        model.v = rng.uniform(-0.5, 0.5, size=(200, 3)) + np.array([2.0, 0, 0])
        touched = 0
        for _ in range(300):
            model.step(0.0)
            i, j = model.neighbours()
            d = model.x[i] - model.x[j]
            listed = {(a, b) for a, b, t in zip(i.tolist(), j.tolist(),
                      np.einsum("ij,ij->i", d, d) < (model.r[i] + model.r[j]) ** 2) if t}
            full = np.linalg.norm(model.x[:, None] - model.x[None], axis=2)
            bi, bj = np.nonzero(np.triu(full < model.r[:, None] + model.r[None, :], k=1))
            self.assertEqual(listed, set(zip(bi.tolist(), bj.tolist())))
            touched += len(listed)
        self.assertGreater(touched, 0, "no contact happened: the test tests nothing")


def knot(t, vz):
    k = sc.VelocityKnot(time_s=t)
    k.velocity.z = vz
    return k


class WallMotion(unittest.TestCase):
    def test_displacement_is_the_integral_of_the_knots(self):
        # v: 1 m/s until t = 1, rising linearly to 3 m/s at t = 2, then held. By hand:
        # s(0.5) = 0.5; s(1.5) = 1 + (1 * 0.5 + 2 * 0.25 / 2) = 1.75; s(2) = 1 + 2 = 3;
        # s(3) = 3 + 3 = 6. The first knot is after 0: it moves with 1 m/s from t = 0.
        m = dem.Motion([knot(1.0, 1.0), knot(2.0, 3.0)], "w")
        for t, s, v in ((0.0, 0.0, 1.0), (0.5, 0.5, 1.0), (1.5, 1.75, 2.0), (2.0, 3.0, 3.0),
                        (3.0, 6.0, 3.0)):
            self.assertAlmostEqual(m.displacement(t)[2], s, places=12, msg="t = %g" % t)
            self.assertAlmostEqual(m.velocity(t)[2], v, places=12, msg="t = %g" % t)

    def test_knot_times_must_increase(self):
        with self.assertRaises(dem.InputError):
            dem.Motion([knot(1.0, 0.0), knot(1.0, 1.0)], "w")


class LatticeFill(unittest.TestCase):
    def particle_set(self, count):
        ps = sc.ParticleSet(count=count, radius=1e-3, radius_max=1.5e-3, density=2500, seed=4)
        ps.region.max.x, ps.region.max.y, ps.region.max.z = 0.02, 0.01, 0.007
        return ps

    def test_spheres_stay_in_their_sites_inside_the_region(self):
        # The region 20 x 10 x 7 mm, r_max = 1.5 mm: the guide's spacing s = 2 r_max 1.05 =
        # 3.15 mm, floor(L / s) = 6, 3, 2 sites: 36, centred (margins (L - n s) / 2).
        ps = self.particle_set(36)
        rng = np.random.default_rng(1)
        radii = rng.uniform(1e-3, 1.5e-3, size=36)
        x = dem.lattice_fill(ps, radii, rng)
        s = 3.15e-3
        lo = 0.5 * (np.array([0.02, 0.01, 0.007]) - np.array([6, 3, 2]) * s)
        for p in range(36):
            site = lo + s * np.array([p % 6 + 0.5, (p // 6) % 3 + 0.5, p // 18 + 0.5])
            # Inside its site cube (round-off of ~1e-18 m aside).
            self.assertTrue(np.all(np.abs(x[p] - site) <= 0.5 * s - radii[p] + 1e-15), p)
        d = np.linalg.norm(x[:, None] - x[None], axis=2) + np.eye(36)
        self.assertTrue(np.all(d > radii[:, None] + radii[None, :]), "two spheres overlap")

    def test_more_particles_than_sites_are_refused_naming_the_capacity(self):
        ps = self.particle_set(37)
        with self.assertRaises(dem.InputError) as e:
            dem.lattice_fill(ps, np.full(37, 1e-3), np.random.default_rng(1))
        self.assertIn("at most 36 particles", str(e.exception))


class PlaneWalls(unittest.TestCase):
    def test_other_shapes_are_refused_naming_the_wall(self):
        w = sc.Wall(name="drum", shape=sc.Wall.CYLINDER)
        with self.assertRaises(dem.InputError) as e:
            dem.PlaneWall(w)
        self.assertIn("wall 'drum' is a cylinder", str(e.exception))

    def test_normal_is_normalised_and_inverted(self):
        w = sc.Wall(name="lid", shape=sc.Wall.PLANE, inverted=True)
        w.normal.z = 2.0
        self.assertTrue(np.allclose(dem.PlaneWall(w).normal, [0, 0, -1], atol=0, rtol=0))
        self.assertEqual(math.hypot(*dem.PlaneWall(w).normal), 1.0)


if __name__ == "__main__":
    unittest.main()
