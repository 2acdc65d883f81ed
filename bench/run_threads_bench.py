#!/usr/bin/env python3
"""DEM threads on a shared machine: the 20k pour (bench/dem_pour_bench) on 1 thread, on 2 fixed
threads (dem.thread_team: fixed) and on 2 adaptive threads (dem.thread_team: adaptive, the
default), in three conditions, interleaved in one run:

  idle  nothing else runs (the script waits for the 1-minute load to fall below --quiet-load);
  busy  a busy loop at nice 19 in a session of its own (setsid), as another user's job would be:
        the kernel shares the CPU between sessions first (autogroups), so nice does not shield
        the DEM from it;
  cfd   a running cfd-node: the coordinator on a gas-heavy scene (bench/bubbling_bed with 200
        particles and 48 x 12 x 140 gas cells: its cfd-node computes ~98 % of the time), also in
        a session of its own.

With --die, each condition also runs the default die filling (configs/die_filling.yaml,
shortened by --die-set: a settle of 0.02 s and 0.03 s of the shoe) on dem.threads 1 and 2
(adaptive), and reports wall time and the dem-node's compute time from summary.json.

Each condition runs the three settings --reps times, interleaved, and keeps each setting's
fastest run (another process only ever slows a run down). Reported: seconds, ns per
particle-step, the speed-up over one thread, the team the adaptive run ended on and its probes.
The checks: 2 adaptive threads are never slower than 1 (ratio >= 1 - --tolerance, the
timing noise of one run on this machine), and >= 1.5x one thread when idle.
Writes bench/results/threads_latest.json and .md (or --out DIR).

Usage: /usr/bin/python3 bench/run_threads_bench.py [--bin build/ci/bin] [--particles 20000]
       [--steps 5000] [--reps 2] [--quick]
Python 3 standard library only.
"""
import argparse
import datetime
import json
import os
import signal
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SETTINGS = [("1", "fixed"), ("2", "fixed"), ("2", "adaptive")]


def loadavg():
    with open("/proc/loadavg") as f:
        return " ".join(f.read().split()[:3])


def wait_quiet(threshold, limit_s):
    t0 = time.monotonic()
    while time.monotonic() - t0 < limit_s:
        if float(loadavg().split()[0]) < threshold:
            return True
        time.sleep(5)
    return False


