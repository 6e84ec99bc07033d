"""Cold-start study (issue #12): noisy correspondences, random poses, planar and non-planar targets,
sigma 0.05-1 px; counts estimate_pose failures ("no pose fits" and others) and wrong-basin results.

    python benchmarks/cold_start_study.py [N] [seed]

Trial t uses numpy.random.default_rng([t, seed]).  A failure is "false" when refining from the
true pose converges with RMS <= 3 sigma (a pose that fits exists).
"""

from __future__ import annotations

import sys
import warnings
from collections import Counter

import numpy as np

import hullnav
from hullnav import Camera, Pose


def trial(t: int, seed: int):
    rng = np.random.default_rng([t, seed])
    cam = Camera.paper()
    planar = rng.random() < 0.5
    m = int(rng.integers(4 if planar else 6, 40))
    pts = rng.uniform(-1, 1, (m, 3))
    if planar:
        pts[:, 2] = 0.0
    ang = rng.uniform([-180, -90, -180], [180, 90, 180])
    pose = Pose.from_euler([rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(6, 30)], ang, degrees=True)
    sigma = float(rng.uniform(0.05, 1.0))
    pr = hullnav.project(cam, pose, pts)
    if not np.all(pr.status <= 1):
        return "skipped", None
    xy = pr.xy + rng.normal(0, sigma, pr.xy.shape)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            est = hullnav.estimate_pose(cam, pts, xy, sigma_px=sigma)
        except hullnav.HullnavError as exc:
            try:
                ref = hullnav.estimate_pose(cam, pts, xy, initial=pose, sigma_px=sigma)
                fits = ref.rms_ratio <= 3
            except hullnav.HullnavError:
                fits = False
            return ("false failure" if fits else "true failure"), str(exc)[:60]
    if est.fit_ok:
        return "ok", None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ref = hullnav.estimate_pose(cam, pts, xy, initial=pose, sigma_px=sigma)
    return (
        "poor fit, wrong basin (flagged)" if ref.rms_ratio <= 3 else "poor fit, none better"
    ), f"m={m} planar={planar} rms_ratio={est.rms_ratio:.2f} (from truth {ref.rms_ratio:.2f})"


def main():
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 10000
    seed = int(sys.argv[2]) if len(sys.argv) > 2 else 12
    c, why = Counter(), Counter()
    for t in range(n):
        k, w = trial(t, seed)
        c[k] += 1
        if w:
            why[w] += 1
    print(f"{n} trials (seed {seed}):", dict(c))
    for w, k in why.most_common(5):
        print(f"  {k} x {w}")


if __name__ == "__main__":
    main()
