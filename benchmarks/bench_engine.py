"""What a selection costs a Python user and a C++ user: hullnav.select from Python against one
hullnav.dop call on the same points, and against hullnav::select timed inside C++ (the same engine,
compiled here with the extension's -O3), in one run.

Scenario families, all at the paper's Table 1 camera and pose (the C++ peer uses that pose):
"paper" (points uniform on a centred 1 m square), "clusters" (4 Gaussian clusters, sigma 2 cm),
"offimage" (a 5 m square: part of it outside the image), "box" (non-coplanar: points on three faces
of a 1 m cube).  k = hull size (the default), criterion PDOP, threads = 1.

    python benchmarks/bench_engine.py [--n 60] [--reps 7]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import hullnav

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
from cpp_build import eigen_include  # noqa: E402

CAM = hullnav.Camera.paper()
METHODS = {"hull": 0, "exchange": 4, "optimal": 6}


def family(name, n, rng):
    if name == "paper":
        return np.c_[rng.uniform(-0.5, 0.5, (n, 2)), np.zeros(n)], [0.5, 1.0, 10.0]
    if name == "clusters":
        c = rng.uniform(-0.45, 0.45, (4, 2))
        return np.c_[c[np.arange(n) % 4] + rng.normal(0, 0.02, (n, 2)), np.zeros(n)], [0.5, 1.0, 10.0]
    if name == "offimage":
        return np.c_[rng.uniform(-2.5, 2.5, (n, 2)), np.zeros(n)], [0.5, 1.0, 10.0]
    if name == "box":
        face = np.arange(n) % 3
        u, v = rng.uniform(-0.5, 0.5, (2, n))
        p = np.where(
            face[:, None] == 0,
            np.c_[u, v, np.full(n, -0.5)],
            np.where(face[:, None] == 1, np.c_[np.full(n, -0.5), u, v], np.c_[u, np.full(n, -0.5), v]),
        )
        return p, [0.5, 1.0, 10.0]
    raise ValueError(name)


def per_call(fn, reps):
    """Median over reps of the mean time of a batch of calls (batches of >= 2 ms)."""
    out = []
    for _ in range(reps):
        calls = 1
        while True:
            t0 = time.perf_counter()
            for _ in range(calls):
                fn()
            dt = time.perf_counter() - t0
            if dt > 2e-3:
                out.append(dt / calls)
                break
            calls *= 4
    return float(np.median(out))


def build_cpp(tmp: Path) -> Path:
    exe = tmp / "bench_engine"
    cxx = os.environ.get("CXX", "g++")
    subprocess.run(
        [
            cxx,
            "-std=c++17",
            "-O3",
            "-DNDEBUG",
            "-I",
            str(ROOT / "cpp" / "include"),
            "-isystem",
            str(eigen_include()),
            str(ROOT / "benchmarks" / "bench_engine.cpp"),
            "-o",
            str(exe),
            "-pthread",
        ],
        check=True,
    )
    return exe


def cpp_time(exe, pts, method, reps):
    txt = f"{len(pts)} {reps} {METHODS[method]}\n" + "\n".join(" ".join(repr(float(v)) for v in p) for p in pts)
    out = subprocess.run([str(exe)], input=txt, capture_output=True, text=True, check=True).stdout.split()
    return float(out[0]), int(out[1]), float(out[2])


def fmt(t):
    return f"{t * 1e6:.1f} µs" if t < 1e-3 else f"{t * 1e3:.2f} ms"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, nargs="+", default=[60])
    ap.add_argument("--reps", type=int, default=7)
    ap.add_argument("--families", nargs="+", default=["paper", "clusters", "offimage", "box"])
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        exe = build_cpp(Path(tmp))
        print(
            "| family | n | method | Python select() | C++ hullnav::select | ratio | one hullnav.dop() | select / dop |"
        )
        print("|---|---:|---|---:|---:|---:|---:|---:|")
        for fam in a.families:
            for n in a.n:
                pts, pos = family(fam, n, np.random.default_rng([n, 2019]))
                pose = hullnav.Pose.from_euler(pos, [30.0, 10.0, 25.0], degrees=True)
                proj = hullnav.project(CAM, pose, pts)
                vis = proj.visible
                t_dop = per_call(lambda: hullnav.dop(CAM, pose, pts[vis]), a.reps)
                for method in METHODS:
                    t_py = per_call(lambda: hullnav.select(CAM, pose, pts, method, threads=1), a.reps)
                    t_cpp, k, pdop = cpp_time(exe, pts, method, a.reps)
                    s = hullnav.select(CAM, pose, pts, method, threads=1)
                    assert s.k == k and abs(s.pdop - pdop) <= 1e-12 * pdop, (fam, method, s.k, k, s.pdop, pdop)
                    print(
                        f"| {fam} | {n} | {method} | {fmt(t_py)} | {fmt(t_cpp)} | {t_py / t_cpp:.2f}x | "
                        f"{fmt(t_dop)} | {t_py / t_dop:.2f}x |"
                    )


if __name__ == "__main__":
    main()
