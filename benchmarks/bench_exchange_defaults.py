"""Exchange's default: its cost against one ``dop`` call and its quality on every family, in one run.

Issue #21 (item 5): the default exchange must cost <= 20 x one ``hullnav.dop`` call at n = 60 points
from Python on the paper scenario, while keeping its quality on all 13 layout families (mean
zeta <= 1.0006, max <= 1.004 at k = hull size, zeta = value / optimum).  This script measures, for
every restart setting given, both figures in the same run:

    python benchmarks/bench_exchange_defaults.py [--restarts 0,3,4,8] [--instances 6] [--sizes 60,200]

The optimum is `optimal` with gap_tol = 0 (proven).  Timings: the median of 200 calls per setting,
each in its own loop, divided by the median of a loop of dop calls on the same points just before.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

import hullnav

sys.path.insert(0, str(Path(__file__).resolve().parent))
from select_families import CAM, FAMILIES, PAPER_POSE  # noqa: E402


def _median_time(f, reps: int) -> float:
    ts = []
    for _ in range(reps):
        t0 = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t0)
    return float(np.median(ts))


def cost_ratio(settings: dict[str, dict], n: int = 60, instances: int = 20, reps: int = 30) -> dict[str, float]:
    """Median over instances of median time(select(exchange, **kw)) / median time(dop(all points)),
    each timed in its own loop of ``reps`` calls (steady state), the settings in turn per instance."""
    ratios = {name: [] for name in settings}
    for t in range(instances):
        rng = np.random.default_rng([t, n, 2019])
        pts = np.c_[rng.uniform(-0.5, 0.5, (n, 2)), np.zeros(n)]
        for name, kw in settings.items():
            t_dop = _median_time(lambda: hullnav.dop(CAM, PAPER_POSE, pts), reps)
            t_sel = _median_time(lambda: hullnav.select(CAM, PAPER_POSE, pts, "exchange", **kw), reps)
            ratios[name].append(t_sel / t_dop)
    return {name: float(np.median(r)) for name, r in ratios.items()}


def quality(settings: dict[str, dict], sizes, instances: int) -> dict:
    """Per family, n and setting: mean and max zeta against the proven optimum at k = hull size."""
    out = {}
    for fam, make in FAMILIES.items():
        for n in sizes:
            zs = {name: [] for name in settings}
            for t in range(instances):
                cam, pose, pts, sigma = make(np.random.default_rng([t, n, 11]), n)
                try:
                    opt = hullnav.select(cam, pose, pts, "optimal", sigma_px=sigma, gap_tol=0.0, time_limit=20.0)
                except hullnav.HullnavError:
                    continue
                for name, kw in settings.items():
                    s = hullnav.select(cam, pose, pts, "exchange", opt.k, sigma_px=sigma, **kw)
                    zs[name].append(s.value / opt.value)
            out[(fam, n)] = {name: (float(np.mean(z)), float(np.max(z))) for name, z in zs.items() if z}
    return out


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--restarts", default="0,3,4,8", help="restart counts to compare (comma-separated)")
    ap.add_argument("--instances", type=int, default=6, help="instances per family and size")
    ap.add_argument("--sizes", default="60,200")
    a = ap.parse_args(argv)
    settings = {f"restarts={r}": {"restarts": int(r)} for r in a.restarts.split(",")}
    ratio = cost_ratio(settings)
    print("cost (median time / one dop call, n = 60, paper scenario):")
    for name, r in ratio.items():
        print(f"  {name:14s} {r:6.1f} x")
    q = quality(settings, [int(s) for s in a.sizes.split(",")], a.instances)
    names = list(settings)
    print(f"\nquality: mean / max zeta at k = hull size ({a.instances} instances per row)")
    print(f"{'family':16s} {'n':>4s} " + " ".join(f"{nm:>22s}" for nm in names))
    worst = {nm: [0.0, 0.0] for nm in names}
    for (fam, n), row in q.items():
        cells = []
        for nm in names:
            mean, mx = row.get(nm, (float("nan"), float("nan")))
            worst[nm][0] = max(worst[nm][0], mean)
            worst[nm][1] = max(worst[nm][1], mx)
            cells.append(f"{mean:10.6f} / {mx:9.6f}")
        print(f"{fam:16s} {n:4d} " + " ".join(f"{c:>22s}" for c in cells))
    print(f"{'worst':16s} {'':4s} " + " ".join(f"{worst[nm][0]:10.6f} / {worst[nm][1]:9.6f}" for nm in names))


if __name__ == "__main__":
    main()
