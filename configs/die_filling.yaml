# The default scene: die filling in air (the application of Yao et al. 2018, docs/references.md),
# in a three-dimensional die. A shoe full of settled powder slides over a table, crosses a square
# die cavity 10 mm x 10 mm, 10 mm deep, and leaves it; the powder falls into the die while the
# die's air escapes through the opening it shares with the powder. configs/die_filling_vacuum.yaml
# is the same without gas; configs/die_filling_slab.yaml is the quick quasi-2-D variant (a slab
# six particle diameters thick). Every key is documented in docs/scene.md
# (`coordinator --scene-reference`).
#
# x: along the shoe's motion; y: across it; z: up. The table top is z = 0, the die is
# x in [0, 10] mm, y in [0, 10] mm, z in [-10, 0] mm. The shoe (inner 12 mm x 10 mm, 21 mm tall,
# open at the top and the bottom, 0.05 mm above the table) starts just left of the die and
# accelerates to 0.15 m/s in 20 ms.
#
# The powder: d = 0.2 mm, 300 kg/m^3 (light porous granules), about 180,000 particles: the die
# alone holds ~140,000. Does air matter? Its terminal velocity in air is ~0.3 m/s
# (Schiller-Naumann), below the free-fall speed over the die depth, sqrt(2 g H) = 0.44 m/s: the
# air holds it back. (Coarse, dense particles, e.g. 0.5 mm glass, fall at v_t ~ 3.8 m/s >>
# 0.44 m/s: "air-inert".)
#
# Coarse graining (docs/coarse-graining.md): the DEM moves parcels of 2 x 2 x 2 particles
# (22,500 parcels of 0.4 mm, 25 across the die); the gas force on a parcel is 8 times that on one
# 0.2 mm particle. `--set dem.coarse_grain=1` runs every particle (the full resolution: 8 times
# the parcels, 9.7 times the CPU time, about 65 min; it fills 10 % more in air: bench/die_filling.md).
scene:
  name: die_filling
  duration: 0.19           # s: the shoe has left the die by 0.17 s; by 0.2 s its powder would
                           # pass the gas domain's end (x = 27 mm)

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

gas:                       # remove this section for vacuum (no cfd-node is started)
  density: 1.2             # kg/m^3, air
  viscosity: 1.8e-5        # Pa s
  dt: 1.0e-4               # s: one CFD step per coupling interval
  continuity: solids_flux  # the shoe's walls push the powder: gas and powder volume are
                           # conserved together, so the powder moving with a wall carries its
                           # air along (the default void_fraction form pumps spurious air there)
  grid:                    # 1 mm cells (2.5 parcel diameters): 10 x 10 across the die, over the
    cells: [42, 14, 32]    # shoe's path, beside the shoe and in the head space
    min: [-0.015, -0.002, -0.011]
    max: [0.027, 0.012, 0.021]
  boundaries:
    z_max: {type: outlet}  # the head space is open above; the other faces are walls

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
    # The air in the die: its mean pressure (the cells whose centres lie in the die).
    - {name: die_air, kind: gas_pressure_in_box, min: [0, 0, -0.01], max: [0.01, 0.01, 0]}
  fill_ratio: {die: die, bulk: bulk}   # printed at the end and written to summary.json
