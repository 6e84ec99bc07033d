"""Selection benchmark on the paper's Table 1 scenario.

Camera.paper(), pose [0.5, 1, 10] m / [30, 10, 25] deg, points uniform on a 1 m x 1 m target plane
centred on the target origin, k = hull size.  For each n and method: median wall time of
hullnav.select (from Python), nodes (optimal), mean / max zeta = PDOP / PDOP_optimal.  Brute force
runs where C(n, k) is small enough, and its subsets/s is reported at k = 8.

    python benchmarks/bench_select.py [--trials 30] [--quick]
    python benchmarks/bench_select.py --families [--sizes 60,200,1000] [--trials 5] [--cap 2]

--families: the scenario families of issue #11 (benchmarks/select_families.py), k = hull size.
Per family and n: median / max time of optimal (default gap_tol = 1e-4, capped by --cap seconds:
capped runs are counted, their time is the cap) and exchange, optimal's median nodes, mean / max
zeta = value / best value found by any method (optimal's proven gap is reported separately), and
the share of trials where exchange is not optimal (zeta > 1 + 1e-9).  Then the time-limit check:
every method at n = 1000 and 5000 with time_limit = 1 ms and 10 ms: min / median / max wall time of
the whole call from Python, and the worst wall / (1.2 x limit + 1 ms) (the issue's target: <= 1).
--tl-only: only that table; --tl-reps: calls per row.
--grid: instead of the tables above, the k sweep (4, 5, 6, hull - 3, hull, hull + 3, n/2) x every
criterion (pdop, adop, gdop, logdet), one row per family and n (for logdet, ζ = (det_best/det)^(1/12)).
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

import hullnav

CAM = hullnav.Camera.paper()
POSE = hullnav.Pose.from_euler([0.5, 1.0, 10.0], [30.0, 10.0, 25.0], degrees=True)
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


def families_main(a):
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from select_families import FAMILIES

    sizes = [int(x) for x in a.sizes.split(",")]
    methods = ["exchange", "greedy", "relaxation", "hull"]
    fams = a.only.split(",") if a.only else list(FAMILIES)
    if a.tl_only:
        fams = []
    if a.grid:
        grid(a, fams, sizes, FAMILIES)
        return
    if fams:
        print(
            "| family | n | k (median) | optimal median | optimal max | capped | nodes (median) | proven gap max "
            "| exchange median | exchange max | exchange mean ζ | exchange max ζ | exchange not optimal "
            "| greedy mean/max ζ | relaxation mean/max ζ | hull mean/max ζ |"
        )
        print("|:---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for fam in fams:
        for n in sizes:
            trials = a.trials if n <= 200 else max(2, a.trials // 2)
            T = {m: [] for m in ["optimal"] + methods}
            Z = {m: [] for m in methods + ["optimal"]}
            nodes, gaps, ks, capped = [], [], [], 0
            for t in range(trials):
                rng = np.random.default_rng([t, n, 11])
                cam, pose, pts, sig = FAMILIES[fam](rng, n)
                res = {}
                try:
                    t0 = time.perf_counter()
                    o = hullnav.select(cam, pose, pts, "optimal", sigma_px=sig, time_limit=a.cap)
                    T["optimal"].append(time.perf_counter() - t0)
                except ValueError as e:  # too few visible points etc.
                    print(f"<!-- {fam} n={n} trial {t}: {e} -->")
                    continue
                res["optimal"] = o
                capped += o.status == "time_limit"
                nodes.append(o.nodes or 0)
                gaps.append(o.gap if o.gap is not None else float("nan"))
                ks.append(o.k)
                for m in methods:
                    t0 = time.perf_counter()
                    res[m] = hullnav.select(cam, pose, pts, m, o.k, sigma_px=sig)
                    T[m].append(time.perf_counter() - t0)
                best = min(r.value for r in res.values())
                for m, r in res.items():
                    Z[m].append(r.value / best)
            if not ks:
                continue
            ze = np.array(Z["exchange"])

            def mm(m):
                return f"{np.mean(Z[m]):.5f} / {np.max(Z[m]):.4f}"

            print(
                f"| {fam} | {n} | {int(np.median(ks))} | {fmt(np.median(T['optimal']))} | {fmt(np.max(T['optimal']))} "
                f"| {capped}/{len(ks)} | {np.median(nodes):.0f} | {np.nanmax(gaps):.1e} | {fmt(np.median(T['exchange']))} "
                f"| {fmt(np.max(T['exchange']))} | {ze.mean():.5f} | {ze.max():.4f} | {np.mean(ze > 1 + 1e-9):.0%} "
                f"| {mm('greedy')} | {mm('relaxation')} | {mm('hull')} |",
                flush=True,
            )
    # time limits at n = 1000 and 5000: the whole call from Python (perf_counter) and the core's own
    # wall time of the method (Selection.seconds); target: wall <= 1.2 x limit + 1 ms
    print()
    tl_fams = a.tl_families.split(",")
    fam_col = "family | " if len(tl_fams) > 1 else ""
    print(
        f"| {fam_col}method | n | time_limit | wall min | wall median | wall max | max wall / (1.2 limit + 1 ms) | status |"
    )
    print("|:---|" + ("---|" if fam_col else "") + "---:|---:|---:|---:|---:|---:|:---|")
    for fam in tl_fams:
        for n in (1000, 5000):
            rng = np.random.default_rng([0, n, 11])
            if fam == "uniform":  # the paper pose, as before the family option
                cam, pose, pts, sig = CAM, POSE, np.c_[rng.uniform(-0.5, 0.5, (n, 2)), np.zeros(n)], 1.0
            else:
                cam, pose, pts, sig = FAMILIES[fam](rng, n)
            need = 4 if not np.any(pts[:, 2]) else 6
            for lim in (1e-3, 1e-2):
                for m in ["optimal", "exchange", "greedy", "relaxation", "brute-force"]:
                    walls, st = [], set()
                    for _rep in range(a.tl_reps):
                        t0 = time.perf_counter()
                        s = hullnav.select(
                            cam,
                            pose,
                            pts,
                            m,
                            need + 1 if m == "brute-force" else None,
                            sigma_px=sig,
                            time_limit=lim,
                            threads=1,
                        )
                        walls.append(time.perf_counter() - t0)
                        assert s.k >= need
                        st.add(s.status)
                    w = np.array(walls)
                    fc = f"{fam} | " if fam_col else ""
                    print(
                        f"| {fc}{m} | {n} | {fmt(lim)} | {fmt(w.min())} | {fmt(np.median(w))} | {fmt(w.max())} "
                        f"| {w.max() / (1.2 * lim + 1e-3):.2f} | {', '.join(sorted(st))} |",
                        flush=True,
                    )


K_SPECS = ("4", "5", "6", "hull-3", "hull", "hull+3", "n/2")
CRITERIA = ("pdop", "adop", "gdop", "logdet")


def k_of(spec: str, hull: int, n: int, need: int) -> int:
    k = {"hull-3": hull - 3, "hull": hull, "hull+3": hull + 3, "n/2": n // 2}.get(spec)
    k = int(spec) if k is None else k
    return min(max(k, need), n)


def grid(a, fams, sizes, FAMILIES):
    """--grid: every family and n over the k sweep K_SPECS x every criterion, one row per (family, n):
    optimal (default gap_tol, capped by --cap) median / max time and capped share, exchange's mean / max
    zeta against the best of optimal and exchange, and how often exchange is not the best found."""
    print(
        "| family | n | calls (k x criterion x trial) | optimal median | optimal max | capped | proven gap max "
        "| exchange median | exchange max | exchange mean ζ | exchange max ζ | exchange not best |"
    )
    print("|:---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for fam in fams:
        for n in sizes:
            To, Te, Z, gaps, capped, calls = [], [], [], [], 0, 0
            for t in range(a.trials):
                rng = np.random.default_rng([t, n, 11])
                cam, pose, pts, sig = FAMILIES[fam](rng, n)
                try:
                    h = hullnav.select(cam, pose, pts, "hull", sigma_px=sig)
                except ValueError as e:
                    print(f"<!-- {fam} n={n} trial {t}: {e} -->")
                    continue
                need = 4 if not np.any(pts[:, 2]) else 6
                nvis = int(hullnav.project(cam, pose, pts).visible.sum())
                for spec in K_SPECS:
                    k = k_of(spec, h.k, nvis, need)
                    for crit in CRITERIA:
                        try:
                            t0 = time.perf_counter()
                            o = hullnav.select(cam, pose, pts, "optimal", k, crit, sigma_px=sig, time_limit=a.cap)
                            To.append(time.perf_counter() - t0)
                            t0 = time.perf_counter()
                            e = hullnav.select(cam, pose, pts, "exchange", k, crit, sigma_px=sig)
                            Te.append(time.perf_counter() - t0)
                        except ValueError as err:  # e.g. a degenerate k-subset everywhere
                            print(f"<!-- {fam} n={n} k={k} {crit}: {err} -->")
                            continue
                        calls += 1
                        capped += o.status == "time_limit"
                        gaps.append(o.gap if o.gap is not None else 0.0)
                        best = min(o.value, e.value)
                        if crit == "logdet":  # value = -log det: ζ = (det_best / det)^(1/12)
                            Z.append(float(np.exp((e.value - best) / 12)))  # geometric-mean DOP ratio
                        else:
                            Z.append(e.value / best)
            if not calls:
                continue
            Z = np.array(Z)
            print(
                f"| {fam} | {n} | {calls} | {fmt(np.median(To))} | {fmt(np.max(To))} | {capped}/{calls} "
                f"| {np.max(gaps):.1e} | {fmt(np.median(Te))} | {fmt(np.max(Te))} | {Z.mean():.5f} | {Z.max():.4f} "
                f"| {np.mean(Z > 1 + 1e-9):.0%} |",
                flush=True,
            )


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--trials", type=int, default=30)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--families", action="store_true")
    ap.add_argument("--sizes", default="60,200,1000")
    ap.add_argument("--only", default="")
    ap.add_argument(
        "--grid",
        action="store_true",
        help="--families: the k sweep (4, 5, 6, hull-3, hull, hull+3, n/2) x every criterion, one row per family and n",
    )
    ap.add_argument("--cap", type=float, default=2.0)
    ap.add_argument("--tl-reps", type=int, default=7, help="--families: repeats of each time-limit call")
    ap.add_argument("--tl-only", action="store_true", help="--families: only the time-limit table")
    ap.add_argument(
        "--tl-families",
        default="uniform",
        help="--families: comma-separated families of the time-limit table (uniform: the paper pose)",
    )
    a = ap.parse_args()
    if a.families:
        if a.trials == 30:
            a.trials = 5
        return families_main(a)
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
            rows.append(
                (
                    n,
                    int(np.median(ks)),
                    m,
                    np.median(d["t"]),
                    np.max(d["t"]),
                    np.median(d["nodes"]) if d["nodes"] else None,
                    np.mean(d["z"]),
                    np.max(d["z"]),
                )
            )
        if data["brute-force"]["t"]:
            bf_rows.append((n, np.median(data["brute-force"]["t"]), np.median(data["optimal"]["t"])))
    print("| n | k (median) | method | median time | max time | nodes (median) | mean ζ | max ζ |")
    print("|---:|---:|:---|---:|---:|---:|---:|---:|")
    for n, k, m, tm, tx, nd, zm, zx in rows:
        if tm is None:
            print(f"| {n} | {k} | {m} | — | — | — | — | — |")
            continue
        print(
            f"| {n} | {k} | {m} | {fmt(tm)} | {fmt(tx)} | {'' if nd is None else f'{nd:.0f}'} | {zm:.5f} | {zx:.4f} |"
        )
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