def start_load(kind, bindir, work):
    """Starts the condition's other process in a session of its own; returns it (or None)."""
    if kind == "idle":
        return None
    if kind == "busy":
        return subprocess.Popen(["nice", "-n", "19", "sh", "-c", "while :; do :; done"],
                                start_new_session=True)
    scene = os.path.join(ROOT, "bench", "bubbling_bed", "bubbling_bed.yaml")
    out = os.path.join(work, "cfd_load")
    cmd = [os.path.join(bindir, "coordinator"), scene, "--out", out, "--progress", "never",
           "--quiet", "--set", "scene.duration=5", "--set", "dem.particles.count=200",
           "--set", "gas.grid.cells=[48,12,140]", "--set", "output.particle_interval=0",
           "--set", "output.field_interval=0"]
    proc = subprocess.Popen(cmd, start_new_session=True, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    time.sleep(3)  # the nodes start and the gas steps begin
    if proc.poll() is not None:
        sys.exit("run_threads_bench: the cfd load (%s) exited at once" % " ".join(cmd))
    return proc


def stop_load(proc):
    if proc is None:
        return
    try:
        os.killpg(proc.pid, signal.SIGTERM)
    except ProcessLookupError:
        pass
    try:
        proc.wait(timeout=20)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()


def run_bench(bindir, work, args, threads, team, tag):
    path = os.path.join(work, "%s.json" % tag)
    cmd = [os.path.join(bindir, "dem_pour_bench"), "--particles", str(args.particles),
           "--steps", str(args.steps), "--threads", threads, "--team", team, "--json", path]
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    with open(path) as f:
        return json.load(f)


def run_die(bindir, work, threads, tag, extra):
    out = os.path.join(work, "die_%s" % tag)
    cmd = [os.path.join(bindir, "coordinator"), os.path.join(ROOT, "configs", "die_filling.yaml"),
           "--out", out, "--progress", "never", "--quiet", "--set", "dem.threads=%s" % threads]
    for kv in extra:
        cmd += ["--set", kv]
    t0 = time.monotonic()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    wall = time.monotonic() - t0
    with open(os.path.join(out, "summary.json")) as f:
        summary = json.load(f)
    dem = [n for n in summary["nodes"] if n["role"] == "dem"][0]
    return {"threads": threads, "wall_s": wall, "dem_compute_s": dem["compute_s"]}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--bin", default=os.path.join(ROOT, "build", "ci", "bin"))
    ap.add_argument("--particles", type=int, default=20000)
    ap.add_argument("--steps", type=int, default=5000)
    ap.add_argument("--reps", type=int, default=2)
    ap.add_argument("--conditions", default="idle,busy,cfd")
    ap.add_argument("--quiet-load", type=float, default=0.5)
    ap.add_argument("--tolerance", type=float, default=0.05,
                    help="timing noise allowed in 'never slower' (default 0.05)")
    ap.add_argument("--die", action="store_true", help="also the shortened die filling")
    ap.add_argument("--die-set", default="dem.particles.settle_time=0.02,scene.duration=0.03,"
                    "output.particle_interval=0,output.field_interval=0")
    ap.add_argument("--quick", action="store_true", help="2000 particles, 500 steps, 1 rep")
    ap.add_argument("--out", default=os.path.join(ROOT, "bench", "results"))
    args = ap.parse_args()
    if args.quick:
        args.particles, args.steps, args.reps = 2000, 500, 1
    conditions = args.conditions.split(",")
    work = tempfile.mkdtemp(prefix="granair-threads-")
    results = {"date": datetime.datetime.now().isoformat(timespec="seconds"),
               "particles": args.particles, "steps": args.steps, "reps": args.reps,
               "commit": subprocess.run(["git", "-C", ROOT, "rev-parse", "--short", "HEAD"],
                                        capture_output=True, text=True).stdout.strip(),
               "conditions": {}}
    for cond in conditions:
        if cond == "idle" and not wait_quiet(args.quiet_load, 300):
            print("run_threads_bench: load stayed above %.2f; 'idle' is measured at %s"
                  % (args.quiet_load, loadavg()))
        load = start_load(cond, args.bin, work)
        try:
            runs = {s: [] for s in SETTINGS}
            load_seen = []
            for rep in range(args.reps):
                for s in SETTINGS:
                    r = run_bench(args.bin, work, args, s[0], s[1], "%s_%s_%s_%d" % (cond, *s, rep))
                    runs[s].append(r)
                    load_seen.append(loadavg())
                    print("%-4s %s thread(s) %-8s %7.3f s  %6.1f ns/particle-step  load %s"
                          % (cond, s[0], s[1], r["seconds"], r["ns_per_particle_step"],
                             load_seen[-1]), flush=True)
            die = []
            if args.die:
                for threads in ("1", "2"):
                    d = run_die(args.bin, work, threads, "%s_%s" % (cond, threads),
                                args.die_set.split(","))
                    d["load"] = loadavg()
                    die.append(d)
                    print("%-4s die filling, dem.threads %s: %.1f s wall, DEM %.1f s  load %s"
                          % (cond, threads, d["wall_s"], d["dem_compute_s"], d["load"]),
                          flush=True)
        finally:
            stop_load(load)
        best = {s: min(runs[s], key=lambda r: r["seconds"]) for s in SETTINGS}
        one = best[SETTINGS[0]]["seconds"]
        results["conditions"][cond] = {
            "load": load_seen,
            "settings": [{"threads": int(s[0]), "team": s[1],
                          "seconds": best[s]["seconds"],
                          "seconds_all": [r["seconds"] for r in runs[s]],
                          "ns_per_particle_step": best[s]["ns_per_particle_step"],
                          "speedup_over_one": one / best[s]["seconds"],
                          "team_stats": best[s].get("team", {})} for s in SETTINGS],
            "die_filling": die}
    checks = []
    for cond, c in results["conditions"].items():
        adaptive = c["settings"][2]["speedup_over_one"]
        checks.append({"condition": cond, "check": "2 adaptive never slower than 1",
                       "value": adaptive, "pass": adaptive >= 1 - args.tolerance})
        if cond == "idle":
            checks.append({"condition": cond, "check": "2 adaptive >= 1.5x 1 thread",
                           "value": adaptive, "pass": adaptive >= 1.5})
    results["checks"] = checks
    os.makedirs(args.out, exist_ok=True)
    stem = os.path.join(args.out, "threads_quick" if args.quick else "threads_latest")
    lines = ["# DEM threads on a shared machine (%s, commit %s)" % (results["date"], results["commit"]),
             "",
             "The pour of %d spheres, %d steps, fastest of %d interleaved runs per setting "
             "(`/usr/bin/python3 bench/run_threads_bench.py`)." % (args.particles, args.steps, args.reps),
             "",
             "| Condition | 1 thread | 2 threads, fixed | 2 threads, adaptive | adaptive: last team, probes | load (1, 5, 15 min) |",
             "|---|---:|---:|---:|---|---|"]
    for cond, c in results["conditions"].items():
        s = c["settings"]
        t = s[2]["team_stats"]
        cells = ["%.2f s (%.1f ns)" % (x["seconds"], x["ns_per_particle_step"]) for x in s[:1]]
        cells += ["%.2f s, **%.2f×**" % (x["seconds"], x["speedup_over_one"]) for x in s[1:]]
        lines.append("| %s | %s | %s | %s | %s thread(s), %s probes | %s |"
                     % (cond, cells[0], cells[1], cells[2], t.get("last", "?"),
                        t.get("probes", "?"), c["load"][-1]))
    lines += ["", "×: speed over one thread (its time over theirs).", ""]
    if args.die:
        lines += ["The default die filling, shortened (`--set %s`), wall time (DEM compute time):"
                  % " --set ".join(args.die_set.split(",")), "",
                  "| Condition | dem.threads 1 | dem.threads 2 (adaptive) | speed-up |",
                  "|---|---:|---:|---:|"]
        for cond, c in results["conditions"].items():
            d = c["die_filling"]
            lines.append("| %s | %.1f s (%.1f s) | %.1f s (%.1f s) | **%.2f×** |"
                         % (cond, d[0]["wall_s"], d[0]["dem_compute_s"], d[1]["wall_s"],
                            d[1]["dem_compute_s"], d[0]["wall_s"] / d[1]["wall_s"]))
            checks.append({"condition": cond, "check": "die filling, 2 threads never slower",
                           "value": d[0]["wall_s"] / d[1]["wall_s"],
                           "pass": d[0]["wall_s"] / d[1]["wall_s"] >= 1 - args.tolerance})
        lines.append("")
    for ch in checks:
        lines.append("- %s, %s: %.2f× — %s" % (ch["condition"], ch["check"], ch["value"],
                                                "met" if ch["pass"] else "**not met**"))
    with open(stem + ".md", "w") as f:
        f.write("\n".join(lines) + "\n")
    with open(stem + ".json", "w") as f:
        json.dump(results, f, indent=2)
    print("\n".join(lines))
    return 0 if all(ch["pass"] for ch in checks) else 1


if __name__ == "__main__":
    sys.exit(main())
