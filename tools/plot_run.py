#!/usr/bin/python3
"""plot_run.py: turn a granair run (its results.h5 and summary.json) into PNG pictures.

  /usr/bin/python3 tools/plot_run.py OUT_DIR [--frames N] [--png-dir DIR]

Writes into OUT_DIR/plots (or --png-dir):
  fill_curve.png       the mass of every count_in_box probe against time (the die's fill
                       curve in the die-filling scenes), with the fill ratio if summary.json has it
  particles_NNNNNN.png side views (x-z) of the particle frames, coloured by speed, up to
                       --frames of them spread over the run (default 6), and particles.png with
                       all of them side by side
  gas_NNNNNN.png       the gas in the mid-plane across y: pressure (colour) and the gas velocity
                       (arrows), for the same frames, when the run has gas fields
  gas_pressure.png     the series of every gas_pressure_in_box probe (the air in the die in
                       the die-filling scene) against time; without one, die_pressure.png: the
                       mean pressure in the box of the probe named "die", from the field frames
Needs Debian's python3-matplotlib and python3-h5py.
"""
import argparse
import json
import os
import sys

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def pick(names, n):
    """Up to n names spread evenly over the list (first and last included)."""
    if len(names) <= n:
        return list(names)
    idx = np.linspace(0, len(names) - 1, n).round().astype(int)
    return [names[i] for i in sorted(set(idx))]


def save(fig, path, dpi=120):
    """Writes the figure to path and closes it; returns path."""
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path


def fill_curve(f, summary, out):
    series = f.get("series")
    if series is None:
        return None
    fig, ax = plt.subplots(figsize=(6, 4))
    plotted = False
    for name in series:
        s = series[name]
        if "mass" not in s:
            continue
        ax.plot(s["time"][:] * 1e3, s["mass"][:] * 1e6, label=name)
        plotted = True
    if not plotted:
        plt.close(fig)
        return None
    ax.set_xlabel("time (ms)")
    ax.set_ylabel("mass in the box (mg)")
    title = "Mass in each count_in_box probe"
    fr = summary.get("fill_ratio") if summary else None
    if fr:
        title += "; fill ratio %.3f" % fr["value"]
        full = fr["die_volume_m3"] * fr["bulk_density_kg_m3"] * 1e6
        ax.axhline(full, color="grey", ls="--", lw=1, label="full die at bulk density")
    ax.set_title(title)
    ax.legend()
    ax.grid(alpha=0.3)
    return save(fig, os.path.join(out, "fill_curve.png"))


def particle_views(f, names, out):
    frames = f["particles"]
    # The view and the colour scale hold the bulk of the particles (0.1-99.9 percentiles, with a
    # margin): a few thrown far out (squeezed between a fast wall and the table) would
    # otherwise shrink the powder to a dot. How many lie outside is printed in the title.
    vmax = max(np.percentile(np.linalg.norm(frames[n]["velocity"][:], axis=1), 99.9)
               for n in names) or 1.0
    paths = []
    fig_all, axes = plt.subplots(1, len(names), figsize=(3.2 * len(names), 3.6), squeeze=False)
    lo = np.min([np.percentile(frames[n]["position"][:], 0.1, axis=0) for n in names], axis=0)
    hi = np.max([np.percentile(frames[n]["position"][:], 99.9, axis=0) for n in names], axis=0)
    margin = 0.05 * (hi - lo)
    lo, hi = lo - margin, hi + margin
    for ax_all, name in zip(axes[0], names):
        fr = frames[name]
        x, v, r = fr["position"][:], fr["velocity"][:], fr["radius"][:]
        speed = np.linalg.norm(v, axis=1)
        for ax in (ax_all, None):
            single = ax is None
            if single:
                fig, ax = plt.subplots(figsize=(6, 4.5))
            sc = ax.scatter(x[:, 0] * 1e3, x[:, 2] * 1e3, c=speed, s=max(0.5, 2e6 * r.mean() ** 2),
                            cmap="viridis", vmin=0, vmax=vmax, linewidths=0)
            ax.set_aspect("equal")
            ax.set_xlim(lo[0] * 1e3, hi[0] * 1e3)
            ax.set_ylim(lo[2] * 1e3, hi[2] * 1e3)
            outside = int(np.sum(np.any((x < lo) | (x > hi), axis=1)))
            ax.set_title("t = %.1f ms" % (fr.attrs["time"] * 1e3) +
                         ("\n%d off the view" % outside if outside else ""), fontsize=8)
            ax.set_xlabel("x (mm)")
            ax.set_ylabel("z (mm)")
            if single:
                fig.colorbar(sc, ax=ax, label="speed (m/s)")
                paths.append(save(fig, os.path.join(out, "particles_%s.png" % name)))
    fig_all.colorbar(sc, ax=axes[0].tolist(), label="speed (m/s)")
    path = os.path.join(out, "particles.png")
    fig_all.savefig(path, dpi=110)
    plt.close(fig_all)
    return paths + [path]


