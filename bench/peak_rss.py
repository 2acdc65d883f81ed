#!/usr/bin/python3
"""peak_rss.py: the peak resident memory (VmHWM) of one coordinator run and of each node it
starts, summed: the measurements behind coordinator/memory_estimate.hpp. Run it at two sizes
and take the difference over the difference in particles (or cells).

  /usr/bin/python3 bench/peak_rss.py --bin build/ci/bin SCENE [--set key=value]...
prints: exit code, the sum of the peaks (B), each process's peak (B).
"""
import argparse
import subprocess
import tempfile
import time


def children(pid):
    try:
        with open(f"/proc/{pid}/task/{pid}/children") as f:
            return [int(x) for x in f.read().split()]
    except OSError:
        return []


def peak(pid):
    try:
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        return None
    return None


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", default="build/ci/bin")
    ap.add_argument("scene")
    ap.add_argument("--set", action="append", default=[])
    a = ap.parse_args()
    out = tempfile.mkdtemp()
    cmd = [a.bin + "/coordinator", a.scene, "--out", out, "--progress", "never", "--quiet"]
    for s in a.set:
        cmd += ["--set", s]
    p = subprocess.Popen(cmd)
    peaks = {}
    while p.poll() is None:  # polled every 20 ms: a node's peak is its last reading or more
        for q in [p.pid] + children(p.pid):
            h = peak(q)
            if h:
                peaks[q] = max(peaks.get(q, 0), h)
        time.sleep(0.02)
    print(p.returncode, sum(peaks.values()), sorted(peaks.values()))


if __name__ == "__main__":
    main()
