# The gas section of scene.yaml (gas.density here is density).
density: 1.2             # kg/m^3, air
viscosity: 1.8e-5        # Pa s
dt: 1.0e-4               # s: one CFD step per coupling interval
continuity: solids_flux  # the shoe's walls push the powder: gas and powder volume are
                         # conserved together, so the powder moving with a wall carries its
                         # air along (the default void_fraction form pumps spurious air there)
grid:                    # 0.5 mm cells over the die, the shoe's path and the head space
  cells: [80, 1, 64]
  min: [-0.014, 0.0, -0.011]
  max: [0.026, 0.0012, 0.021]
boundaries:              # the slab stands for a slice of a wide die: the gas is periodic
  y_min: {type: periodic}  # across it (2-D), the particles have front and back walls
  y_max: {type: periodic}
  z_max: {type: outlet}  # the head space is open above
