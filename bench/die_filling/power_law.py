"""The die-filling law delta = (v_c / v)^n (Wu et al. 2003), fitted and drawn, for the shoe-speed
benches (bench/run_shoe_speed.py, bench/die_filling_ensemble.py)."""
import math


def fit(points, full):
    """Least squares ln delta = n ln v_c - n ln v over (v, delta) with 0 < delta < full.
    Returns {n, v_c, r2, points}, or None with fewer than two speeds or a fill that does not
    fall with the speed (n <= 0)."""
    pts = [(math.log(v), math.log(d)) for v, d in points if 0 < d < full]
    if len(set(x for x, _ in pts)) < 2:
        return None
    mx = sum(x for x, _ in pts) / len(pts)
    my = sum(y for _, y in pts) / len(pts)
    sxx = sum((x - mx) ** 2 for x, _ in pts)
    sxy = sum((x - mx) * (y - my) for x, y in pts)
    slope = sxy / sxx
    n = -slope
    if n <= 0:
        return None
    intercept = my - slope * mx
    ss_tot = sum((y - my) ** 2 for _, y in pts)
    ss_res = sum((y - (intercept + slope * x)) ** 2 for x, y in pts)
    return {"n": n, "v_c": math.exp(intercept / n),
            "r2": 1 - ss_res / ss_tot if ss_tot > 0 else 1.0, "points": len(pts)}


def curve(f, v0, v1, samples=50):
    """The fitted law from v0 to v1 (log-spaced), delta capped at 1: (speeds, deltas)."""
    vv = [v0 * (v1 / v0) ** (j / samples) for j in range(samples + 1)]
    return vv, [min(1, (f["v_c"] / v) ** f["n"]) for v in vv]
