# The dem section of scene.yaml: the keys are written here as they would be under `dem:`
# (dt here is dem.dt), and messages name them so: "dem.yaml:4: dem.dt: ...".
dt: 8.0e-7               # s (t_c/20 = 8.8e-7 s for k = 20 N/m at this mass)
gravity: [0, 0, -9.81]
threads: 2
contact:                 # soft (20 N/m): overlaps ~1% of r at 0.5 m/s
  particle_particle: {stiffness: 20, restitution: 0.5, friction: 0.5}
  particle_wall: {stiffness: 20, restitution: 0.5, friction: 0.4}
particles:
  count: 20000
  radius: 1.0e-4         # m
  density: 300           # kg/m^3
  region: {min: [-0.0129, 0.0001, 0.0002], max: [-0.0011, 0.0011, 0.0199]}
  seed: 1
  settle_time: 0.08      # s in the shoe (at rest) before tick 0: the powder packs down
