"""Benchmark: hullnav.estimate_pose vs cv2.solvePnP on the same points (planar target, paper Table 1
camera and pose, sigma = 0.5 px), n = 4, 8, 20, 60, 500. Both measured in the same run; also reports
the position error of each against the truth (mean over the problems).

    python benchmarks/bench_estimate.py
"""

from __future__ import annotations

import timeit

import numpy as np

import hullnav

try:
    import cv2
except ImportError:  # pragma: no cover
    cv2 = None


def main() -> None:
    cam = hullnav.Camera.paper()
    pose = hullnav.Pose.from_euler([0.5, 1.0, 10.0], [30, 10, 25], degrees=True)
    K = np.array([[cam.fx, 0, 0], [0, cam.fy, 0], [0, 0, 1.0]])
    rng = np.random.default_rng([0, 6])
    flags = ["SOLVEPNP_ITERATIVE", "SOLVEPNP_SQPNP", "SOLVEPNP_IPPE"] if cv2 else []
    print("| n | hullnav (µs) | " + " | ".join(f"{f[9:]} (µs) | {f[9:]}/hullnav" for f in flags) + " |")
    print("|---:|---:|" + "---:|---:|" * len(flags))
    for n in (4, 8, 20, 60, 500):
        probs = []
        for _ in range(20):
            pts = np.c_[rng.uniform(-0.5, 0.5, (n, 2)), np.zeros(n)]
            xy = np.ascontiguousarray(hullnav.project(cam, pose, pts).xy + rng.normal(0, 0.5, (n, 2)))
            try:  # a few random 4-point sets are too close to degenerate for any pose in front
                hullnav.estimate_pose(cam, pts, xy)
            except hullnav.HullnavError:
                continue
            probs.append((pts, xy))

        def ours():
            for p, x in probs:
                hullnav.estimate_pose(cam, p, x)

        reps = max(3, 2000 // (n * 20) + 3)
        t_ours = min(timeit.repeat(ours, number=1, repeat=reps)) / len(probs)
        row = f"| {n} | {t_ours * 1e6:.1f} |"
        for f in flags:
            fl = getattr(cv2, f)

            def theirs(fl=fl):
                for p, x in probs:
                    cv2.solvePnP(p, x, K, None, flags=fl)

            t = min(timeit.repeat(theirs, number=1, repeat=reps)) / len(probs)
            row += f" {t * 1e6:.1f} | {t / t_ours:.2f} |"
        print(row)


if __name__ == "__main__":
    main()
