#!/usr/bin/env python3
"""Bytes per coupling interval on bench/models/exchange_1000.yaml (bench/models.md).

Runs the coordinator (with the dem-node and cfd-node beside it) on the scene once per variant
(every model; one-way; no drag; no pressure gradient; a particle and field frame every
interval) and prints, from each run's summary.json node counters, the bytes each leg carried
per interval: the DEM's and the CFD's bytes sent, and received, over the intervals that carry
them (states: the K intervals and tick 0; fluid forces forwarded: K). The counters include the
envelopes, Setup, Advances and heartbeats (~0.2 kB an interval here); nodes.shared_memory is
false in the scene so that every array byte crosses a socket.

Usage: /usr/bin/python3 bench/models_exchange.py [--bin build/ci/bin] [--label after]
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile

VARIANTS = [
    ("all models", []),
    ("one_way", ["coupling.feedback=one_way"]),
    ("drag off", ["coupling.forces.drag=false"]),
    ("pressure gradient off", ["coupling.forces.pressure_gradient=false"]),
    ("frames every interval", ["output.particle_interval=10", "output.field_interval=10"]),
]
INTERVALS = 10


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", default="build/ci/bin")
    ap.add_argument("--label", default="")
    ap.add_argument("--only-old-keys", action="store_true",
                    help="run only the variants without the 1.9 keys (a build before them)")
    a = ap.parse_args()
    scene = os.path.join(os.path.dirname(os.path.abspath(__file__)), "models", "exchange_1000.yaml")
    print(f"| {a.label} variant | DEM sent | CFD received | CFD sent | DEM received | total |")
    print("|---|---:|---:|---:|---:|---:|")
    for name, sets in VARIANTS:
        if a.only_old_keys and any(s.startswith("coupling.") for s in sets):
            continue
        with tempfile.TemporaryDirectory() as work:
            args = [os.path.join(a.bin, "coordinator"), scene, "--out", os.path.join(work, "out"),
                    "--progress", "never"]
            for s in sets:
                args += ["--set", s]
            r = subprocess.run(args, capture_output=True, text=True)
            if r.returncode != 0:
                sys.exit(f"{name}: exit {r.returncode}\n{r.stdout}{r.stderr}")
            with open(os.path.join(work, "out", "summary.json")) as f:
                s = json.load(f)
        nodes = {n["role"]: n for n in s["nodes"]}
        legs = [nodes["dem"]["bytes_sent"] / (INTERVALS + 1),
                nodes["cfd"]["bytes_received"] / (INTERVALS + 1),
                nodes["cfd"]["bytes_sent"] / (INTERVALS + 1),
                nodes["dem"]["bytes_received"] / INTERVALS]
        cells = " | ".join(f"{b / 1000:.1f} kB" for b in legs)
        print(f"| {name} | {cells} | {sum(legs) / 1000:.1f} kB |")


if __name__ == "__main__":
    main()
