# The default scene. Until the DEM and CFD physics land (issues 3 and 4) it exercises the
# whole co-simulation: powder (100 um glass-like spheres) released in air above a die,
# falling under gravity and the gas's hydrostatic pressure gradient (buoyancy), with the
# void fraction mapped to the gas grid every coupling interval.
# Every key is documented in docs/scene.md (`coordinator --scene-reference`).
scene:
  name: die_filling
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

gas:                      # remove this section for vacuum (no cfd-node is started)
  density: 1.2            # kg/m^3, air
  viscosity: 1.8e-5       # Pa s
  dt: 5.0e-5              # s, divides coupling.interval * dem.dt
  grid:
    cells: [8, 8, 32]
    min: [0.0, 0.0, 0.0]
    max: [0.004, 0.004, 0.016]

coupling:
  interval: 10            # DEM steps per coupling interval
  order: serial           # or parallel

output:
  particle_interval: 200  # ticks between particle frames in results.h5
  field_interval: 200     # ticks between gas field frames
