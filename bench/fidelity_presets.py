#!/usr/bin/env python3
"""scene.fidelity's presets (quick, design, reference) measured: the default die filling in air
(configs/die_filling.yaml, whole) and the trade study's hopper (bench/trade_study.py, whose
dem.dt: auto lets the preset choose the DEM step), each run under every preset, with the error
against the reference preset and the speed-up against design (the default).

Writes OUT/fidelity_presets_latest.{json,md}. Before each run it waits for idle cores, as the
trade study does. ~17 min here.

Usage: /usr/bin/python3 bench/fidelity_presets.py [--bin build/ci/bin] [--out bench/results]
       [--scenes die,hopper] [--work DIR]
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "bench"))
import trade_study as ts  # noqa: E402

PRESETS = ["reference", "design", "quick"]


def die_measure(out, summary):
    return {"fill_ratio": float(summary["fill_ratio"]["value"])}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bin", default=os.path.join(ROOT, "build", "ci", "bin"))
    ap.add_argument("--out", default=os.path.join(ROOT, "bench", "results"))
    ap.add_argument("--scenes", default="die,hopper")
    ap.add_argument("--work", default=None)
    args = ap.parse_args()
    args.wait, args.keep, args.set = 600, False, []
    args.work = args.work or tempfile.mkdtemp(prefix="granair-presets-")
    os.makedirs(args.work, exist_ok=True)
    os.makedirs(args.out, exist_ok=True)
    scenes = {
        "die": ("default die filling in air (configs/die_filling.yaml): fill ratio",
                os.path.join(ROOT, "configs", "die_filling.yaml"),
                ["output.particle_interval=0", "output.field_interval=0"],
                {"measure": die_measure}, "fill_ratio"),
        "hopper": ("the trade study's hopper (dt: auto): discharge rate (kg/s)",
                   ts.hopper_scene(args.work), [], ts.CASES["hopper"], "discharge_kg_s"),
    }
    uptime = subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()
    results = []
    for name in args.scenes.split(","):
        title, scene, sets, case, metric = scenes[name]
        runs = {}
        for p in PRESETS:
            r = ts.run_one(args, case, scene, sets + ["scene.fidelity=" + p], name + "_" + p)
            ts.report(name, "scene.fidelity", p, r)
            runs[p] = r
        results.append({"scene": name, "title": title, "metric": metric, "runs": runs})
    uptime += "; after: " + subprocess.run(["uptime"], capture_output=True,
                                           text=True).stdout.strip()
    with open(os.path.join(args.out, "fidelity_presets_latest.json"), "w") as f:
        json.dump({"uptime": uptime, "results": results}, f, indent=1)
    lines = ["# scene.fidelity presets, measured", "",
             "Command: `/usr/bin/python3 bench/fidelity_presets.py --bin %s`" % args.bin, "",
             "Load (uptime before and after): " + uptime, ""]
    for res in results:
        runs, metric = res["runs"], res["metric"]
        lines += ["## " + res["title"], "",
                  "| preset | value | vs reference | wall s | CPU s | speed-up vs design | "
                  "resolved knobs that differ from design |", "|---|---|---|---|---|---|---|"]
        design_knobs = runs["design"].get("knobs", {})
        for p in PRESETS:
            r = runs[p]
            if "metrics" not in r:
                lines.append("| %s | failed: %s |" % (p, r["error"][:200]))
                continue
            v = r["metrics"][metric]
            ref = runs["reference"]["metrics"][metric]
            diff = ", ".join("%s %s" % (k, r["knobs"][k]) for k in sorted(r.get("knobs", {}))
                             if k != "scene.fidelity" and r["knobs"][k] != design_knobs.get(k))
            lines.append("| %s | %.5g | %+.2f %% | %.1f | %.1f | %.2f | %s |" % (
                p, v, 100 * (v / ref - 1), r["wall_s"], r["cpu_s"],
                runs["design"]["wall_s"] / r["wall_s"], diff or "-"))
        kept = [p for p in PRESETS if runs[p].get("kept")]
        if kept:
            lines.append("Kept from an earlier run of the same --work (same command): %s." %
                         ", ".join(kept))
        lines.append("")
    with open(os.path.join(args.out, "fidelity_presets_latest.md"), "w") as f:
        f.write("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
