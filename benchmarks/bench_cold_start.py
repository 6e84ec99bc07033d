"""Cold-start benchmark (issue #24): ``hullnav.estimate_pose`` without ``initial`` against
``cv2.solvePnP(..., flags=cv2.SOLVEPNP_SQPNP)``, from Python, in one run.

    python benchmarks/bench_cold_start.py [--cases 40] [--reps 15] [--ns 6,11,30,60,100,300,1000] [--seed 0]

Setup: the SPEED+ camera (fx = fy ~ 2988 px, 1920 x 1200, its 5-term lens distortion;
``hullnav.scene.speedplus_camera``), a random target of n points in a 1 m cube (non-planar) or a
1 m square (planar), a uniformly random attitude, the target 6-12 m away and in the image, 1 px
Gaussian noise.  Both solvers get the same distorted pixels: hullnav in centred pixels with the
camera's distortion in its model, cv2 in OpenCV pixels with K and the distortion coefficients.

Per row: the median over the cases of each method's median time per call (the calls of the
methods interleaved, ``--reps`` per case) as CPU time of this process (``time.process_time``:
robust to other processes taking the cores on a loaded machine; every thread counted) and, in
brackets, as wall time; the ratio hullnav / SQPnP; "SQPnP+LM" is
``solvePnP(SQPNP)`` followed by ``cv2.solvePnPRefineLM`` (the fair comparison, since hullnav's
result is refined).  "global" is how often each method's final pose reaches the global minimum of
the reprojection cost (sum of squared pixel residuals on the distorted model): the lowest cost
found by a many-start reference (50 random attitudes, each refined by hullnav's Levenberg-Marquardt
with ``initial``; plus the truth and both methods' results as starts), reached to within
1e-6 relative.  For SQPnP the raw solution is judged after hullnav's LM from it (SQPnP + LM: does
its start lie in the global basin?), and SQPnP+LM as cv2 returns it.
"""

from __future__ import annotations

import argparse
import os
import time
import warnings

import numpy as np

import hullnav
from hullnav.scene import speedplus_camera
from hullnav.scene.cameras import SPEEDPLUS_DIST, SPEEDPLUS_K

try:
    import cv2
except ImportError:  # pragma: no cover
    cv2 = None


def random_rotation(rng) -> np.ndarray:
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    w, x, y, z = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def make_case(rng, cam, n: int, planar: bool, sigma: float = 1.0, dist=(6.0, 12.0)):
    """Target points, noisy centred pixels and the true pose; None if a point leaves the image."""
    for _ in range(100):
        pts = rng.uniform(-0.5, 0.5, (n, 3))
        if planar:
            pts[:, 2] = 0.0
        R = random_rotation(rng)
        z = rng.uniform(*dist)
        c = np.array([rng.uniform(-0.1, 0.1) * z, rng.uniform(-0.06, 0.06) * z, z])
        pose = hullnav.Pose.from_matrix(c, R)
        pr = hullnav.project(cam, pose, pts)
        if np.all(pr.status == 0):
            xy = pr.xy + rng.normal(0, sigma, pr.xy.shape)
            return pts, np.ascontiguousarray(xy), pose
    return None


def cost_at(cam, pose, pts, xy) -> float:
    pr = hullnav.project(cam, pose, pts)
    if not np.all(np.isfinite(pr.xy)):
        return np.inf
    return float(np.sum((pr.xy - xy) ** 2))


def refine(cam, pts, xy, pose):
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return hullnav.estimate_pose(cam, pts, xy, initial=pose, max_iterations=200)
    except hullnav.HullnavError:
        return None


def cv2_pose(rvec, tvec):
    R, _ = cv2.Rodrigues(rvec)
    return hullnav.Pose.from_matrix(np.asarray(tvec, float).ravel(), R)


def reference_cost(rng, cam, pts, xy, starts, n_random: int = 50) -> float:
    """The lowest reprojection cost from many starts (random attitudes and the given poses)."""
    uvn = cam.undistort_points(np.ascontiguousarray(xy))
    spread_img = np.sqrt(np.mean(np.sum((uvn - uvn.mean(0)) ** 2, 1)))
    spread_obj = np.sqrt(np.mean(np.sum((pts - pts.mean(0)) ** 2, 1)))
    depth = spread_obj / max(spread_img, 1e-12)
    ray = np.r_[uvn.mean(0), 1.0]
    ray /= np.linalg.norm(ray)
    best = np.inf
    cands = list(starts)
    for _ in range(n_random):
        R = random_rotation(rng)
        t = depth * ray - R @ pts.mean(0)
        cands.append(hullnav.Pose.from_matrix(t, R))
    for p in cands:
        e = refine(cam, pts, xy, p)
        if e is not None and e.converged:
            best = min(best, cost_at(cam, e.pose, pts, xy))
    return best


def timed(fn) -> tuple[float, float]:
    """(wall, CPU) seconds of one call; the CPU time (this process, every thread) is what the
    call itself used, unaffected by other processes taking the cores."""
    w0, c0 = time.perf_counter(), time.process_time()
    fn()
    c1, w1 = time.process_time(), time.perf_counter()
    return w1 - w0, c1 - c0


