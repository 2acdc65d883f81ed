#!/usr/bin/env python3
"""Shoe-speed study of die filling, in air and in vacuum, for two powders (bench/die_filling.md).

Every run is the slab die-filling scene (configs/die_filling_slab.yaml, or
configs/die_filling_slab_vacuum.yaml; the 3-D die's ensembles are bench/die_filling_ensemble.py) with the --set overrides of bench/die_filling/variants.py: the shoe's speed, and for the
"coarse" regime 0.5 mm glass instead of the 0.2 mm light powder. What it does, per regime:
  1. settles the powder in the shoe once (the vacuum scene with its settle time, for one
     coupling interval) and writes the settled positions (the tick-0 frame) as a CSV;
  2. runs the shoe at each speed from those positions (dem.particles.positions_file), in air and
     in vacuum, to 20 ms after the shoe has left the die, and reads the fill ratio delta from
     summary.json (the die's mass over a full die at the bulk density of the settled powder);
  3. fits delta = (v_c / v)^n to the speeds where the die is not full (delta < --full, 0.95) by
     least squares on ln delta = n ln v_c - n ln v, and reports v_c and n;
  4. compares the particles' terminal velocity in air (Schiller-Naumann) with the free-fall speed
     over the die depth, sqrt(2 g H): below it, air matters; far above it, the powder is
     "air-inert" and air and vacuum should give the same delta.
Writes bench/results/shoe_speed_latest.{json,md,png} (or --out DIR); each run's delta is saved
as it finishes (--work DIR/runs.json), and a rerun with the same --work skips the runs it holds.

Usage: /usr/bin/python3 bench/run_shoe_speed.py [--bin build/dev/bin] [--regimes fine,coarse]
       [--speeds 0.08,0.12,0.18,0.27,0.4,0.6] [--jobs 2] [--work DIR] [--out DIR]
Needs python3-h5py (the settled positions) and python3-matplotlib (the plot).
"""
import argparse
import concurrent.futures
import datetime
import json
import os
import sys
import threading
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "bench", "die_filling"))
import power_law  # noqa: E402
import runner  # noqa: E402
import variants  # noqa: E402

AIR = os.path.join(ROOT, "configs", "die_filling_slab.yaml")
VACUUM = os.path.join(ROOT, "configs", "die_filling_slab_vacuum.yaml")
SETTLE_S = 0.08  # the scene's dem.particles.settle_time




def settle(bindir, regime, work, threads):
    """Settles the regime's powder once; returns the CSV of its tick-0 positions (by id)."""
    csv = os.path.join(work, "settled_%s.csv" % regime)
    if os.path.exists(csv):
        return csv
    out = os.path.join(work, "settle_%s" % regime)
    sets = variants.overrides(regime=regime, gas=False, settle_time=SETTLE_S, end=1e-4)
    runner.run(bindir, VACUUM, sets, out, threads)
    return runner.write_settled(out, csv)


