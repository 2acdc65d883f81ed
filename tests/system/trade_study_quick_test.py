#!/usr/bin/env python3
"""bench/trade_study.py --quick through the real coordinator and nodes (label system): the
study runs, writes its CSV, Markdown and PNG, and what it measures holds against the published
references at the scenes' reference settings.

Usage: trade_study_quick_test.py BINDIR
"""
import csv
import math
import os
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "bench", "die_filling"))
from variants import terminal_velocity  # noqa: E402


def fail(message):
    print("FAILED: " + message)
    sys.exit(1)


def main():
    bindir = sys.argv[1]
    with tempfile.TemporaryDirectory(prefix="granair-trade-test-") as tmp:
        out = os.path.join(tmp, "out")
        p = subprocess.run([sys.executable, os.path.join(ROOT, "bench", "trade_study.py"),
                            "--quick", "--wait", "0", "--bin", bindir, "--out", out,
                            "--work", os.path.join(tmp, "work")],
                           capture_output=True, text=True)
        print(p.stdout[-4000:], p.stderr[-4000:])
        if p.returncode != 0:
            fail("trade_study.py --quick exited %d" % p.returncode)
        stem = os.path.join(out, "trade_study_quick_latest")
        with open(stem + ".csv") as f:
            rows = list(csv.DictReader(f))
        with open(stem + ".png", "rb") as f:
            if f.read(8) != b"\x89PNG\r\n\x1a\n":
                fail("the plot is not a PNG")
        with open(stem + ".md") as f:
            md = f.read()
        # The quick mode's settings, each a row with a value and a time.
        want = {("settling", "coupling interval", s) for s in ("1", "10", "100")}
        want |= {("settling", "fluid force", s) for s in ("per_substep", "fixed")}
        want |= {("packed", "gas cell size", s) for s in ("dx = 2 d", "dx = 4 d")}
        want |= {("packed", "pressure tolerance", s) for s in ("1e-10", "1e-6")}
        got = {(r["scene"], r["knob"], r["setting"]) for r in rows}
        if got != want:
            fail("rows %s, expected %s" % (sorted(got), sorted(want)))
        for r in rows:
            if r["error"] or not r["value"] or float(r["wall_s"]) <= 0:
                fail("row %s: %s" % (r["knob"] + " " + r["setting"], r["error"] or "no value"))
            if r["setting"] not in md:
                fail("the table lacks '%s'" % r["setting"])
        by = {(r["scene"], r["knob"], r["setting"]): r for r in rows}
        # The reference settings against the published laws, with the validation tests'
        # bounds: 2 % for the settling sphere (Schiller-Naumann; tests/support/settling_case.hpp,
        # measured < 1 %), 8 % for the packed bed (Ergun at 1 - pi/6;
        # CoarseGrain.APackedBedKeepsTheErgunPressureDrop, measured within 2.6 %).
        v = float(by[("settling", "coupling interval", "10")]["value"])
        v_t = terminal_velocity(5e-5, 2500.0)
        if abs(v / v_t - 1) > 0.02:
            fail("settling: %g m/s against Schiller-Naumann %g m/s" % (v, v_t))
        if abs(float(by[("settling", "coupling interval", "10")]["vs_analytic"]) -
               (v / v_t - 1)) > 1e-9:
            fail("settling: the CSV's vs_analytic is not value / Schiller-Naumann - 1")
        eps, u, d, mu, rho = 1 - math.pi / 6, 0.1, 0.5e-3, 1.8e-5, 1.2
        ergun = 48 * d * (150 * mu * (1 - eps) ** 2 / (eps ** 3 * d * d) * u +
                          1.75 * rho * (1 - eps) / (eps ** 3 * d) * u * u)
        dp = float(by[("packed", "gas cell size", "dx = 2 d")]["value"])
        if abs(dp / ergun - 1) > 0.08:
            fail("packed bed: %g Pa against Ergun %g Pa" % (dp, ergun))
        # The error column is each run against the knob's first (finest) setting.
        fine = float(by[("settling", "coupling interval", "1")]["value"])
        coarse = by[("settling", "coupling interval", "100")]
        if abs(float(coarse["vs_finest"]) - (float(coarse["value"]) / fine - 1)) > 1e-9:
            fail("settling: vs_finest is not value / finest - 1")
    print("PASSED")


if __name__ == "__main__":
    main()