def run_row(rng, cam, K, D, n, planar, cases, reps):
    t_h, t_s, t_sl = [], [], []  # per case: (median wall, median CPU)
    g_h = g_s = g_sl = 0
    used = 0
    for _ in range(cases):
        case = make_case(rng, cam, n, planar)
        if case is None:
            continue
        pts, xy, truth = case
        obj = np.ascontiguousarray(pts)
        img = np.ascontiguousarray(xy + [cam.cx, cam.cy])
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")

            def ours():
                try:
                    return hullnav.estimate_pose(cam, pts, xy)
                except hullnav.HullnavError:
                    return None

            def sqpnp():
                return cv2.solvePnP(obj, img, K, D, flags=cv2.SOLVEPNP_SQPNP)

            def sqpnp_lm():
                ok, rv, tv = cv2.solvePnP(obj, img, K, D, flags=cv2.SOLVEPNP_SQPNP)
                return cv2.solvePnPRefineLM(obj, img, K, D, rv, tv)

            est = ours()
            ok, rv, tv = sqpnp()
            rv2, tv2 = sqpnp_lm()
            # interleaved timing
            a, b, c = [], [], []
            for _ in range(reps):
                a.append(timed(ours))
                b.append(timed(sqpnp))
                c.append(timed(sqpnp_lm))
        t_h.append(np.median(a, axis=0))
        t_s.append(np.median(b, axis=0))
        t_sl.append(np.median(c, axis=0))
        used += 1
        p_s = cv2_pose(rv, tv) if ok else None
        p_sl = cv2_pose(rv2, tv2)
        e_s = refine(cam, pts, xy, p_s) if p_s is not None else None
        starts = [truth] + [p for p in (p_s, p_sl) if p is not None]
        if est is not None:
            starts.append(est.pose)
        ref = reference_cost(rng, cam, pts, xy, starts)
        tol = 1e-6 * ref + 1e-9
        c_h = cost_at(cam, est.pose, pts, xy) if est is not None else np.inf
        c_s = cost_at(cam, e_s.pose, pts, xy) if e_s is not None else np.inf
        c_sl = cost_at(cam, p_sl, pts, xy)
        g_h += c_h <= ref + tol
        g_s += c_s <= ref + tol
        g_sl += c_sl <= ref + tol
    return {
        "n": n,
        "planar": planar,
        "cases": used,
        "hullnav_us": 1e6 * np.median(t_h, axis=0),
        "sqpnp_us": 1e6 * np.median(t_s, axis=0),
        "sqpnp_lm_us": 1e6 * np.median(t_sl, axis=0),
        "global_hullnav": g_h / used,
        "global_sqpnp": g_s / used,
        "global_sqpnp_lm": g_sl / used,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", type=int, default=40)
    ap.add_argument("--reps", type=int, default=15)
    ap.add_argument("--ns", default="6,11,30,60,100,300,1000")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    if cv2 is None:
        raise SystemExit("needs opencv-python (cv2)")
    cam = speedplus_camera()
    K = np.ascontiguousarray(SPEEDPLUS_K, dtype=float)
    D = np.ascontiguousarray(SPEEDPLUS_DIST, dtype=float)
    ns = [int(v) for v in args.ns.split(",")]
    print(f"# bench_cold_start: {args.cases} cases per row, {args.reps} interleaved reps per case, seed {args.seed}")
    print(f"# load average at start: {os.getloadavg()[0]:.2f} ({os.cpu_count()} cores); cv2 {cv2.__version__}")
    print("# times: median over the cases of each case's median per call, CPU time (wall time in brackets)")
    print(
        "| target | n | hullnav (µs) | SQPnP (µs) | hullnav / SQPnP | SQPnP+LM (µs) | hullnav / (SQPnP+LM) "
        "| global: hullnav | SQPnP (+ LM from it) | SQPnP+LM |"
    )
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for planar in (False, True):
        for n in ns:
            rng = np.random.default_rng([args.seed, n, int(planar)])
            r = run_row(rng, cam, K, D, n, planar, args.cases, args.reps)
            h, s, sl = r["hullnav_us"], r["sqpnp_us"], r["sqpnp_lm_us"]
            print(
                f"| {'planar' if planar else 'non-planar'} | {n} | {h[1]:.0f} ({h[0]:.0f}) | {s[1]:.0f} ({s[0]:.0f}) "
                f"| {h[1] / s[1]:.2f} ({h[0] / s[0]:.2f}) | {sl[1]:.0f} ({sl[0]:.0f}) "
                f"| {h[1] / sl[1]:.2f} ({h[0] / sl[0]:.2f}) | {100 * r['global_hullnav']:.0f} % "
                f"| {100 * r['global_sqpnp']:.0f} % | {100 * r['global_sqpnp_lm']:.0f} % |",
                flush=True,
            )
    print(f"# load average at end: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