def plot(res, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    colours = {"fine": "tab:blue", "coarse": "tab:red"}
    for regime, r in res["regimes"].items():
        for medium, marker, style in (("air", "o", "-"), ("vacuum", "s", "--")):
            pts = sorted((row["speed"], row["delta"]) for row in r["runs"] if row["medium"] == medium)
            if not pts:
                continue
            ax.plot([p[0] for p in pts], [p[1] for p in pts], marker, color=colours[regime],
                    mfc="none" if medium == "vacuum" else colours[regime],
                    label="%s, %s" % (regime, medium))
            f = r["fit"].get(medium)
            if f:
                ax.plot(*power_law.curve(f, max(f["v_c"], min(p[0] for p in pts)),
                                         max(p[0] for p in pts)), style,
                        color=colours[regime], lw=1,
                        label="fit: v_c = %.3f m/s, n = %.2f" % (f["v_c"], f["n"]))
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("shoe speed v (m/s)")
    ax.set_ylabel("fill ratio delta")
    ax.set_title("Die filling: delta = (v_c / v)^n")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bin", default=os.path.join(ROOT, "build", "dev", "bin"))
    ap.add_argument("--regimes", default="fine,coarse")
    ap.add_argument("--speeds", default="0.08,0.12,0.18,0.27,0.4,0.6", help="m/s")
    ap.add_argument("--full", type=float, default=0.95, help="delta at or above it: a full die")
    ap.add_argument("--jobs", type=int, default=2, help="runs at once (each DEM on one thread)")
    ap.add_argument("--work", default=os.path.join("/tmp", "granair-shoe-speed"))
    ap.add_argument("--out", default=os.path.join(ROOT, "bench", "results"))
    a = ap.parse_args()
    os.makedirs(a.work, exist_ok=True)
    speeds = [float(s) for s in a.speeds.split(",")]
    regimes = a.regimes.split(",")
    threads = 1 if a.jobs > 1 else 2

    db_path = os.path.join(a.work, "runs.json")
    db = json.load(open(db_path)) if os.path.exists(db_path) else {}
    lock = threading.Lock()
    t_start = time.monotonic()

    def one(regime, medium, speed, csv):
        key = "%s/%s/%g" % (regime, medium, speed)
        if key in db:
            return key
        out = os.path.join(a.work, key.replace("/", "_"))
        sets = variants.overrides(speed=speed, regime=regime, positions=csv, gas=medium == "air")
        summary, wall, argv = runner.run(a.bin, AIR if medium == "air" else VACUUM, sets, out, threads)
        row = {"regime": regime, "medium": medium, "speed": speed,
               "delta": summary["fill_ratio"]["value"],
               "bulk_density_kg_m3": summary["fill_ratio"]["bulk_density_kg_m3"],
               "simulated_s": summary["sim_time_reached_s"], "wall_s": wall,
               "command": " ".join(argv[:1] + [os.path.relpath(argv[1], ROOT)] + argv[2:])}
        with lock:
            db[key] = row
            with open(db_path + ".tmp", "w") as f:
                json.dump(db, f, indent=1)
            os.replace(db_path + ".tmp", db_path)
            print("[%6.0f s] %-28s delta = %.3f  (%.0f s)" % (time.monotonic() - t_start, key,
                                                            row["delta"], wall), flush=True)
        return key

    csvs = {}
    for regime in regimes:
        print("settling the %s powder ..." % regime, flush=True)
        csvs[regime] = settle(a.bin, regime, a.work, 2)
    jobs = [(r, m, v) for r in regimes for v in sorted(speeds) for m in ("air", "vacuum")]
    # The slowest (longest) runs first, so the pool ends evenly.
    jobs.sort(key=lambda j: -variants.duration(j[2]) * (3 if j[0] == "fine" else 1))
    with concurrent.futures.ThreadPoolExecutor(max_workers=a.jobs) as pool:
        for fut in [pool.submit(one, r, m, v, csvs[r]) for r, m, v in jobs]:
            fut.result()

    res = {"date": datetime.date.today().isoformat(), "command": " ".join(sys.argv),
           "full_threshold": a.full, "regimes": {}}
    for regime in regimes:
        p = variants.REGIMES[regime]
        rows = [row for row in db.values() if row["regime"] == regime and row["speed"] in speeds]
        r = {"radius_m": p["radius"], "density_kg_m3": p["density"], "count": p["count"],
             "slab_m": variants.slab_thickness(regime, p["count"]),
             "terminal_velocity_m_s": variants.terminal_velocity(p["radius"], p["density"]),
             "free_fall_m_s": variants.free_fall_speed(), "runs": sorted(rows, key=lambda x: (x["medium"], x["speed"])),
             "fit": {}}
        for medium in ("air", "vacuum"):
            r["fit"][medium] = power_law.fit([(x["speed"], x["delta"]) for x in rows if x["medium"] == medium], a.full)
        res["regimes"][regime] = r
    os.makedirs(a.out, exist_ok=True)
    with open(os.path.join(a.out, "shoe_speed_latest.json"), "w") as f:
        json.dump(res, f, indent=1)
    plot(res, os.path.join(a.out, "shoe_speed_latest.png"))

    lines = ["# Die filling: fill ratio against shoe speed (%s)" % res["date"], "",
             "`/usr/bin/python3 bench/run_shoe_speed.py %s`: the slab scene with "
             "bench/die_filling/variants.py's overrides; each run's command is in "
             "shoe_speed_latest.json. delta = the die's mass over a full die at the settled bulk "
             "density; fit delta = (v_c/v)^n over the runs with delta < %.2f." % (" ".join(sys.argv[1:]), a.full), ""]
    for regime, r in res["regimes"].items():
        lines += ["## %s: d = %.1f mm, %.0f kg/m^3, %d particles, slab %.2f mm" % (
                      regime, 2e3 * r["radius_m"], r["density_kg_m3"], r["count"], 1e3 * r["slab_m"]), "",
                  "Terminal velocity in air %.2f m/s against sqrt(2 g H) = %.2f m/s over the 10 mm die: %s." % (
                      r["terminal_velocity_m_s"], r["free_fall_m_s"],
                      "air matters" if r["terminal_velocity_m_s"] < 2 * r["free_fall_m_s"] else "air-inert"), "",
                  "| shoe speed (m/s) | delta, air | delta, vacuum | air / vacuum |", "|---|---|---|---|"]
        by = {(x["medium"], x["speed"]): x["delta"] for x in r["runs"]}
        for v in sorted(speeds):
            da, dv = by.get(("air", v)), by.get(("vacuum", v))
            lines.append("| %g | %s | %s | %s |" % (v, "%.3f" % da if da is not None else "",
                                                   "%.3f" % dv if dv is not None else "",
                                                   "%.3f" % (da / dv) if da and dv else ""))
        lines += ["", "| medium | v_c (m/s) | n | R^2 | points fitted |", "|---|---|---|---|---|"]
        for medium in ("air", "vacuum"):
            f = r["fit"][medium]
            lines.append("| %s | %s |" % (medium, "%.3f | %.2f | %.3f | %d" % (f["v_c"], f["n"], f["r2"], f["points"])
                                          if f else "no fit: fewer than 2 speeds with delta < %.2f, or delta not falling | | |" % a.full))
        lines.append("")
    with open(os.path.join(a.out, "shoe_speed_latest.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
