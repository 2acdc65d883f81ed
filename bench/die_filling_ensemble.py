#!/usr/bin/env python3
"""Ensembles of the 3-D die filling: fill ratio against shoe speed with confidence intervals.

Every run is the default scene (configs/die_filling.yaml, or configs/die_filling_vacuum.yaml)
with --set overrides (printed in the JSON report, so each run is reproducible with the
coordinator alone): the shoe's speed, the coarse-grain ratio l, the die's width W (the die and
the shoe are W wide across the shoe's motion; the particle count scales with W) and the seed of
the initial packing. Per (l, W, seed) it
  1. settles the powder in the shoe once (the vacuum scene, its settle time, one coupling
     interval) and keeps the settled parcels (the tick-0 frame) as a CSV;
  2. runs the shoe at each speed from that packing, in air and in vacuum, until the shoe has
     left the die and the last particles have landed, and reads the fill ratio delta from
     summary.json (the die's mass over a full die at the settled bulk density).
Air and vacuum start from the same packing, so their difference is paired by seed. Per
(l, W, medium, speed) it reports the mean delta with a 95 % confidence interval (Student t over
the seeds), per speed the paired difference air - vacuum with its interval, and per medium the
fit delta = (v_c / v)^n (least squares on ln delta = n ln v_c - n ln v over every run with
delta < --full) with 95 % intervals on v_c and n from a bootstrap over the seeds (the seeds
resampled with replacement, the same resample for air and vacuum, so the interval of
v_c(air) - v_c(vacuum) is paired too). An effect is "significant" when its interval excludes 0.

Writes OUT/die_filling_ensemble_latest.{json,md,png}; each run's delta is saved as it finishes
(WORK/runs.json) and a rerun with the same --work skips the runs it holds.

Usage: /usr/bin/python3 bench/die_filling_ensemble.py [--bin build/ci/bin] [--grain 3]
       [--width 0.005] [--seeds 1,2,3,4,5] [--speeds 0.12,0.2,0.3] [--jobs 1]
       [--work DIR] [--out bench/results]
Needs python3-h5py, python3-numpy and python3-matplotlib.
"""
import argparse
import concurrent.futures
import datetime
import json
import math
import os
import random
import sys
import threading
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "bench", "die_filling"))
import power_law  # noqa: E402
import runner  # noqa: E402
import variants  # noqa: E402  (the slab's overrides)

SCENES = {"die": (os.path.join(ROOT, "configs", "die_filling.yaml"),
                  os.path.join(ROOT, "configs", "die_filling_vacuum.yaml")),
          "slab": (os.path.join(ROOT, "configs", "die_filling_slab.yaml"),
                   os.path.join(ROOT, "configs", "die_filling_slab_vacuum.yaml"))}

# The scene's geometry (configs/die_filling.yaml): the die is x in [0, 10] mm, y in [0, W],
# z in [-10, 0] mm; the shoe's inside is x in [-13, -1] mm at t = 0, y in [0, W].
SETTLE_S = 0.08            # the scene's dem.particles.settle_time
RAMP_S = 0.02              # the shoe reaches its speed in 20 ms
SHOE_BACK_INNER_X = -0.013
DIE_FAR_X = 0.010
COUNT_PER_M = 180000 / 0.010  # the scene's particles per metre of width
INTERVAL_S = 1e-4          # the scene's coupling interval

# Two-sided 97.5 % quantiles of Student's t by degrees of freedom.
T975 = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776, 5: 2.571, 6: 2.447, 7: 2.365, 8: 2.306,
        9: 2.262, 10: 2.228, 12: 2.179, 15: 2.131, 20: 2.086, 30: 2.042}


def t975(dof):
    keys = sorted(T975)
    return T975[max(k for k in keys if k <= dof)] if dof >= 1 else float("nan")


def duration(speed):
    """Until the shoe's back wall has passed the die's far edge, plus 20 ms for the last
    particles to land (the ramp covers RAMP_S / 2 at the final speed), whole intervals."""
    t = RAMP_S / 2 + (DIE_FAR_X - SHOE_BACK_INNER_X) / speed + 0.02
    return math.ceil(t / INTERVAL_S - 1e-6) * INTERVAL_S


