"""Benchmark: hullnav.dop of n points vs a plain NumPy implementation of the same formulas.

Both compute the paper's DCM, the projection, the analytic Jacobian and G = (H^T H)^-1 from the
same inputs; both are called from Python and measured in the same run.  Prints a ratio table.

    python benchmarks/bench_dop.py [--n 60] [--repeat 7]
"""

from __future__ import annotations

import argparse
import platform
import timeit

import numpy as np

import hullnav
from hullnav.core import _reference as ref


def per_call(fn, number: int, repeat: int) -> float:
    """Median over `repeat` runs of the mean time per call (seconds)."""
    times = timeit.repeat(fn, number=number, repeat=repeat)
    return float(np.median(times)) / number


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, nargs="+", default=[10, 60, 1000])
    ap.add_argument("--repeat", type=int, default=7)
    args = ap.parse_args(argv)

    cam = hullnav.Camera.paper()
    t = [0.5, 1.0, 10.0]
    a = np.radians([30.0, 10.0, 25.0])
    pose = hullnav.Pose.from_euler(t, a, degrees=False)
    rng = np.random.default_rng([0, 2019])
    print(f"# hullnav.dop vs NumPy ({platform.processor() or platform.machine()}, numpy {np.__version__})")
    print("| n | hullnav.dop (µs) | NumPy (µs) | NumPy / hullnav |")
    print("|---:|---:|---:|---:|")
    for n in args.n:
        pts = np.c_[rng.uniform(-0.5, 0.5, (n, 2)), np.zeros(n)]
        d = hullnav.dop(cam, pose, pts)
        p = ref.dop_numpy(cam.fx, a, t, pts)
        assert abs(d.pdop / p[0] - 1) < 1e-9 and abs(d.adop / p[1] - 1) < 1e-9
        number = max(10, 200_000 // (n + 10))
        th = per_call(lambda: hullnav.dop(cam, pose, pts), number, args.repeat)
        tn = per_call(lambda: ref.dop_numpy(cam.fx, a, t, pts), max(10, number // 10), args.repeat)
        print(f"| {n} | {th * 1e6:.2f} | {tn * 1e6:.2f} | {tn / th:.1f} |")
    # batched evaluation: many subsets in one call (the campaign path)
    n, k, B = 60, 8, 10_000
    pts = np.c_[rng.uniform(-0.5, 0.5, (n, 2)), np.zeros(n)]
    subs = np.array([rng.choice(n, k, replace=False) for _ in range(B)])
    tb = per_call(lambda: hullnav.dop(cam, pose, pts, subset=subs), 3, args.repeat)
    print(f"\nbatched: {B} subsets of {k} of {n} points in {tb * 1e3:.2f} ms ({tb / B * 1e9:.0f} ns per subset)")


if __name__ == "__main__":
    main()
