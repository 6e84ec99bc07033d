"""Selection benchmark on the paper's Table 1 scenario.

Camera.paper(), pose [0.5, 1, 10] m / [30, 10, 25] deg, points uniform on a 1 m x 1 m target plane
centred on the target origin, k = hull size.  For each n and method: median wall time of
hullnav.select (from Python), nodes (optimal), mean / max zeta = PDOP / PDOP_optimal.  Brute force
runs where C(n, k) is small enough, and its subsets/s is reported at k = 8.

    python benchmarks/bench_select.py [--trials 30] [--quick]
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

import hullnav

CAM = hullnav.Camera.paper()
POSE = hullnav.Pose.from_euler([0.5, 1.0, 10.0], [30.0, 10.0, 25.0])
METHODS = ["hull", "max-area", "greedy", "relaxation", "exchange", "optimal", "brute-force"]


def scene(trial, n, root=2019):
    rng = np.random.default_rng([trial, n, root])
    return np.c_[rng.uniform(-0.5, 0.5, (n, 2)), np.zeros(n)]


def timed(pts, method, reps=3):
    best = None
    ts = []
    for _ in range(reps):
        t0 = time.perf_counter()
        s = hullnav.select(CAM, POSE, pts, method)
        ts.append(time.perf_counter() - t0)
        best = s
    return best, float(np.median(ts))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--trials", type=int, default=30)
    ap.add_argument("--quick", action="store_true")
    a = ap.parse_args()
    sizes = [10, 18, 25, 40, 60, 200, 1000]
    rows = []
    bf_rows = []
    for n in sizes:
        trials = a.trials if n <= 200 else max(5, a.trials // 3)
        if a.quick:
            trials = 3
        data = {m: {"t": [], "z": [], "nodes": []} for m in METHODS}
        ks = []
        for t in range(trials):
            pts = scene(t, n)
            opt, t_opt = timed(pts, "optimal", reps=3 if n <= 200 else 1)
            ks.append(opt.k)
            for m in METHODS:
                if m == "brute-force":
                    if math.comb(n, opt.k) > 3e6:
                        continue
                    s, dt = timed(pts, m, reps=1)
                    assert abs(s.pdop - opt.pdop) <= 1e-9 * opt.pdop, (n, t, s.pdop, opt.pdop)
                elif m == "optimal":
                    s, dt = opt, t_opt
                else:
                    s, dt = timed(pts, m, reps=5 if n <= 200 else 2)
                data[m]["t"].append(dt)
                data[m]["z"].append(s.pdop / opt.pdop)
                if s.nodes is not None and m == "optimal":
                    data[m]["nodes"].append(s.nodes)
        for m in METHODS:
            d = data[m]
            if not d["t"]:
                rows.append((n, int(np.median(ks)), m, None, None, None, None, None))
                continue
            rows.append((n, int(np.median(ks)), m, np.median(d["t"]), np.max(d["t"]),
                         np.median(d["nodes"]) if d["nodes"] else None, np.mean(d["z"]), np.max(d["z"])))
        if data["brute-force"]["t"]:
            bf_rows.append((n, np.median(data["brute-force"]["t"]), np.median(data["optimal"]["t"])))
    print("| n | k (median) | method | median time | max time | nodes (median) | mean ζ | max ζ |")
    print("|---:|---:|:---|---:|---:|---:|---:|---:|")
    for n, k, m, tm, tx, nd, zm, zx in rows:
        if tm is None:
            print(f"| {n} | {k} | {m} | — | — | — | — | — |")
            continue
        print(f"| {n} | {k} | {m} | {fmt(tm)} | {fmt(tx)} | {'' if nd is None else f'{nd:.0f}'} | {zm:.5f} | {zx:.4f} |")
    print()
    print("| n | brute force (median) | optimal (median) | ratio |")
    print("|---:|---:|---:|---:|")
    for n, tb, to in bf_rows:
        print(f"| {n} | {fmt(tb)} | {fmt(to)} | {tb / to:.1f}x |")
    # brute-force throughput at k = 8
    print()
    rng = np.random.default_rng([8, 2019])
    pts = np.c_[rng.uniform(-0.5, 0.5, (30, 2)), np.zeros(30)]
    for threads in (1, 2):
        t0 = time.perf_counter()
        r = hullnav.select(CAM, POSE, pts, "brute-force", 8, threads=threads)
        dt = time.perf_counter() - t0
        ev = r.extra["evaluated"]
        print(f"brute force n=30 k=8, {threads} thread(s): {ev} subsets in {dt:.3f} s = {ev / dt:.3g} subsets/s")


def fmt(t):
    if t < 1e-3:
        return f"{t * 1e6:.0f} µs"
    if t < 1:
        return f"{t * 1e3:.2f} ms"
    return f"{t:.2f} s"


if __name__ == "__main__":
    main()