def geometry(width, gas):
    """--set overrides that make the die and the shoe `width` wide (y in [0, width])."""
    w, h = width, width / 2
    vec = lambda x, y, z: "[%.6g, %.6g, %.6g]" % (x, y, z)
    sets = ["dem.particles.count=%d" % round(COUNT_PER_M * w)]
    # walls: 0 table_left, 1 table_right (y: the die plus 3 mm either side), 2 table_near,
    # 3 table_far, 4 die_floor, 5 shoe_back, 6 shoe_front, 7 shoe_near, 8 shoe_far.
    for i, x in ((0, -0.008), (1, 0.018)):
        sets += ["walls[%d].centre=%s" % (i, vec(x, h, -0.0055)),
                 "walls[%d].half_extents=%s" % (i, vec(0.008, h + 0.003, 0.0055))]
    sets += ["walls[3].centre=%s" % vec(0.005, w + 0.0015, -0.0055),
             "walls[4].centre=%s" % vec(0.005, h, -0.0105),
             "walls[4].half_extents=%s" % vec(0.005, h, 0.0005)]
    for i, x in ((5, -0.0135), (6, -0.0005)):
        sets += ["walls[%d].centre=%s" % (i, vec(x, h, 0.01055)),
                 "walls[%d].half_extents=%s" % (i, vec(0.0005, h + 0.001, 0.0105))]
    sets += ["walls[8].centre=%s" % vec(-0.007, w + 0.0005, 0.01055)]
    sets += ["output.probes[0].max=%s" % vec(0.01, w, 0),
             "output.probes[1].max=%s" % vec(-0.002, w - 0.001, 0.008)]
    if gas:
        sets += ["output.probes[2].max=%s" % vec(0.01, w, 0),
                 "gas.grid.cells=[42, %d, 32]" % round((w + 0.004) / 1e-3),
                 "gas.grid.max=%s" % vec(0.027, w + 0.002, 0.021)]
    return sets




def common(grain, width, gas):
    return ["dem.threads=1", "dem.coarse_grain=%d" % grain] + geometry(width, gas)


_SETTLE_LOCKS = {}
_SETTLE_LOCKS_GUARD = threading.Lock()


def settle(bindir, scene, grain, width, seed, work):
    """Settles the powder of seed `seed` once; returns the CSV of its tick-0 parcels (by id).
    With --jobs > 1 the runs of one seed wait for its one settle instead of starting another."""
    tag = "%s_l%d_w%g_s%d" % (scene, grain, width * 1e3, seed)
    with _SETTLE_LOCKS_GUARD:
        lock = _SETTLE_LOCKS.setdefault(tag, threading.Lock())
    with lock:
        return _settle(bindir, scene, grain, width, seed, work, tag)


def _settle(bindir, scene, grain, width, seed, work, tag):
    csv = os.path.join(work, "settled_%s.csv" % tag)
    if os.path.exists(csv):
        return csv
    out = os.path.join(work, "settle_%s" % tag)
    if scene == "slab":
        sets = ["dem.threads=1"] + variants.overrides(
            regime="fine", gas=False, settle_time=SETTLE_S, end=INTERVAL_S, thickness=width)
    else:
        sets = common(grain, width, False) + [
            "dem.particles.settle_time=%g" % SETTLE_S, "scene.duration=%g" % INTERVAL_S,
            "dem.particles.region.max=[-0.0011, %.6g, 0.0199]" % (width - 0.0001)]
    sets += ["dem.particles.seed=%d" % seed, "output.particle_interval=125"]
    runner.run(bindir, SCENES[scene][1], sets, out)
    return runner.write_settled(out, csv)


