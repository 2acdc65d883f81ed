"""python-dem-node's DEM step alone (python-node/granair_pynode/dem.py, no messaging): CPU time
per step for N spheres poured onto a plane wall, N = 1 to 2000 (bench/python_node.md).

    /usr/bin/python3 bench/python_node_steps.py [BUILD_DIR]     (default build/release)
"""
import os
import sys
import time

root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
build = sys.argv[1] if len(sys.argv) > 1 else os.path.join(root, "build", "release")
sys.path[:0] = [os.path.join(build, "python-node", "gen"), os.path.join(root, "python-node")]

from granair.v1 import session_pb2 as ses  # noqa: E402  (generated into the build tree)
from granair_pynode import dem  # noqa: E402

STEPS = 2000  # 0.1 s at dt = 5e-5 s: the spheres (1 mm, 1e-4..3e-2 m up) land on the floor
for n in (1, 10, 100, 300, 2000):
    st = ses.Setup()
    st.schedule.dem_dt_s = 5e-5
    d = st.dem
    d.gravity.z = -9.81
    ps = d.particles
    ps.count, ps.radius, ps.density = n, 1e-3, 2500
    ps.region.max.x = ps.region.max.y = ps.region.max.z = 0.03 if n <= 300 else 0.06
    ps.region.min.z = 1e-4
    for c in (d.particle_particle, d.particle_wall):
        c.stiffness, c.restitution, c.friction = 10, 0.5, 0.3
    floor = d.walls.add(name="floor", shape=1)
    floor.normal.z = 1
    model = dem.Dem(st)
    t0 = time.process_time()
    model.advance(STEPS, lambda done: None)
    cpu = time.process_time() - t0
    print("N = %4d: %6.0f us per step (CPU), %5.2f us per particle-step"
          % (n, 1e6 * cpu / STEPS, 1e6 * cpu / STEPS / n))
