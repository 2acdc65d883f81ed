#!/usr/bin/env python3
"""Where dem_pour_bench spends its time, by source line, and how that moves between two sizes.

This VM has no hardware counters ("PMU not available due to virtualization"), but the
software clock still samples: `perf record -e cpu-clock` runs the bench with ASLR off (so a
sample's address minus the PIE base is the binary's own address), and addr2line maps each
sample to its source line. Each line's samples become ns per particle-step of the timed
loop. The setup (fill, first forces) is sampled too and shows up under its own lines
(particle_filling.cpp, dem_pour_bench.cpp, the kernel's page faults): read those as setup.

Build a copy of the Release build with -g (the same machine code; compare with objdump):
  cmake -S . -B build/h3g -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_FLAGS=-g
  cmake --build build/h3g --target dem_pour_bench
Then, e.g. (1e4 against 1e6; ~1 min):
  python3 bench/line_profile.py --particles 10000 --reps 20 --particles-b 1000000 --reps-b 1

Needs perf, setarch, taskset and addr2line (Debian: linux-perf, util-linux, binutils).
"""
import argparse
import collections
import os
import re
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PIE_BASE = 0x555555554000  # where the kernel maps a PIE binary with ASLR off (x86-64)
FREQ = 4000  # samples per second


def profile(binary, particles, steps, reps, cpu, work):
    data = os.path.join(work, "perf_%d.data" % particles)
    cmd = ["perf", "record", "-q", "-e", "cpu-clock", "-F", str(FREQ), "-o", data,
           "setarch", "-R", "taskset", "-c", str(cpu), binary,
           "--particles", str(particles), "--steps", str(steps), "--reps", str(reps)]
    run = subprocess.run(cmd, capture_output=True, text=True)
    if run.returncode != 0:
        sys.exit("line_profile: %s failed (%d):\n%s" % (" ".join(cmd), run.returncode, run.stderr))
    timed = re.search(r"\(([0-9.]+) ns each\)", run.stdout + run.stderr)
    script = subprocess.run(["perf", "script", "-i", data, "-F", "ip,dso"],
                            capture_output=True, text=True).stdout
    own = collections.Counter()
    lines = collections.Counter()
    name = os.path.basename(binary)
    for row in script.splitlines():
        p = row.split()
        if len(p) < 2:
            continue
        if name in p[1]:
            own[int(p[0], 16) - PIE_BASE] += 1
        else:
            lines["[" + p[1].strip("()").split("/")[-1] + "]"] += 1
    addrs = list(own)
    out = subprocess.run(["addr2line", "-e", binary] + [hex(a) for a in addrs],
                         capture_output=True, text=True).stdout.splitlines()
    for where, a in zip(out, addrs):
        lines[where.split(" (")[0].replace(ROOT + "/", "")] += own[a]
    per_sample = 1e9 / FREQ / (particles * steps * reps)  # ns per particle-step per sample
    return {k: v * per_sample for k, v in lines.items()}, (float(timed.group(1)) if timed else None)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bin", default=os.path.join(ROOT, "build", "h3g", "bin", "dem_pour_bench"))
    ap.add_argument("--particles", type=int, default=10000)
    ap.add_argument("--reps", type=int, default=20)
    ap.add_argument("--particles-b", type=int, default=0, help="a second size to compare with")
    ap.add_argument("--reps-b", type=int, default=1)
    ap.add_argument("--steps", type=int, default=500)
    ap.add_argument("--cpu", type=int, default=0)
    ap.add_argument("--top", type=int, default=30)
    args = ap.parse_args()
    if not os.path.exists(args.bin):
        sys.exit("line_profile: no %s (build it with -g: see --help)" % args.bin)
    with tempfile.TemporaryDirectory() as work:
        a, ta = profile(args.bin, args.particles, args.steps, args.reps, args.cpu, work)
        b, tb = (profile(args.bin, args.particles_b, args.steps, args.reps_b, args.cpu, work)
                 if args.particles_b else ({}, None))
    print("timed: N=%d %s ns per particle-step%s; sampled total %.2f%s ns" % (
        args.particles, ta, ", N=%d %s" % (args.particles_b, tb) if b else "",
        sum(a.values()), " / %.2f" % sum(b.values()) if b else ""))
    if b:
        rows = sorted(((b.get(k, 0) - a.get(k, 0), a.get(k, 0), b.get(k, 0), k) for k in set(a) | set(b)),
                      reverse=True)
        print("%8s %8s %8s  line (ns per particle-step: N=%d, N=%d, difference)" % (
            "diff", "a", "b", args.particles, args.particles_b))
        for d, x, y, k in rows[:args.top]:
            print("%+8.3f %8.3f %8.3f  %s" % (d, x, y, k))
    else:
        for k, v in sorted(a.items(), key=lambda kv: -kv[1])[:args.top]:
            print("%8.3f  %s" % (v, k))


if __name__ == "__main__":
    main()
