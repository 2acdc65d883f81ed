# The default scene without gas: the same powder in vacuum. No cfd-node is started.
# Every key is documented in docs/scene.md (`coordinator --scene-reference`).
scene:
  name: die_filling_vacuum
  duration: 0.02          # s of simulated time

dem:
  dt: 1.0e-5              # s, one tick
  gravity: [0, 0, -9.81]  # m/s^2
  particles:
    count: 5000
    radius: 5.0e-5        # m
    density: 2500         # kg/m^3
    region:               # the powder starts on a jittered lattice inside this box
      min: [0.0, 0.0, 0.010]
      max: [0.004, 0.004, 0.014]
    seed: 1

coupling:
  interval: 10            # DEM steps per coupling interval
  order: serial           # or parallel

output:
  particle_interval: 200  # ticks between particle frames in results.h5
  field_interval: 200     # ticks between gas field frames
