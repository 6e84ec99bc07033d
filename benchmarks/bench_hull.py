"""Benchmark: hullnav.convex_hull vs cv2.convexHull, scipy.spatial.ConvexHull and shapely.

All are called from Python on the same points in the same run: float64 (n, 2) arrays, except
cv2.convexHull, which gets float32 (its native type; the conversion is not timed) and returns
indices (returnPoints=False). Times are medians over repeats of the mean per call. Prints ratio
tables (peer time / hullnav time: > 1 means hullnav is faster).

    python benchmarks/bench_hull.py [--n 10 60 1000 100000] [--repeat 7] [--dist uniform gauss circle]
"""

from __future__ import annotations

import argparse
import platform
import timeit

import numpy as np

import hullnav


def per_call(fn, repeat: int) -> float:
    number = 1
    while True:  # calibrate to ~20 ms per repeat
        t = timeit.timeit(fn, number=number)
        if t > 0.02 or number > 1 << 20:
            break
        number *= 2
    return float(np.median(timeit.repeat(fn, number=number, repeat=repeat))) / number


def points(dist: str, n: int, rng) -> np.ndarray:
    if dist == "uniform":
        return rng.random((n, 2))
    if dist == "gauss":
        return rng.normal(size=(n, 2))
    t = rng.uniform(0, 2 * np.pi, n)  # every point (nearly) a vertex: the worst case
    return np.c_[np.cos(t), np.sin(t)]


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, nargs="+", default=[10, 60, 1000, 100000])
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--dist", nargs="+", default=["uniform", "gauss", "circle"])
    args = ap.parse_args(argv)

    import cv2
    import shapely
    from scipy.spatial import ConvexHull

    print(
        f"# convex hull ({platform.processor() or platform.machine()}, numpy {np.__version__}, "
        f"opencv {cv2.__version__}, scipy {__import__('scipy').__version__}, shapely {shapely.__version__})"
    )
    for dist in args.dist:
        rng = np.random.default_rng([0, 3, len(dist)])
        print(f"\n{dist} points")
        print(
            "| n | hullnav (µs) | cv2 f32 (µs) | SciPy (µs) | shapely (µs) | cv2/hullnav | SciPy/hullnav | shapely/hullnav |"
            " hullnav graham (µs) | hullnav chan (µs) |"
        )
        print("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
        for n in args.n:
            xy = points(dist, n, rng)
            xy32 = xy.astype(np.float32)
            h = hullnav.convex_hull(xy)
            assert set(h.tolist()) == set(ConvexHull(xy).vertices.tolist()) or dist == "circle"
            ours = per_call(lambda: hullnav.convex_hull(xy), args.repeat)
            cv = per_call(lambda: cv2.convexHull(xy32, returnPoints=False), args.repeat)
            sp = per_call(lambda: ConvexHull(xy).vertices, args.repeat)
            sh = per_call(lambda: shapely.convex_hull(shapely.multipoints(xy)), args.repeat)
            gr = per_call(lambda: hullnav.convex_hull(xy, "graham"), args.repeat)
            ch = per_call(lambda: hullnav.convex_hull(xy, "chan"), args.repeat)
            print(
                f"| {n} | {ours * 1e6:.3g} | {cv * 1e6:.3g} | {sp * 1e6:.3g} | {sh * 1e6:.3g} | "
                f"{cv / ours:.2f} | {sp / ours:.1f} | {sh / ours:.1f} | {gr * 1e6:.3g} | {ch * 1e6:.3g} |",
                flush=True,
            )


if __name__ == "__main__":
    main()
