# Load scene (bench/load_exchange.md): 1e6 particles sent over the wire every coupling interval,
# for 1000 intervals, at the least compute that still moves every array. The DEM sends its
# ParticleState (id, position, velocity, angular velocity, radius, force: 1e6 rows, 88 MB)
# to the coordinator every interval, because a probe is due every interval. The particles sit
# at rest on the start lattice (no gravity, each inside its own lattice cube: no overlap, so no
# contact force, and with the neighbour skin the neighbour list is built once), in vacuum: a
# coupled run at 1e6 particles costs seconds of CFD per interval on the 2-core VM
# (bench/load_exchange.md).
scene:
  name: load_exchange
  duration: 0.01          # s: 1000 ticks of dem.dt

dem:
  dt: 1.0e-5              # s; the contact below allows 2.5e-5 (tests/system/scenes/free_fall_air.yaml)
  gravity: [0, 0, 0]
  threads: 1
  neighbor_skin: 1.0e-4   # m: nothing moves, so the first neighbour list serves every step
  contact:
    particle_particle: {stiffness: 0.025, restitution: 0.9, friction: 0.3}
    particle_wall: {stiffness: 0.025, restitution: 0.8, friction: 0.4}
  particles:
    count: 1000000
    radius: 5.0e-5        # m
    density: 2500         # kg/m^3
    region:               # about 1.2 layers of the lattice
      min: [0.0, 0.0, 0.0]
      max: [0.1, 0.1, 0.1]
    seed: 1

coupling:
  interval: 1             # one DEM step per interval: 1000 intervals

output:
  particle_interval: 0    # no particle frames: results.h5 stays small
  probe_interval: 1       # a probe every tick: the ParticleState comes every interval
  probes:
    - {name: cloud, kind: count_in_box, min: [-1, -1, -1], max: [1, 1, 1]}
