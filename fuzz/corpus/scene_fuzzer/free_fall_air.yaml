# Test scene (tests/system): free_fall_air. Powder (100 um glass-like spheres) released as a slab
# in a closed box, in air (two-way coupled) or in vacuum (no cfd-node), falling under gravity;
# the system tests check it against free fall, buoyancy and the air it displaces.
# Every key is documented in docs/scene.md (`coordinator --scene-reference`).
scene:
  name: free_fall_air
  duration: 0.02          # s of simulated time

dem:
  dt: 1.0e-5              # s, one tick (at most t_c/20 of the contacts below; or: auto)
  gravity: [0, 0, -9.81]  # m/s^2
  # A softened contact, far below glass (its Hertz stiffness at these sizes is ~1e4-1e5 N/m),
  # chosen so that this fast placeholder run keeps dt = 1e-5 s (and the --set dem.dt=2e-5
  # the system tests use): m = 4/3 pi (5e-5 m)^3 2500 kg/m^3 = 1.31e-9 kg, particle-particle
  # m_eff = m/2, k = 0.025 N/m, e = 0.9 -> t_c = 5.09e-4 s, t_c/20 = 2.5e-5 s; the wall
  # pairing (m_eff = m) is longer, 7.2e-4 s. In this scene the powder falls freely for 0.02 s
  # (the particles start apart, all accelerate alike, and there are no walls), so no contact
  # happens. A scene where the powder lands and packs needs k ~ 10-100 N/m (overlap ~1-5 % of
  # r at 0.4 m/s) and dt: auto, about 2e-7 s.
  contact:
    particle_particle: {stiffness: 0.025, restitution: 0.9, friction: 0.3}  # glass on glass
    particle_wall: {stiffness: 0.025, restitution: 0.8, friction: 0.4}      # glass on steel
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
