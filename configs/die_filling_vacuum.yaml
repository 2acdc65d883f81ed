# The default scene without gas: die filling in vacuum (the application of Yao et al. 2018,
# docs/references.md) in a three-dimensional die. No gas section: no cfd-node is started
# (configs/die_filling.yaml is the same with air, and tells the scene's story: the coordinate
# frame, the powder and its coarse graining); configs/die_filling_slab_vacuum.yaml is the quick
# quasi-2-D variant. Every key is documented in docs/scene.md (`coordinator --scene-reference`).
#
# x: along the shoe's motion; y: across it; z: up. The die is x in [0, 10] mm, y in [0, 10] mm,
# z in [-10, 0] mm; the shoe (inner 12 mm x 10 mm) starts just left of it and accelerates to
# 0.15 m/s in 20 ms. `--set dem.coarse_grain=1` runs every particle (the full resolution).
scene:
  name: die_filling_vacuum
  duration: 0.19           # s: the shoe has left the die by 0.17 s

dem:
  dt: 8.0e-7               # s (t_c/20 = 8.8e-7 s at k = 20 N/m for one particle; a parcel's t_c
                           # is 2 times longer: t_c/44 at coarse_grain 2)
  gravity: [0, 0, -9.81]
  threads: 2               # at most: dem.thread_team: adaptive (the default) runs one thread
                           # while another process holds a core (bench/dem_pour.md)
  coarse_grain: 2          # a parcel of radius 2 r stands for 8 particles (1: every particle)
  contact:                 # soft (20 N/m, scaled by the coarse-grain ratio for a parcel):
    particle_particle: {stiffness: 20, restitution: 0.5, friction: 0.5}  # overlaps ~1% of r at
    particle_wall: {stiffness: 20, restitution: 0.5, friction: 0.4}      # 0.5 m/s
  particles:
    count: 180000          # particles of the powder (22,500 parcels at coarse_grain 2)
    radius: 1.0e-4         # m
    density: 300           # kg/m^3
    region: {min: [-0.0129, 0.0001, 0.0002], max: [-0.0011, 0.0099, 0.0199]}
    seed: 1
    settle_time: 0.08      # s in the shoe (at rest) before tick 0: the powder packs down

# The table is four boxes around the die's opening and the die's floor: each its own wall, so a
# particle in a corner of the die touches both faces (one solid would give it one contact).
walls:
  - {name: table_left, shape: box, centre: [-0.008, 0.005, -0.0055],
     half_extents: [0.008, 0.008, 0.0055]}
  - {name: table_right, shape: box, centre: [0.018, 0.005, -0.0055],
     half_extents: [0.008, 0.008, 0.0055]}
  - {name: table_near, shape: box, centre: [0.005, -0.0015, -0.0055],
     half_extents: [0.005, 0.0015, 0.0055]}
  - {name: table_far, shape: box, centre: [0.005, 0.0115, -0.0055],
     half_extents: [0.005, 0.0015, 0.0055]}
  - {name: die_floor, shape: box, centre: [0.005, 0.005, -0.0105],
     half_extents: [0.005, 0.005, 0.0005]}
  # The shoe, open at the top (so its air meets the head space) and at the bottom: four walls
  # 1 mm thick, the parts of one body.
  - {name: shoe_back, shape: box, centre: [-0.0135, 0.005, 0.01055],
     half_extents: [0.0005, 0.006, 0.0105], body: shoe}
  - {name: shoe_front, shape: box, centre: [-0.0005, 0.005, 0.01055],
     half_extents: [0.0005, 0.006, 0.0105], body: shoe}
  - {name: shoe_near, shape: box, centre: [-0.007, -0.0005, 0.01055],
     half_extents: [0.007, 0.0005, 0.0105], body: shoe}
  - {name: shoe_far, shape: box, centre: [-0.007, 0.0105, 0.01055],
     half_extents: [0.007, 0.0005, 0.0105], body: shoe}

# The shoe moves as one: at rest, accelerating to 0.15 m/s in 20 ms (--set
# bodies[0].motion=... moves all its walls).
bodies:
  - name: shoe
    motion: [{time: 0, velocity: [0, 0, 0]}, {time: 0.02, velocity: [0.15, 0, 0]}]

coupling:
  interval: 125            # DEM steps (1e-4 s)

output:
  particle_interval: 12500 # a frame every 10 ms
  field_interval: 12500
  probe_interval: 1250     # samples every 1 ms
  probes:
    - {name: die, kind: count_in_box, min: [0, 0, -0.01], max: [0.01, 0.01, 0]}
    # Inside the settled powder in the shoe at tick 0 (its top is at ~10.5 mm), a parcel
    # diameter and more from its walls: the bulk density.
    - {name: bulk, kind: count_in_box, min: [-0.012, 0.001, 0.001], max: [-0.002, 0.009, 0.008]}
  fill_ratio: {die: die, bulk: bulk}   # printed at the end and written to summary.json
