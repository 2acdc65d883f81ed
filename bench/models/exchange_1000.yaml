# 1000 glass spheres (d = 100 um) settling in still air: the exchange of one coupling interval
# measured from summary.json's node counters (bench/models.md). 10 intervals of 1 ms.
scene: {name: exchange_1000, duration: 0.01}
dem:
  dt: 1.0e-4
  contact:
    particle_particle: {stiffness: 5.0e-4, restitution: 0.9, friction: 0.3}
    particle_wall: {stiffness: 5.0e-4, restitution: 0.9, friction: 0.3}
  particles: {count: 1000, radius: 5.0e-5, density: 2500,
              region: {min: [0.002, 0.002, 0.4], max: [0.028, 0.028, 0.55]}}
gas:
  density: 1.2
  viscosity: 1.8e-5
  dt: 1.0e-3
  grid: {cells: [3, 3, 60], min: [0, 0, 0], max: [0.03, 0.03, 0.6]}
coupling: {interval: 10, order: serial}
nodes: {shared_memory: false}