def run_sets(scene, grain, width, speed, csv, gas):
    if scene == "slab":
        return ["dem.threads=1"] + variants.overrides(speed=speed, regime="fine", positions=csv,
                                                      gas=gas, thickness=width)
    motion = "[{time: 0, velocity: [0, 0, 0]}, {time: %g, velocity: [%.6g, 0, 0]}]" % (RAMP_S,
                                                                                      speed)
    return common(grain, width, gas) + [
        "scene.duration=%.4f" % duration(speed), "bodies[0].motion=" + motion,
        "dem.particles.positions_file=" + csv, "dem.particles.settle_time=0",
        # Settled parcels press a little into the shoe's walls and the table.
        "dem.particles.region.min=[-0.0131, -0.0002, -0.0001]",
        "dem.particles.region.max=[-0.0009, %.6g, 0.021]" % (width + 0.0002)]


def mean_ci(values):
    n = len(values)
    m = sum(values) / n
    if n < 2:
        return m, float("nan"), float("nan")
    sd = math.sqrt(sum((v - m) ** 2 for v in values) / (n - 1))
    return m, sd, t975(n - 1) * sd / math.sqrt(n)


def percentile(xs, q):
    xs = sorted(xs)
    k = (len(xs) - 1) * q
    lo, hi = math.floor(k), math.ceil(k)
    return xs[lo] + (xs[hi] - xs[lo]) * (k - lo)


def analyse(rows, seeds, speeds, full, resamples=2000):
    """rows: {(medium, speed, seed): delta}. Returns per-speed statistics and the fits."""
    out = {"speeds": [], "fit": {}}
    for v in speeds:
        entry = {"speed": v}
        for medium in ("air", "vacuum"):
            d = [rows[(medium, v, s)] for s in seeds if (medium, v, s) in rows]
            if d:
                m, sd, half = mean_ci(d)
                entry[medium] = {"mean": m, "sd": sd, "ci95": half, "runs": len(d)}
        paired = [rows[("air", v, s)] - rows[("vacuum", v, s)] for s in seeds
                  if ("air", v, s) in rows and ("vacuum", v, s) in rows]
        if paired:
            m, sd, half = mean_ci(paired)
            entry["air_minus_vacuum"] = {"mean": m, "sd": sd, "ci95": half, "pairs": len(paired),
                                         "significant": bool(abs(m) > half)}
        out["speeds"].append(entry)
    complete = [s for s in seeds if all((m, v, s) in rows for m in ("air", "vacuum")
                                        for v in speeds)]
    out["fit"] = fit_law(rows, complete, speeds, out["speeds"], full, resamples)
    # The law through the two slowest speeds a medium leaves partly empty: v_c is where delta
    # reaches 1, so this local fit extrapolates least; it differs from the global one where
    # ln delta is not linear in ln v.
    for medium in ("air", "vacuum"):
        partial = [e["speed"] for e in out["speeds"]
                   if medium in e and e[medium]["mean"] < full][:2]
        if len(partial) == 2 and len(partial) < len(speeds):
            out.setdefault("fit_slowest", {})[medium] = partial
    if "fit_slowest" in out:
        sub = sorted(set(v for vs in out["fit_slowest"].values() for v in vs))
        out["fit_slowest"] = fit_law(rows, complete, sub, out["speeds"], full, resamples)
        out["fit_slowest"]["speeds"] = sub
    out["seeds_in_fit"] = complete
    return out