def grid_of(f):
    g = f["fields"].attrs
    return np.asarray(g["cells"]), np.asarray(g["origin"]), np.asarray(g["spacing"])


def gas_views(f, names, out):
    (nx, ny, nz), origin, h = grid_of(f)
    j = ny // 2
    xs = (origin[0] + (np.arange(nx) + 0.5) * h[0]) * 1e3
    zs = (origin[2] + (np.arange(nz) + 0.5) * h[2]) * 1e3
    paths = []
    for name in names:
        fr = f["fields"][name]
        p = fr["pressure"][:].reshape(nz, ny, nx)[:, j, :]
        u = fr["gas_velocity"][:].reshape(nz, ny, nx, 3)[:, j, :, :]
        fig, ax = plt.subplots(figsize=(6.5, 4.5))
        # The hydrostatic part (linear in z) hides the flow's pressure: show p - rho g z's
        # horizontal mean per row would be arbitrary, so the full pressure is shown as it is.
        im = ax.pcolormesh(xs, zs, p, shading="nearest", cmap="coolwarm")
        step = max(1, nx // 25)
        if np.abs(u).max() > 0:  # the gas at rest has no arrows to draw
            ax.quiver(xs[::step], zs[::step], u[::step, ::step, 0], u[::step, ::step, 2],
                      angles="xy", color="k", width=0.003)
        ax.set_aspect("equal")
        ax.set_xlabel("x (mm)")
        ax.set_ylabel("z (mm)")
        ax.set_title("gas, mid-plane y, t = %.1f ms" % (fr.attrs["time"] * 1e3))
        fig.colorbar(im, ax=ax, label="pressure (Pa)")
        paths.append(save(fig, os.path.join(out, "gas_%s.png" % name)))
    return paths


def die_pressure(f, summary_scene_die, out):
    """Mean gas pressure over the cells whose centres lie in the die box, per field frame."""
    lo, hi = summary_scene_die
    (nx, ny, nz), origin, h = grid_of(f)
    c = [origin[a] + (np.arange(n) + 0.5) * h[a] for a, n in enumerate((nx, ny, nz))]
    inside = [(c[a] >= lo[a]) & (c[a] <= hi[a]) for a in range(3)]
    mask = inside[2][:, None, None] & inside[1][None, :, None] & inside[0][None, None, :]
    if not mask.any():
        return None
    t, p = [], []
    for name in sorted(f["fields"]):
        fr = f["fields"][name]
        t.append(fr.attrs["time"] * 1e3)
        p.append(fr["pressure"][:].reshape(nz, ny, nx)[mask].mean())
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(t, p, marker="o")
    ax.set_xlabel("time (ms)")
    ax.set_ylabel("mean gas pressure in the die (Pa)")
    ax.grid(alpha=0.3)
    return save(fig, os.path.join(out, "die_pressure.png"))


def gas_pressure_series(f, out):
    series = f.get("series")
    def kind(name):
        k = series[name].attrs.get("kind", "")
        return k.decode() if isinstance(k, bytes) else k

    names = [n for n in series if kind(n) == "gas_pressure_in_box"] if series else []
    if not names:
        return None
    fig, ax = plt.subplots(figsize=(6, 4))
    for name in names:
        ax.plot(series[name]["time"][:] * 1e3, series[name]["pressure"][:], label=name)
    ax.set_xlabel("time (ms)")
    ax.set_ylabel("mean gas pressure in the box (Pa)")
    ax.legend()
    ax.grid(alpha=0.3)
    return save(fig, os.path.join(out, "gas_pressure.png"))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out_dir", help="a run's --out directory (holding results.h5)")
    ap.add_argument("--frames", type=int, default=6)
    ap.add_argument("--png-dir")
    a = ap.parse_args()
    h5 = os.path.join(a.out_dir, "results.h5")
    if not os.path.exists(h5):
        sys.exit("plot_run.py: %s: no results.h5 there" % a.out_dir)
    out = a.png_dir or os.path.join(a.out_dir, "plots")
    os.makedirs(out, exist_ok=True)
    summary = None
    if os.path.exists(os.path.join(a.out_dir, "summary.json")):
        with open(os.path.join(a.out_dir, "summary.json")) as sf:
            summary = json.load(sf)
    written = []
    with h5py.File(h5, "r") as f:
        p = fill_curve(f, summary, out)
        written += [p] if p else []
        if "particles" in f and len(f["particles"]):
            written += particle_views(f, pick(sorted(f["particles"]), a.frames), out)
        if "fields" in f and len(f["fields"]):
            written += gas_views(f, pick(sorted(f["fields"]), a.frames), out)
            p = gas_pressure_series(f, out)
            written += [p] if p else []
            die = f.get("series/die")
            if p is None and die is not None and "region_min" in die.attrs:
                p = die_pressure(f, (die.attrs["region_min"], die.attrs["region_max"]), out)
                written += [p] if p else []
    for w in written:
        print(w)


if __name__ == "__main__":
    main()
