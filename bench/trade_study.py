#!/usr/bin/env python3
"""Speed against accuracy: each knob swept one at a time from a reference setting, on five
reference scenes, with each run's error and wall time (bench/trade_study.md).

Scenes (each generated here as a scene file and run through the real coordinator and nodes):
  settling   one glass sphere (d = 100 um) settling in air: terminal velocity, against
             Schiller-Naumann (1933)
  packed     a simple cubic lattice of 6912 spheres (d = 0.5 mm) held by a lid in an upward
             flow of 0.1 m/s: pressure drop, against Ergun (1952) at eps = 1 - pi/6
  fluidized  3456 spheres (d = 0.5 mm) as 432 parcels of l = 2 at ~2.5 U_mf: pressure drop over
             the bed's weight (the analytic plateau is 1) and the mean bed height
  hopper     5000 glass spheres (d = 1 mm) out of a flat bin through an orifice of 8 d: the
             discharge rate, against Beverloo (1961) with C = 0.58, k = 1.5
  die        the default die filling in air (configs/die_filling.yaml) in a die and shoe 5 mm
             wide (the particle count halved with it, l = 2): the fill ratio, and the die's
             mass against time
Each knob's settings are listed finest first; a setting's error is against the knob's finest
run (the converged reference) and, where there is one, the analytic value. The reference
setting of every scene is its first knob-default run (one run per scene, shared by the knobs).
The hopper and the die also run a second seed of their packing: the spread of one
realization, below which an error is noise. A rerun with the same --work keeps the runs whose
command is unchanged (WORK/<run>.json) and runs the others.

Writes OUT/trade_study[_quick]_latest.{csv,md,json,png}. --quick (CI, ~10 s here): the settling
sphere and the packed bed, three knobs. Before each run it waits (up to --wait s) for the
cores to be idle (< 10 % busy over 2 s), so the wall times compare.

Usage: /usr/bin/python3 bench/trade_study.py [--bin build/ci/bin] [--out bench/results]
       [--quick] [--cases settling,packed,fluidized,hopper,die] [--work DIR] [--wait 600]
Needs python3-h5py, python3-numpy and python3-matplotlib.
"""
import argparse
import csv
import json
import math
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "bench", "die_filling"))
sys.path.insert(0, os.path.join(ROOT, "bench"))
from variants import terminal_velocity  # noqa: E402  (Schiller-Naumann in still gas)

G, RHO_F, MU = 9.81, 1.2, 1.8e-5


def ergun_gradient(eps, u, d):
    """Ergun (1952): the pressure gradient (Pa/m) through a bed of spheres d at superficial
    speed u."""
    return (150 * MU * (1 - eps) ** 2 / (eps ** 3 * d * d) * u +
            1.75 * RHO_F * (1 - eps) / (eps ** 3 * d) * u * u)


# --- scenes ------------------------------------------------------------------------------------

def settling_scene(work):
    """tests/validation/coarse_grain_validation_test.cpp's settling sphere at l = 1 (0.4 s, 7
    relaxation times; the closed 1-cell column keeps the gas at rest)."""
    return write(work, "settling.yaml", """scene: {name: ts_settling, duration: 0.4}
dem:
  dt: 1.0e-4
  contact:
    particle_particle: {stiffness: 5.0e-4, restitution: 0.9, friction: 0.3}
    particle_wall: {stiffness: 5.0e-4, restitution: 0.9, friction: 0.3}
  particles: {count: 1, radius: 5.0e-5, density: 2500,
              region: {min: [0.0145, 0.0145, 0.275], max: [0.0155, 0.0155, 0.285]}}
gas:
  density: 1.2
  viscosity: 1.8e-5
  dt: 1.0e-3
  grid: {cells: [1, 1, 30], min: [0, 0, 0], max: [0.03, 0.03, 0.3]}
coupling: {interval: 10}
output: {particle_interval: 4000}
""")


def settling_measure(out, summary):
    import h5py
    with h5py.File(os.path.join(out, "results.h5"), "r") as f:
        frame = f["particles"][sorted(f["particles"])[-1]]
        return {"terminal_velocity_m_s": -float(frame["velocity"][0][2])}


BED_D, BED_SIDE, BED_CELL, BED_TOP = 0.5e-3, 12, 1e-3, 0.0325