def fit_law(rows, complete, speeds, per_speed, full, resamples):
    """The fit delta = (v_c/v)^n over `speeds` per medium, bootstrap intervals over the seeds
    `complete` (the same resample for air and vacuum), and each speed's residual."""
    res = {}
    fits = {}
    for medium in ("air", "vacuum"):
        fits[medium] = power_law.fit([(v, rows[(medium, v, s)]) for s in complete for v in speeds], full)
    rng = random.Random(1)
    boot = {"air": [], "vacuum": [], "diff_v_c": [], "diff_n": []}
    if len(complete) >= 2:
        for _ in range(resamples):
            pick = [rng.choice(complete) for _ in complete]
            f = {m: power_law.fit([(v, rows[(m, v, s)]) for s in pick for v in speeds], full)
                 for m in ("air", "vacuum")}
            for m in ("air", "vacuum"):
                if f[m]:
                    boot[m].append(f[m])
            if f["air"] and f["vacuum"]:
                boot["diff_v_c"].append(f["air"]["v_c"] - f["vacuum"]["v_c"])
                boot["diff_n"].append(f["air"]["n"] - f["vacuum"]["n"])
    for medium in ("air", "vacuum"):
        f = fits[medium]
        if f and len(boot[medium]) > 100:
            for key in ("v_c", "n"):
                xs = [b[key] for b in boot[medium]]
                f[key + "_ci95"] = [percentile(xs, 0.025), percentile(xs, 0.975)]
        if f:
            # Lack of fit: the law against each speed's mean. The bootstrap intervals hold the
            # seeds' scatter only; where a mean misses the law by more than its own interval,
            # the law's form, not the seeds, limits what v_c and n say.
            f["residuals"] = []
            for e in per_speed:
                m = e.get(medium)
                if e["speed"] in speeds and m and 0 < m["mean"] < full:
                    law = (f["v_c"] / e["speed"]) ** f["n"]
                    f["residuals"].append({"speed": e["speed"], "relative": m["mean"] / law - 1,
                                           "within_ci": bool(abs(m["mean"] - law) <= m["ci95"])})
            f["law_within_scatter"] = all(r["within_ci"] for r in f["residuals"])
        res[medium] = f
    for key in ("diff_v_c", "diff_n"):
        if len(boot[key]) > 100 and fits["air"] and fits["vacuum"]:
            lo, hi = percentile(boot[key], 0.025), percentile(boot[key], 0.975)
            name = key[5:]
            res["air_minus_vacuum_" + name] = {
                "value": fits["air"][name] - fits["vacuum"][name], "ci95": [lo, hi],
                "significant": bool(lo > 0 or hi < 0)}
    return res


