# Example: 1 mm glass beads poured into an open box, in vacuum (no gas section, so no cfd-node).
# Shows walls (an inverted box: the particles live inside it), the contact pairings, dt: auto,
# a polydisperse size range and probes. Every key is documented in docs/scene.md.
#   bash tools/granair.sh run configs/pour_box.yaml
scene:
  name: pour_box
  duration: 0.25           # s: long enough for the pour to come to rest

dem:
  dt: auto                 # t_c/50 of the lightest contact, rounded down: 2e-6 s here
  gravity: [0, 0, -9.81]
  contact:                 # softened glass (real glass is ~1e5 N/m at this size): overlaps stay
    particle_particle: {stiffness: 200, restitution: 0.5, friction: 0.5}   # below 0.3 % of r
    particle_wall: {stiffness: 200, restitution: 0.5, friction: 0.5}
  particles:
    count: 600
    radius: 0.45e-3        # m: radii uniform in [0.45, 0.55] mm
    radius_max: 0.55e-3
    density: 2500          # kg/m^3
    region: {min: [0.0005, 0.0005, 0.004], max: [0.0095, 0.0095, 0.030]}
    seed: 1

walls:
  - name: box              # 10 x 10 mm, 40 mm high; inverted: its inside is the free space
    shape: box
    centre: [0.005, 0.005, 0.02]
    half_extents: [0.005, 0.005, 0.02]
    inverted: true

output:
  particle_interval: 5000  # ticks: a frame every 0.01 s
  probe_interval: 500      # ticks: a sample every 1 ms
  probes:
    - {name: bottom, kind: count_in_box, min: [0, 0, 0], max: [0.01, 0.01, 0.006]}
    - {name: whole_box, kind: mean_velocity_in_box, min: [0, 0, 0], max: [0.01, 0.01, 0.04]}
    - {name: tracer, kind: particle, id: 599}