def lattice(work, l, layers):
    """(12 / l)^2 x layers / l sites of spacing l d (coarse_grain_validation_test's)."""
    path = os.path.join(work, "lattice_l%d_%d.csv" % (l, layers))
    n, a = BED_SIDE // l, l * BED_D
    with open(path, "w") as f:
        f.write("x,y,z\n")
        for k in range(layers // l):
            for j in range(n):
                for i in range(n):
                    f.write("%.17g,%.17g,%.17g\n" % ((i + 0.5) * a, (j + 0.5) * a, (k + 0.5) * a))
    return path


def bed_scene(work, name, layers, u, duration, lid, g, l):
    """The bed of coarse_grain_validation_test.cpp: a 6 mm square column, 40 mm of gas in 1 mm
    cells over a lattice of `layers` layers, dt = 1e-5 s (t_c/28), coupling every 10 steps."""
    w, h = BED_SIDE * BED_D, layers * BED_D
    walls = ["  - {name: floor, shape: plane, point: [0, 0, 0], normal: [0, 0, 1], gas: false}"]
    if lid:
        walls.append("  - {name: lid, shape: plane, point: [0, 0, %r], normal: [0, 0, -1], "
                     "gas: false}" % h)
    walls += ["  - {name: x0, shape: plane, point: [0, 0, 0], normal: [1, 0, 0], gas: false}",
              "  - {name: x1, shape: plane, point: [%r, 0, 0], normal: [-1, 0, 0], gas: false}" % w,
              "  - {name: y0, shape: plane, point: [0, 0, 0], normal: [0, 1, 0], gas: false}",
              "  - {name: y1, shape: plane, point: [0, %r, 0], normal: [0, -1, 0], gas: false}" % w]
    return write(work, name + ".yaml", """scene: {name: ts_%s, duration: %r}
dem:
  dt: %r
  coarse_grain: %d
  gravity: [0, 0, %r]
  contact:
    particle_particle: {stiffness: 10, restitution: 0.5, friction: 0.3}
    particle_wall: {stiffness: 10, restitution: 0.5, friction: 0.0}
  particles: {count: %d, radius: %r, density: 2500, positions_file: %s,
              region: {min: [0, 0, 0], max: [%r, %r, %r]}}
walls:
%s
gas:
  density: 1.2
  viscosity: 1.8e-5
  dt: 1.0e-4
  grid: {cells: [1, 1, 40], min: [0, 0, 0], max: [%r, %r, 0.04]}
  void_fraction: {model: kernel}
  boundaries:
    x_min: {type: periodic}
    x_max: {type: periodic}
    y_min: {type: periodic}
    y_max: {type: periodic}
    z_min: {type: inlet, speed: %r}
    z_max: {type: outlet, pressure: 0}
coupling: {interval: 10}
output: {field_interval: 60, particle_interval: 480}
""" % (name, duration, l * 1e-5, l, -g, BED_SIDE * BED_SIDE * layers, BED_D / 2,
       lattice(work, l, layers), w, w, h, "\n".join(walls), w, w, u))


def bed_pressure_drop(frame, g):
    """The drop from the inlet face (extrapolated from the first two cells) to z = 32.5 mm
    (interpolated between cell centres), less the gas's hydrostatic head between them."""
    import numpy as np
    p = np.asarray(frame["pressure"]).reshape(-1)
    dz = 0.04 / len(p)
    zc = (np.arange(len(p)) + 0.5) * dz
    return 1.5 * p[0] - 0.5 * p[1] - np.interp(BED_TOP, zc, p) - RHO_F * g * BED_TOP


def packed_measure(out, summary):
    import h5py
    with h5py.File(os.path.join(out, "results.h5"), "r") as f:
        last = f["fields"][sorted(f["fields"])[-1]]
        return {"pressure_drop_Pa": float(bed_pressure_drop(last, 0.0))}


def fluidized_measure(out, summary):
    """Means over [0.08, 0.24] s: the drop over the weight per area, the bed's height (twice
    the mean parcel height)."""
    import h5py
    w = BED_SIDE * BED_D
    weight = BED_SIDE * BED_SIDE * 24 * (2500 - RHO_F) * math.pi * BED_D ** 3 / 6 * G / (w * w)
    with h5py.File(os.path.join(out, "results.h5"), "r") as f:
        dp = [bed_pressure_drop(fr, G) for fr in (f["fields"][k] for k in sorted(f["fields"]))
              if fr.attrs["time"] >= 0.08]
        h = [2 * float(fr["position"][:, 2].mean())
             for fr in (f["particles"][k] for k in sorted(f["particles"]))
             if fr.attrs["time"] >= 0.08]
    return {"dp_over_weight": float(sum(dp) / len(dp) / weight),
            "bed_height_m": sum(h) / len(h)}


HOPPER_HALF, HOPPER_D, HOPPER_d, HOPPER_RHO, HOPPER_N = 0.010, 0.008, 1e-3, 2500, 5000


def hopper_scene(work):
    """A flat bin 20 x 20 mm over a 1 mm plate with an orifice of D = 8 mm (a csg difference),
    opened at tick 0 by a plug that drops away at 1 m/s; 5000 glass spheres of d = 1 mm (radii
    uniform in [0.45, 0.55] mm, e = 0.5, mu = 0.5, k_n = 100 N/m) settled for 0.15 s; dt: auto
    (t_c / dem.steps_per_contact); a catch floor 45 mm below."""
    h = HOPPER_HALF
    return write(work, "hopper.yaml", """scene: {name: ts_hopper, duration: 0.4}
dem:
  dt: auto
  contact:
    particle_particle: {stiffness: 100, restitution: 0.5, friction: 0.5}
    particle_wall: {stiffness: 100, restitution: 0.5, friction: 0.5}
  particles:
    count: %d
    radius: 4.5e-4
    radius_max: 5.5e-4
    density: %d
    region: {min: [%r, %r, 5.0e-5], max: [%r, %r, 0.09]}
    settle_time: 0.15
walls:
  - {name: x0, shape: plane, point: [%r, 0, 0], normal: [1, 0, 0]}
  - {name: x1, shape: plane, point: [%r, 0, 0], normal: [-1, 0, 0]}
  - {name: y0, shape: plane, point: [0, %r, 0], normal: [0, 1, 0]}
  - {name: y1, shape: plane, point: [0, %r, 0], normal: [0, -1, 0]}
  - name: plate
    shape: csg
    op: difference
    parts:
      - {shape: box, centre: [0, 0, -5.0e-4], half_extents: [0.02, 0.02, 5.0e-4]}
      - {shape: cylinder, centre: [0, 0, 0], axis: [0, 0, 1], radius: %r, half_length: 0.1}
  - name: plug
    shape: cylinder
    centre: [0, 0, -5.0e-4]
    axis: [0, 0, 1]
    radius: %r
    half_length: 5.0e-4
    motion:
      - {time: 0, velocity: [0, 0, 0]}
      - {time: 0.001, velocity: [0, 0, -1]}
      - {time: 0.04, velocity: [0, 0, -1]}
      - {time: 0.041, velocity: [0, 0, 0]}
  - {name: catch, shape: plane, point: [0, 0, -0.045], normal: [0, 0, 1]}
output:
  probe_interval: 200
  probes:
    - {name: below, kind: count_in_box, min: [-0.02, -0.02, -0.05], max: [0.02, 0.02, -0.004]}
    - {name: bulk, kind: count_in_box, min: [-0.007, -0.007, 0.002], max: [0.007, 0.007, 0.008]}
""" % (HOPPER_N, HOPPER_RHO, -h + 5e-5, -h + 5e-5, h - 5e-5, h - 5e-5, -h, h, -h, h,
       HOPPER_D / 2, HOPPER_D / 2 + 1e-3))


def hopper_measure(out, summary):
    """W: the least-squares slope of the mass below the plate while it rises from 5 % to 30 %
    of the total (the bed, ~11 mm deep at rest, stays above ~1 D deep); rho_b from the bulk
    probe (14 x 14 x 6 mm inside the settled bed) at tick 0."""
    import h5py
    import numpy as np
    with h5py.File(os.path.join(out, "results.h5"), "r") as f:
        t = f["series/below/time"][:]
        m = f["series/below/mass"][:]
        bulk = float(f["series/bulk/mass"][0]) / (0.014 * 0.014 * 0.006)
    # The powder's mass: the count times the mean of rho 4/3 pi r^3 over r uniform in
    # [0.45, 0.55] mm.
    mean_r3 = (5.5e-4 ** 4 - 4.5e-4 ** 4) / (4 * 1e-4)
    total = HOPPER_N * HOPPER_RHO * 4 / 3 * math.pi * mean_r3
    sel = (m >= 0.05 * total) & (m <= 0.3 * total)
    if sel.sum() < 3:
        return {"discharge_kg_s": 0.0, "bulk_density_kg_m3": bulk}
    slope = float(np.polyfit(t[sel], m[sel], 1)[0])
    return {"discharge_kg_s": slope, "bulk_density_kg_m3": bulk}


def beverloo(rho_b):
    return 0.58 * rho_b * math.sqrt(G) * (HOPPER_D - 1.5 * HOPPER_d) ** 2.5


DIE_W = 0.005


def die_sets():
    """configs/die_filling.yaml W wide (bench/die_filling_ensemble.py's geometry), the powder
    filled into the shoe's narrower inside, no particle or field frames (the die's mass is a
    probe series)."""
    import die_filling_ensemble as ens
    return ens.geometry(DIE_W, True) + [
        "dem.particles.region.max=[-0.0011, %r, 0.0199]" % (DIE_W - 0.0001),
        "output.particle_interval=0", "output.field_interval=0"]


def die_measure(out, summary):
    import h5py
    with h5py.File(os.path.join(out, "results.h5"), "r") as f:
        t = [float(x) for x in f["series/die/time"][:]]
        m = [float(x) for x in f["series/die/mass"][:]]
    return {"fill_ratio": float(summary["fill_ratio"]["value"]), "_die_mass": [t, m]}


def die_mass_error(run, ref):
    """RMS over time of the die's mass against the reference run's, over the reference's final
    mass (the two series sample the same times: the probe interval is in seconds per run)."""
    import numpy as np
    t, m = (np.asarray(x) for x in run["metrics"]["_die_mass"])
    tr, mr = (np.asarray(x) for x in ref["metrics"]["_die_mass"])
    mi = np.interp(tr, t, m)
    return float(np.sqrt(np.mean((mi - mr) ** 2)) / mr[-1])


# --- the knobs per scene -----------------------------------------------------------------------
# A knob: (name, key as the docs name it, [(label, --set list, flags)]), finest first; flags: "d"
# the scene's default (the reference setting, one shared run).

def sets_dt(dt, interval, gas_dt=None):
    s = ["dem.dt=%r" % dt, "coupling.interval=%d" % interval]
    return s + (["gas.dt=%r" % gas_dt] if gas_dt else [])


CASES = {
    "settling": {
        "title": "settling sphere: terminal velocity (m/s)",
        "scene": settling_scene, "sets": [], "measure": settling_measure,
        "metric": "terminal_velocity_m_s",
        "analytic": lambda run: terminal_velocity(5e-5, 2500.0),
        "knobs": [
            ("coupling interval", "coupling.interval", [
                ("1", ["coupling.interval=1", "gas.dt=1e-4"], ""), ("10", [], "d"),
                ("100", ["coupling.interval=100", "gas.dt=1e-2"], ""),
                ("400", ["coupling.interval=400", "gas.dt=4e-2"], "")]),
            ("fluid force", "dem.fluid_force", [
                ("per_substep", [], "d"), ("fixed", ["dem.fluid_force=fixed"], ""),
                ("fixed, interval 400", ["dem.fluid_force=fixed", "coupling.interval=400",
                                         "gas.dt=4e-2"], "")]),
            ("coupling order", "coupling.order", [
                ("serial", [], "d"), ("parallel", ["coupling.order=parallel"], "")]),
            ("drag law", "gas.drag", [
                ("gidaspow", [], "d"), ("gidaspow_blended", ["gas.drag=gidaspow_blended"], ""),
                ("di_felice", ["gas.drag=di_felice"], "")]),
        ],
        "quick": {"coupling interval": ["1", "10", "100"], "fluid force": ["per_substep",
                                                                            "fixed"]},
    },
    "packed": {
        "title": "packed bed: pressure drop (Pa)",
        "scene": lambda work: bed_scene(work, "packed", 48, 0.1, 0.024, True, 0.0, 1),
        "sets": [], "measure": packed_measure, "metric": "pressure_drop_Pa",
        "analytic": lambda run: 48 * BED_D * ergun_gradient(1 - math.pi / 6, 0.1, BED_D),
        "knobs": [
            ("gas cell size", "gas.grid.cells (dx / d)", [
                ("dx = d", ["gas.grid.cells=[1, 1, 80]"], ""), ("dx = 2 d", [], "d"),
                ("dx = 4 d", ["gas.grid.cells=[1, 1, 20]"], ""),
                ("dx = 8 d", ["gas.grid.cells=[1, 1, 10]"], "")]),
            ("void-fraction model", "gas.void_fraction.model", [
                ("kernel", [], "d"), ("centre", ["gas.void_fraction.model=centre"], "")]),
            ("drag law", "gas.drag", [
                ("gidaspow", [], "d"), ("gidaspow_blended", ["gas.drag=gidaspow_blended"], ""),
                ("di_felice", ["gas.drag=di_felice"], "")]),
            ("pressure tolerance", "gas.pressure_tolerance", [
                ("1e-12", ["gas.pressure_tolerance=1e-12"], ""), ("1e-10", [], "d"),
                ("1e-6", ["gas.pressure_tolerance=1e-6"], ""),
                ("1e-3", ["gas.pressure_tolerance=1e-3"], "")]),
            ("coupling interval", "coupling.interval", [
                ("1", ["coupling.interval=1", "gas.dt=1e-5"], ""), ("10", [], "d"),
                ("100", ["coupling.interval=100", "output.field_interval=100",
                          "output.particle_interval=600"], "")]),
            ("coupling order", "coupling.order", [
                ("serial", [], "d"), ("parallel", ["coupling.order=parallel"], "")]),
            ("fluid force", "dem.fluid_force", [
                ("per_substep", [], "d"), ("fixed", ["dem.fluid_force=fixed"], "")]),
            ("DEM step", "dem.dt (t_c / dt)", [
                ("t_c/56", sets_dt(5e-6, 20), ""), ("t_c/28", [], "d"),
                ("t_c/22", sets_dt(1.25e-5, 8) + ["output.field_interval=64"], "")]),
            ("stiffness", "dem.contact.stiffness_scale (dt x s^-1/2)", [
                ("1", [], "d"), ("0.1", ["dem.contact.stiffness_scale=0.1"] +
                                 sets_dt(3e-5, 10, 3e-4), "")]),
            ("coarse grain", "dem.coarse_grain", [
                ("1", [], "d"), ("2", "cg:2", ""), ("3", "cg:3", ""), ("4", "cg:4", "")]),
        ],
        "quick": {"gas cell size": ["dx = 2 d", "dx = 4 d"],
                  "pressure tolerance": ["1e-10", "1e-6"]},
    },
    "fluidized": {
        "title": "fluidized bed (l = 2): pressure drop / weight",
        "scene": lambda work: bed_scene(work, "fluidized", 24, 0.5, 0.24, False, G, 2),
        "sets": [], "measure": fluidized_measure, "metric": "dp_over_weight",
        "analytic": lambda run: 1.0,
        "knobs": [
            ("coarse grain", "dem.coarse_grain", [
                ("1", "cg:1", ""), ("2", [], "d"), ("3", "cg:3", "")]),
            ("coupling interval", "coupling.interval", [
                ("1", ["coupling.interval=1", "gas.dt=2e-5"], ""), ("10", [], "d"),
                ("50", ["coupling.interval=50", "output.field_interval=50",
                        "output.particle_interval=500"], "")]),
            ("drag law", "gas.drag", [
                ("gidaspow", [], "d"), ("gidaspow_blended", ["gas.drag=gidaspow_blended"], ""),
                ("di_felice", ["gas.drag=di_felice"], "")]),
            ("void-fraction model", "gas.void_fraction.model", [
                ("kernel", [], "d"), ("centre", ["gas.void_fraction.model=centre"], "")]),
            ("coupling order", "coupling.order", [
                ("serial", [], "d"), ("parallel", ["coupling.order=parallel"], "")]),
            ("fluid force", "dem.fluid_force", [
                ("per_substep", [], "d"), ("fixed", ["dem.fluid_force=fixed"], "")]),
        ],
    },
    "hopper": {
        "title": "hopper: discharge rate (kg/s)",
        "scene": hopper_scene, "sets": [], "measure": hopper_measure,
        "metric": "discharge_kg_s",
        "analytic": lambda run: beverloo(run["metrics"]["bulk_density_kg_m3"]),
        "knobs": [
            # dt: auto rounds t_c / N down to 1, 2 or 5 x 10^k s: t_c = 2.2e-4 s here, so
            # N = 200, 50, 40, 20 give dt = 1e-6, 2e-6, 5e-6, 1e-5 s (t_c/222, /111, /44, /22).
            ("DEM step", "dem.steps_per_contact", [
                ("N = 200", ["dem.steps_per_contact=200"], ""), ("N = 50", [], "d"),
                ("N = 40", ["dem.steps_per_contact=40"], ""),
                ("N = 20", ["dem.steps_per_contact=20"], "")]),
            ("stiffness", "dem.contact.stiffness_scale", [
                ("1", [], "d"), ("0.1", ["dem.contact.stiffness_scale=0.1"], ""),
                ("0.01", ["dem.contact.stiffness_scale=0.01"], "")]),
            ("DEM threads", "dem.threads", [
                ("1", [], "d"), ("2", ["dem.threads=2"], "")]),
        ],
        "scatter": ["dem.particles.seed=2"],
    },
    "die": {
        "title": "die filling in air (W = 5 mm, l = 2): fill ratio",
        "scene": lambda work: os.path.join(ROOT, "configs", "die_filling.yaml"),
        "sets": die_sets, "measure": die_measure, "metric": "fill_ratio", "analytic": None,
        "knobs": [
            ("DEM step", "dem.dt (t_c / dt of a parcel)", [
                ("t_c/88", sets_dt(4e-7, 250), ""), ("t_c/44", [], "d"),
                ("t_c/21", sets_dt(1e-4 / 60, 60) + ["output.probe_interval=600"], "")]),
            ("stiffness", "dem.contact.stiffness_scale (dt x s^-1/2)", [
                ("1", [], "d"), ("0.25", ["dem.contact.stiffness_scale=0.25"] +
                                  sets_dt(1e-4 / 60, 60) + ["output.probe_interval=600"], "")]),
            ("coupling interval", "coupling.interval (s)", [
                ("2e-5 s", ["coupling.interval=25", "gas.dt=2e-5"], ""), ("1e-4 s", [], "d"),
                ("5e-4 s", ["coupling.interval=625"], "")]),
            ("gas cell size", "gas.grid.cells", [
                ("1 mm (2.5 d)", [], "d"), ("2 mm (5 d) in x, z", ["gas.grid.cells=[21, 9, 16]"],
                                            "")]),
            ("void-fraction model", "gas.void_fraction.model", [
                ("kernel", [], "d"), ("centre", ["gas.void_fraction.model=centre"], "")]),
            ("drag law", "gas.drag", [
                ("gidaspow", [], "d"), ("gidaspow_blended", ["gas.drag=gidaspow_blended"], ""),
                ("di_felice", ["gas.drag=di_felice"], "")]),
            ("coupling order", "coupling.order", [
                ("serial", [], "d"), ("parallel", ["coupling.order=parallel"], "")]),
            ("fluid force", "dem.fluid_force", [
                ("per_substep", [], "d"), ("fixed", ["dem.fluid_force=fixed"], "")]),
            ("coarse grain", "dem.coarse_grain", [
                ("2", [], "d"), ("3", ["dem.coarse_grain=3"], "")]),
            ("DEM threads", "dem.threads", [
                ("2", [], "d"), ("1", ["dem.threads=1"], "")]),
            ("pressure tolerance", "gas.pressure_tolerance", [
                ("1e-10", [], "d"), ("1e-6", ["gas.pressure_tolerance=1e-6"], "")]),
        ],
        "scatter": ["dem.particles.seed=2"],
    },
}


def write(work, name, text):
    path = os.path.join(work, name)
    with open(path, "w") as f:
        f.write(text)
    return path


def busy_fraction(seconds=2.0):
    """The fraction of all cores' time spent busy over `seconds` (/proc/stat)."""
    def sample():
        with open("/proc/stat") as f:
            v = [int(x) for x in f.readline().split()[1:]]
        return sum(v), v[3] + v[4]  # total, idle + iowait
    t0, i0 = sample()
    time.sleep(seconds)
    t1, i1 = sample()
    return 1 - (i1 - i0) / max(t1 - t0, 1)


def wait_idle(limit):
    """Waits (up to `limit` s) until the cores are < 10 % busy over 2 s: nothing else runs
    (the 1-minute load average would also count this study's own last run). Returns the busy
    fraction it started at."""
    t0 = time.monotonic()
    busy = busy_fraction()
    while busy >= 0.1 and time.monotonic() - t0 < limit:
        busy = busy_fraction()
    return busy


def run_one(args, case, scene, sets, tag):
    """One coordinator run: its metrics, wall time, the CPU time of every process it started
    (user + sys of the reaped children) and the argv."""
    out = os.path.join(args.work, tag)
    argv = [os.path.join(args.bin, "coordinator"), scene, "--out", out, "--progress", "never",
            "--quiet"]
    for s in sets + args.set:
        argv += ["--set", s]
    saved = os.path.join(args.work, tag + ".json")
    if os.path.exists(saved):  # a run of this --work with the same command: kept
        with open(saved) as f:
            kept = json.load(f)
        if kept.get("argv") == " ".join(argv):
            return dict(kept, kept=True)
    shutil.rmtree(out, ignore_errors=True)
    busy = wait_idle(args.wait)
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.monotonic()
    p = subprocess.run(argv, capture_output=True, text=True)
    wall = time.monotonic() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    if p.returncode != 0:
        return {"tag": tag, "sets": sets, "error": "exit %d: %s" % (p.returncode,
                                                                   p.stderr.strip()[-600:]),
                "wall_s": wall, "cpu_s": cpu, "busy_before": busy}
    with open(os.path.join(out, "summary.json")) as f:
        summary = json.load(f)
    metrics = case["measure"](out, summary)
    if not args.keep:
        for name in ("results.h5", "results.xdmf"):
            if os.path.exists(os.path.join(out, name)):
                os.remove(os.path.join(out, name))
    r = {"tag": tag, "sets": sets, "metrics": metrics, "wall_s": wall, "cpu_s": cpu,
         "busy_before": busy, "argv": " ".join(argv), "knobs": summary.get("knobs", {})}
    with open(saved, "w") as f:
        json.dump(r, f)
    return r


def expand(case_name, sets, work):
    """A coarse-grain setting ("cg:l") of a bed: the lattice of l and dt = l x 1e-5 s."""
    if not isinstance(sets, str):
        return sets
    l = int(sets.split(":")[1])
    layers = 48 if case_name == "packed" else 24
    return ["dem.coarse_grain=%d" % l, "dem.dt=%r" % (l * 1e-5),
            "dem.particles.positions_file=" + lattice(work, l, layers)]


def study(args, names):
    rows, runs = [], {}
    for name in names:
        case = CASES[name]
        scene = case["scene"](args.work)
        base = case["sets"]() if callable(case["sets"]) else list(case["sets"])
        quick = case.get("quick") if args.quick else None
        print("== %s" % case["title"], flush=True)
        reference = run_one(args, case, scene, base, "%s_reference" % name)
        runs[name] = {"reference": reference, "knobs": []}
        report(name, "reference", "", reference)
        if case.get("scatter") and not args.quick:
            s = run_one(args, case, scene, base + case["scatter"], "%s_seed2" % name)
            runs[name]["scatter"] = s
            report(name, "scatter", "seed 2", s)
        for knob, key, settings in case["knobs"]:
            if quick is not None and knob not in quick:
                continue
            done = []
            for label, sets, flags in settings:
                if quick is not None and label not in quick[knob]:
                    continue
                if "d" in flags:
                    r = reference
                else:
                    tag = "%s_%s_%s" % (name, knob, label)
                    tag = "".join(c if c.isalnum() else "_" for c in tag)
                    r = run_one(args, case, scene, base + expand(name, sets, args.work), tag)
                    report(name, knob, label, r)
                done.append((label, flags, r))
            runs[name]["knobs"].append((knob, key, done))
        rows += tabulate(name, case, runs[name])
    return rows, runs


def report(name, knob, label, r):
    if "error" in r:
        print("  %-10s %-22s %-22s FAILED %s" % (name, knob, label, r["error"]), flush=True)
    else:
        print("  %-10s %-22s %-22s %s  wall %.1f s  cpu %.1f s  busy before %.2f" % (
            name, knob, label, {k: v for k, v in r["metrics"].items() if not k.startswith("_")},
            r["wall_s"], r["cpu_s"], r["busy_before"]), flush=True)


def rel(value, reference):
    """value / reference - 1 (nan against a reference of 0)."""
    return value / reference - 1 if reference != 0 else float("nan")


def tabulate(name, case, data):
    """One row per (knob, setting): the value, its error against the knob's finest run and
    the analytic value, wall and CPU time, and the speed-up against the reference setting."""
    ref = data["reference"]
    metric = case["metric"]
    rows = []
    scatter = None
    if "scatter" in data and "metrics" in data["scatter"] and "metrics" in ref:
        scatter = abs(rel(data["scatter"]["metrics"][metric], ref["metrics"][metric]))
    for knob, key, done in data["knobs"]:
        finest = done[0][2]
        for label, flags, r in done:
            row = {"scene": name, "knob": knob, "key": key, "setting": label,
                   "default": "d" in flags, "finest": r is finest,
                   "wall_s": r["wall_s"], "cpu_s": r["cpu_s"], "busy_before": r["busy_before"],
                   "sets": " ".join("--set " + s for s in r["sets"])}
            if "metrics" not in r or "metrics" not in finest:
                row["error"] = r.get("error", finest.get("error", "reference failed"))
                rows.append(row)
                continue
            v = r["metrics"][metric]
            row["value"] = v
            # The scene's other figures (the fluidized bed's height, the hopper's bulk
            # density), each against the knob's finest run.
            row["others"] = "; ".join(
                "%s %.5g (%+.2f %%)" % (k, x, 100 * rel(x, finest["metrics"][k]))
                for k, x in r["metrics"].items() if k != metric and not k.startswith("_"))
            row["vs_finest"] = rel(v, finest["metrics"][metric])
            if case["analytic"] is not None:
                a = case["analytic"](r)
                row["analytic"] = a
                row["vs_analytic"] = rel(v, a)
            if name == "die":
                row["die_mass_rms_vs_finest"] = die_mass_error(r, finest)
            if scatter is not None:
                row["scatter"] = scatter
            row["speed_up"] = ref["wall_s"] / r["wall_s"]
            row["cpu_speed_up"] = ref["cpu_s"] / r["cpu_s"] if r["cpu_s"] > 0 else float("nan")
            rows.append(row)
    return rows


# A setting is "nearly free" when it runs >= 1.2x faster than the reference setting with an
# error against the knob's finest run below TOL (or the scene's one-realization scatter, if that
# is larger), "dear" when its error exceeds it.
TOL = 0.02


def verdicts(rows):
    out = {}
    for r in rows:
        if "value" not in r or r["finest"]:
            continue
        tol = max(TOL, r.get("scatter", 0) or 0)
        k = (r["scene"], r["knob"])
        err = abs(r["vs_finest"])
        v = out.setdefault(k, {"free": [], "dear": [], "tol": tol})
        if err > tol:
            v["dear"].append((r["setting"], err, r["speed_up"]))
        elif r["speed_up"] >= 1.2:
            v["free"].append((r["setting"], err, r["speed_up"]))
    return out


def write_outputs(args, rows, stem, uptime):
    with open(os.path.join(args.out, stem + ".csv"), "w", newline="") as f:
        cols = ["scene", "knob", "key", "setting", "default", "finest", "value", "vs_finest",
                "analytic", "vs_analytic", "die_mass_rms_vs_finest", "others", "scatter", "wall_s",
                "cpu_s", "speed_up", "cpu_speed_up", "busy_before", "sets", "error"]
        w = csv.DictWriter(f, fieldnames=cols)
        w.writeheader()
        for r in rows:
            w.writerow({c: r.get(c, "") for c in cols})
    with open(os.path.join(args.out, stem + ".json"), "w") as f:
        json.dump({"uptime": uptime, "rows": rows}, f, indent=1)
    lines = ["# Speed against accuracy: the trade study" + (" (quick)" if args.quick else ""),
             "", "Command: `/usr/bin/python3 bench/trade_study.py --bin %s%s`" % (
                 args.bin, " --quick" if args.quick else ""), "",
             "Load (uptime before and after): " + uptime, "",
             "Each knob swept alone from the scene's reference setting (marked **d**, the "
             "default's choice). Error: against the knob's finest setting (first row of each "
             "knob) and the analytic value. Speed-up: the reference setting's wall time over "
             "the run's.", ""]
    pct = lambda x: "" if x is None or x == "" else "%+.2f %%" % (100 * x)
    for name in dict.fromkeys(r["scene"] for r in rows):
        case = CASES[name]
        lines += ["## " + case["title"], ""]
        sc = [r for r in rows if r["scene"] == name and r.get("scatter")]
        if sc:
            lines += ["One realization's spread (seed 2 against seed 1): %.2f %%." %
                      (100 * sc[0]["scatter"]), ""]
        extra = {"die": " die mass RMS vs finest |", "fluidized": " bed height vs finest |",
                 "hopper": " bulk density vs finest |"}.get(name, "")
        lines += ["| knob | setting | value | vs finest | vs analytic |" + extra +
                  " wall s | CPU s | speed-up |",
                  "|---|---|---|---|---|" + ("---|" if extra else "") + "---|---|---|"]
        for r in (r for r in rows if r["scene"] == name):
            s = r["setting"] + (" **d**" if r["default"] else "")
            if "value" not in r:
                lines.append("| %s | %s | failed: %s |" % (r["knob"], s, r["error"][:200]
                                                            .replace("\n", " ")))
                continue
            lines.append("| %s | %s | %.5g | %s | %s |%s %.1f | %.1f | %.2f |" % (
                r["knob"], s, r["value"], pct(r["vs_finest"]), pct(r.get("vs_analytic")),
                ((" %.2f %% |" % (100 * r["die_mass_rms_vs_finest"])) if name == "die" else
                 (" %s |" % r["others"].split(" ", 1)[-1]) if extra else ""),
                r["wall_s"], r["cpu_s"], r["speed_up"]))
        lines.append("")
    lines += ["## Nearly free and dear", "",
              "Nearly free: a setting >= 1.2x faster than the reference setting within %g %% of "
              "the knob's finest (or the scene's one-realization spread, if larger); dear: a "
              "setting whose error exceeds that." % (100 * TOL), "",
              "| scene | knob | nearly free | dear |", "|---|---|---|---|"]
    for (scene, knob), v in verdicts(rows).items():
        f = "; ".join("%s (%.2fx, %.2f %%)" % (s, sp, 100 * e) for s, e, sp in v["free"]) or "-"
        d = "; ".join("%s (%.2fx, %.2f %%)" % (s, sp, 100 * e) for s, e, sp in v["dear"]) or "-"
        lines.append("| %s | %s | %s | %s |" % (scene, knob, f, d))
    lines.append("")
    with open(os.path.join(args.out, stem + ".md"), "w") as f:
        f.write("\n".join(lines))
    plot(rows, os.path.join(args.out, stem + ".png"))
    print("\n".join(lines))


def plot(rows, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    scenes = list(dict.fromkeys(r["scene"] for r in rows))
    cols = min(3, len(scenes))
    nrows = (len(scenes) + cols - 1) // cols
    fig, axes = plt.subplots(nrows, cols, figsize=(6.0 * cols, 5.0 * nrows), squeeze=False)
    for ax in axes.flat[len(scenes):]:
        ax.set_visible(False)
    for ax, name in zip(axes.flat, scenes):
        sel = [r for r in rows if r["scene"] == name and "value" in r]
        floor = 1e-5
        for knob in dict.fromkeys(r["knob"] for r in sel):
            pts = [r for r in sel if r["knob"] == knob]
            ax.plot([r["wall_s"] for r in pts], [max(abs(r["vs_finest"]), floor) for r in pts],
                    "o-", label=knob, ms=4)
        d = [r for r in sel if r["default"]]
        if d:
            ax.plot([d[0]["wall_s"]], [max(abs(d[0]["vs_finest"]), floor)], "k*", ms=14,
                    label="default scene's choice", zorder=5)
        sc = [r for r in sel if r.get("scatter")]
        if sc:
            ax.axhline(sc[0]["scatter"], color="grey", ls="--", lw=1, label="seed spread")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("wall time (s)")
        ax.set_ylabel("|error| against the knob's finest setting (floor %g)" % floor)
        ax.set_title(CASES[name]["title"], fontsize=9)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog="\n".join(__doc__.splitlines()[1:]))
    ap.add_argument("--bin", default=os.path.join(ROOT, "build", "ci", "bin"))
    ap.add_argument("--out", default=os.path.join(ROOT, "bench", "results"))
    ap.add_argument("--quick", action="store_true", help="CI: two scenes, a few settings")
    ap.add_argument("--cases", default=None, help="comma-separated among " + ", ".join(CASES))
    ap.add_argument("--work", default=None, help="run folders (default: a temporary one)")
    ap.add_argument("--wait", type=float, default=600,
                    help="seconds to wait for idle cores before each run (0: do not wait)")
    ap.add_argument("--keep", action="store_true", help="keep each run's results.h5")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="a --set added to every run (after the study's own)")
    ap.add_argument("--rewrite", action="store_true",
                    help="write the CSV, table and plot again from OUT's .json (no runs)")
    args = ap.parse_args()
    if args.rewrite:
        stem = "trade_study" + ("_quick" if args.quick else "") + "_latest"
        with open(os.path.join(args.out, stem + ".json")) as f:
            saved = json.load(f)
        write_outputs(args, saved["rows"], stem, saved["uptime"])
        return 0
    names = (args.cases.split(",") if args.cases else
             (["settling", "packed"] if args.quick else list(CASES)))
    for n in names:
        if n not in CASES:
            ap.error("unknown case '%s' (one of %s)" % (n, ", ".join(CASES)))
    if not os.path.exists(os.path.join(args.bin, "coordinator")):
        ap.error("no coordinator in %s (build first, or pass --bin)" % args.bin)
    os.makedirs(args.out, exist_ok=True)
    tmp = None
    if args.work is None:
        tmp = tempfile.mkdtemp(prefix="granair-trade-")
        args.work = tmp
    os.makedirs(args.work, exist_ok=True)
    uptime = subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()
    t0 = time.monotonic()
    rows, runs = study(args, names)
    uptime += "; after %.0f s: %s" % (time.monotonic() - t0, subprocess.run(
        ["uptime"], capture_output=True, text=True).stdout.strip())
    stem = "trade_study" + ("_quick" if args.quick else "") + "_latest"
    previous = os.path.join(args.out, stem + ".json")
    fresh = [r for c in runs.values() for r in [c["reference"]] + [x for _, _, d in c["knobs"]
                                                                   for _, _, x in d]
             if not r.get("kept")]
    if not fresh and os.path.exists(previous):  # every run kept from WORK: its study's load
        with open(previous) as f:
            uptime = json.load(f)["uptime"]
    write_outputs(args, rows, stem, uptime)
    if tmp:
        shutil.rmtree(tmp, ignore_errors=True)
    failed = [r for r in rows if "value" not in r]
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