def plot(res, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    colours = ["tab:blue", "tab:red", "tab:green", "tab:purple"]
    for k, (name, r) in enumerate(sorted(res["cases"].items())):
        c = colours[k % len(colours)]
        for medium, marker, style in (("air", "o", "-"), ("vacuum", "s", "--")):
            pts = [(e["speed"], e[medium]) for e in r["speeds"] if medium in e]
            if not pts:
                continue
            ax.errorbar([p[0] for p in pts], [p[1]["mean"] for p in pts],
                        yerr=[p[1]["ci95"] if p[1]["ci95"] == p[1]["ci95"] else 0 for p in pts],
                        fmt=marker, color=c, mfc="none" if medium == "vacuum" else c, capsize=3,
                        label="%s, %s" % (name, medium))
            v0, v1 = min(p[0] for p in pts), max(p[0] for p in pts)
            for key, line, what in (("fit", style, "fit"), ("fit_slowest", ":", "two slowest")):
                f = (r.get(key) or {}).get(medium)
                if f:
                    ax.plot(*power_law.curve(f, v0, v1), line, color=c, lw=1,
                            label="%s: v_c = %.3f m/s, n = %.2f" % (what, f["v_c"], f["n"]))
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("shoe speed v (m/s)")
    ax.set_ylabel("fill ratio delta (mean, 95 % CI over seeds)")
    ax.set_title("3-D die filling: delta = (v_c / v)^n")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def fmt_ci(e):
    return "%.3f ± %.3f" % (e["mean"], e["ci95"]) if e["ci95"] == e["ci95"] else "%.3f" % e["mean"]


def markdown(res):
    lines = ["# 3-D die filling: ensembles (%s)" % res["date"], "",
             "`%s`; load at the start: %s. delta = the die's mass over a full die at the "
             "settled bulk density; mean ± the 95 %% confidence half-width over the seeds "
             "(Student t); air - vacuum paired by seed (the same packing); fit delta = "
             "(v_c/v)^n over every run with delta < %g, intervals from %d bootstrap resamples "
             "of the seeds." % (res["command"], res["load"], res["full_threshold"],
                                res["resamples"]), ""]
    for name, r in sorted(res["cases"].items()):
        lines += ["## %s" % name, "",
                  "| shoe speed (m/s) | delta, air | delta, vacuum | air - vacuum | significant |",
                  "|---|---|---|---|---|"]
        for e in r["speeds"]:
            d = e.get("air_minus_vacuum")
            lines.append("| %g | %s | %s | %s | %s |" % (
                e["speed"], fmt_ci(e["air"]) if "air" in e else "-",
                fmt_ci(e["vacuum"]) if "vacuum" in e else "-",
                fmt_ci(d) if d else "-", ("yes" if d["significant"] else "no") if d else "-"))
        for fkey, title in (("fit", "over every speed"),
                            ("fit_slowest", "through the two slowest speeds")):
            law = r.get(fkey)
            if not law:
                continue
            lines += ["", "Fit %s%s:" % (title, " (%s m/s)" % ", ".join(
                "%g" % v for v in law["speeds"]) if "speeds" in law else ""), "",
                "| medium | v_c (m/s) | 95 % CI | n | 95 % CI | runs fitted |",
                "|---|---|---|---|---|---|"]
            for medium in ("air", "vacuum"):
                f = law.get(medium)
                if not f:
                    lines.append("| %s | - | - | - | - | - |" % medium)
                    continue
                ci = lambda k: ("[%.3f, %.3f]" % tuple(f[k])) if k in f else "-"
                lines.append("| %s | %.3f | %s | %.2f | %s | %d |" % (
                    medium, f["v_c"], ci("v_c_ci95"), f["n"], ci("n_ci95"), f["points"]))
            for medium in ("air", "vacuum"):
                f = law.get(medium)
                if f and len(f.get("residuals", [])) > 2:
                    lines.append("")
                    lines.append("Residuals, %s (mean / law - 1): %s; %s." % (
                        medium, ", ".join("%g m/s %+.1f %%" % (x["speed"], 100 * x["relative"])
                                          for x in f["residuals"]),
                        "every mean within its 95 % interval of the law"
                        if f["law_within_scatter"] else "the law misses some means by more "
                        "than their intervals, so the intervals on v_c and n (the seeds' "
                        "scatter) understate their uncertainty"))
            for key, unit in (("v_c", " m/s"), ("n", "")):
                d = law.get("air_minus_vacuum_" + key)
                if d:
                    lines.append("")
                    lines.append("Air - vacuum, %s: %.3f%s, 95 %% CI [%.3f, %.3f]: %s." % (
                        key, d["value"], unit, d["ci95"][0], d["ci95"][1],
                        "significant" if d["significant"] else "not significant"))
        lines += ["", "Wall time: %.0f s over %d runs (mean %.0f s air, %.0f s vacuum)." % (
            r["wall_s"], r["runs"], r["mean_wall_s"].get("air", 0),
            r["mean_wall_s"].get("vacuum", 0)), ""]
    return "\n".join(lines) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bin", default=os.path.join(ROOT, "build", "ci", "bin"))
    ap.add_argument("--scene", choices=sorted(SCENES), default="die",
                    help="die: the 3-D die; slab: the quick slab variant (grain 1)")
    ap.add_argument("--grain", default="3", help="coarse-grain ratios, comma-separated")
    ap.add_argument("--width", default="0.005", help="die widths W (m), comma-separated")
    ap.add_argument("--seeds", default="1,2,3,4,5")
    ap.add_argument("--speeds", default="0.12,0.2,0.3", help="m/s")
    ap.add_argument("--full", type=float, default=0.95, help="delta at or above it: a full die")
    ap.add_argument("--jobs", type=int, default=1, help="runs at once (each DEM on one thread)")
    ap.add_argument("--resamples", type=int, default=2000)
    ap.add_argument("--work", default=os.path.join("/tmp", "granair-die-ensemble"))
    ap.add_argument("--out", default=os.path.join(ROOT, "bench", "results"))
    a = ap.parse_args()
    os.makedirs(a.work, exist_ok=True)
    grains = [int(g) for g in a.grain.split(",")]
    widths = [float(w) for w in a.width.split(",")]
    seeds = [int(s) for s in a.seeds.split(",")]
    speeds = sorted(float(s) for s in a.speeds.split(","))
    load = open("/proc/loadavg").read().split()[:3]

    db_path = os.path.join(a.work, "runs.json")
    db = json.load(open(db_path)) if os.path.exists(db_path) else {}
    lock = threading.Lock()
    t_start = time.monotonic()

    def one(grain, width, seed, medium, speed):
        key = "%s/l%d/w%g/%s/%g/s%d" % (a.scene, grain, width * 1e3, medium, speed, seed)
        if key in db:
            return
        csv = settle(a.bin, a.scene, grain, width, seed, a.work)
        out = os.path.join(a.work, key.replace("/", "_"))
        summary, wall, argv = runner.run(a.bin, SCENES[a.scene][0 if medium == "air" else 1],
                                          run_sets(a.scene, grain, width, speed, csv,
                                                   medium == "air"), out)
        row = {"scene": a.scene, "grain": grain, "width_m": width, "seed": seed, "medium": medium, "speed": speed,
               "delta": summary["fill_ratio"]["value"],
               "bulk_density_kg_m3": summary["fill_ratio"]["bulk_density_kg_m3"],
               "parcels": summary["particles"]["count"],
               "represents": summary["particles"].get("represents"), "wall_s": wall,
               "warnings": summary.get("scene_warnings", []),
               "command": " ".join([os.path.relpath(argv[0], ROOT),
                                    os.path.relpath(argv[1], ROOT)] +
                                   ["'%s'" % x if " " in x else x for x in argv[2:]])}
        with lock:
            db[key] = row
            with open(db_path + ".tmp", "w") as f:
                json.dump(db, f, indent=1)
            os.replace(db_path + ".tmp", db_path)
            print("[%6.0f s] %-30s delta = %.3f  (%.0f s)" % (time.monotonic() - t_start, key,
                                                            row["delta"], wall), flush=True)

    # Seed by seed, so that an interrupted study has whole seeds; the slow runs first.
    jobs = [(g, w, s, m, v) for g in grains for w in widths for s in seeds
            for v in speeds for m in ("air", "vacuum")]
    with concurrent.futures.ThreadPoolExecutor(max_workers=a.jobs) as pool:
        for fut in [pool.submit(one, *j) for j in jobs]:
            fut.result()

    res = {"date": datetime.date.today().isoformat(), "command": " ".join(
        ["/usr/bin/python3", os.path.relpath(sys.argv[0], ROOT)] + sys.argv[1:]),
        "load": " ".join(load), "full_threshold": a.full, "resamples": a.resamples, "cases": {}}
    for g in grains:
        for w in widths:
            name = "%s, l = %d, W = %g mm" % ("3-D die" if a.scene == "die" else "slab", g,
                                              w * 1e3)
            sel = [r for r in db.values() if r.get("scene", "die") == a.scene
                   and r["grain"] == g and r["width_m"] == w
                   and r["seed"] in seeds and r["speed"] in speeds]
            rows = {(r["medium"], r["speed"], r["seed"]): r["delta"] for r in sel}
            case = analyse(rows, seeds, speeds, a.full, a.resamples)
            case["runs"] = len(sel)
            case["wall_s"] = sum(r["wall_s"] for r in sel)
            case["mean_wall_s"] = {m: sum(r["wall_s"] for r in sel if r["medium"] == m) /
                                   max(1, sum(1 for r in sel if r["medium"] == m))
                                   for m in ("air", "vacuum")}
            case["parcels"] = sorted(set(r["parcels"] for r in sel))
            case["commands"] = [r["command"] for r in sel[:2]]
            res["cases"][name] = case
    os.makedirs(a.out, exist_ok=True)
    base = os.path.join(a.out, "die_filling_ensemble_%slatest" % ("" if a.scene == "die" else
                                                                  "slab_"))
    with open(base + ".json", "w") as f:
        json.dump(res, f, indent=1)
    plot(res, base + ".png")
    with open(base + ".md", "w") as f:
        f.write(markdown(res))
    print(markdown(res))


if __name__ == "__main__":
    main()
