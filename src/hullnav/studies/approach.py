"""An approach sequence: the chaser closes from 20 m to 2 m while the target rotates slowly.

At each frame the target's feature points are projected at the true pose, Gaussian pixel noise is
added and a fraction of the correspondences is replaced by mismatches (random image points near the
target); then, as a real system would: :func:`reject_outliers` once per frame, then for each
selection method :func:`select_from_image` among the inliers (linearised at the consensus pose) and
:func:`estimate_pose` from the selected points only (started from the consensus pose by default; ``init="cold"``:
the core's DLT initialisation, which on a planar target must pick one branch of the two-fold
ambiguity by residual; ``init="tracking"``: the previous frame's estimate).  Each frame repeats this for
``trials`` noise draws, each from ``default_rng([trial, frame, seed])``.

Recorded per frame and method: RMS position / attitude error against the truth and the prediction
sigma * DOP (DOP of the selected subset at the true pose), the number of points used, the estimator
time (fastest of ``repeats`` calls, median over the trials), the selection time (``select_seconds``: the whole
:func:`select_from_image` call, linearisation and DOP evaluation included; ``method_seconds``: the
linearisation, hull and method without the DOP evaluation, ``Selection.seconds``), and the gross errors
(an error beyond 6 predicted standard deviations on any axis, e.g. the wrong branch of the planar
ambiguity).  Numbers only; figures in ``hullnav.report.pipeline``.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass

import numpy as np

from ..core.errors import HullnavError, InvalidInputError
from ..core.estimate import estimate_pose
from ..core.model import Camera, Pose, dop, project
from ..core.spec import parse_spec
from ..image.pipeline import select_from_image
from ..image.robust import reject_outliers
from ..image.synthetic import add_mismatches
from ._config import FOCAL_MM, HEIGHT, PIXEL_UM, WIDTH, SensorCamera, available_methods

DEFAULT_METHODS = ("hull", "exchange", "greedy", "random", "all")
INITS = ("consensus", "cold", "tracking")


@dataclass(frozen=True)
class ApproachConfig(SensorCamera):
    start_m: float = 20.0
    end_m: float = 2.0
    frames: int = 40
    n_points: int = 60
    target_size: float = 2.0  # side of the square target, m
    depth: float = 0.0  # extent along the target's z axis, m (0: planar, the paper's case)
    offset: tuple = (0.04, -0.03)  # lateral offset of the target per metre of range (line-of-sight approach)
    attitude0_deg: tuple = (20.0, 10.0, 25.0)
    rate_deg: tuple = (0.2, 0.1, 1.0)  # attitude change per frame, degrees (a slow tumble, mostly about z)
    sigma_px: float = 0.5
    outlier_fraction: float = 0.15
    threshold_px: float = 3.0
    trials: int = 5
    init: str = "consensus"  # estimator start: "consensus" (the RANSAC pose), "cold" (the core's
    # DLT initialisation) or "tracking" (the previous frame's estimate)
    repeats: int = 5  # timing: the fastest of this many estimator calls
    seed: int = 0
    focal_mm: float = FOCAL_MM  # the paper's Table 1 sensor (hullnav.core.sensor)
    pixel_um: float = PIXEL_UM
    width: int = WIDTH
    height: int = HEIGHT

    def ranges(self) -> np.ndarray:
        return np.geomspace(self.start_m, self.end_m, self.frames)

    def pose(self, frame: int) -> Pose:
        r = self.ranges()[frame]
        att = np.array(self.attitude0_deg) + frame * np.array(self.rate_deg)
        return Pose.from_euler([self.offset[0] * r, self.offset[1] * r, r], list(att), degrees=True)


def target_points(cfg: ApproachConfig) -> np.ndarray:
    rng = np.random.default_rng([0, 7, cfg.seed])  # the target's features: fixed for the whole approach
    pts = np.zeros((cfg.n_points, 3))
    pts[:, :2] = rng.uniform(-cfg.target_size / 2, cfg.target_size / 2, (cfg.n_points, 2))
    if cfg.depth > 0:
        pts[:, 2] = rng.uniform(-cfg.depth / 2, cfg.depth / 2, cfg.n_points)
    return pts


def measurements(cfg: ApproachConfig, cam: Camera, pose: Pose, pts: np.ndarray, rng):
    """Visible correspondences with noise and mismatches: (point rows, image xy, mismatch mask)."""
    proj = project(cam, pose, pts)
    vis = proj.visible_indices
    xy = proj.xy[vis] + rng.normal(0.0, cfg.sigma_px, (len(vis), 2))
    bad = add_mismatches(xy, cfg.outlier_fraction, rng)
    return vis, xy, bad


def _angle_err(a, b):
    return (a - b + np.pi) % (2 * np.pi) - np.pi


def run_approach(cfg: ApproachConfig = ApproachConfig(), methods=DEFAULT_METHODS, progress=None) -> dict:
    if cfg.frames < 1 or cfg.trials < 1 or cfg.n_points < 6:
        raise InvalidInputError("need frames >= 1, trials >= 1 and n_points >= 6")
    if not (0 <= cfg.outlier_fraction < 0.6):
        raise InvalidInputError(f"outlier_fraction must be in [0, 0.6), got {cfg.outlier_fraction}")
    if cfg.init not in INITS:
        raise InvalidInputError(f"init must be one of {', '.join(INITS)}, got {cfg.init!r}")
    if not (cfg.start_m > 0 and cfg.end_m > 0):
        raise InvalidInputError("ranges must be > 0")
    methods = available_methods(methods)
    specs = {m: parse_spec(m) for m in methods}
    cam, pts = cfg.camera(), target_points(cfg)
    ranges = cfg.ranges()
    keys = (
        "rms_position_m",
        "predicted_position_m",
        "rms_attitude_rad",
        "predicted_attitude_rad",
        "k",
        "estimate_seconds",
        "select_seconds",
        "method_seconds",
        "failures",
        "outliers_selected",
        "gross_errors",
    )
    per = {m: {k: [] for k in keys} for m in methods}
    ransac = {"seconds": [], "n_visible": [], "n_inliers": [], "missed_outliers": [], "rejected_inliers": []}
    prev = {m: [None] * cfg.trials for m in methods}
    t_start = time.perf_counter()
    for f in range(cfg.frames):
        pose = cfg.pose(f)
        truth = np.r_[pose.position, pose.euler_rad]
        acc = {
            m: {
                "e": [],
                "pv": [],
                "ea": [],
                "av": [],
                "k": [],
                "ts": [],
                "tsel": [],
                "tm": [],
                "fail": 0,
                "bad": 0,
                "gross": 0,
            }
            for m in methods
        }
        rs = {"t": [], "nv": [], "ni": [], "miss": [], "rej": []}
        for trial in range(cfg.trials):
            rng = np.random.default_rng([trial, f, cfg.seed])
            vis, xy, bad = measurements(cfg, cam, pose, pts, rng)
            P = pts[vis]
            t0 = time.perf_counter()
            try:
                cons = reject_outliers(cam, P, xy, threshold_px=cfg.threshold_px, seed=trial)
            except HullnavError:
                for m in methods:
                    acc[m]["fail"] += 1
                continue
            rs["t"].append(time.perf_counter() - t0)
            rs["nv"].append(len(vis))
            rs["ni"].append(cons.n_inliers)
            rs["miss"].append(int(np.sum(cons.mask & bad)))
            rs["rej"].append(int(np.sum(~cons.mask & ~bad)))
            for m in methods:
                a = acc[m]
                try:
                    t1 = time.perf_counter()
                    sel = select_from_image(
                        cam,
                        P,
                        xy,
                        specs[m].method,
                        criterion=specs[m].criterion,
                        pose=cons.pose,
                        inliers=cons.mask,
                        sigma_px=cfg.sigma_px,
                        seed=trial,
                    )
                    tsel = time.perf_counter() - t1
                    idx = sel.indices
                    init = {"consensus": cons.pose, "cold": None, "tracking": prev[m][trial]}[cfg.init]
                    times = []
                    for _ in range(max(1, cfg.repeats)):
                        t2 = time.perf_counter()
                        est = estimate_pose(cam, P[idx], xy[idx], initial=init, sigma_px=cfg.sigma_px)
                        times.append(time.perf_counter() - t2)
                except HullnavError:
                    a["fail"] += 1
                    prev[m][trial] = None
                    continue
                prev[m][trial] = est.pose
                err = np.r_[est.pose.position, est.pose.euler_rad] - truth
                err[3:] = _angle_err(err[3:], 0.0)
                d = dop(cam, pose, P, subset=idx, sigma_px=cfg.sigma_px)
                cov = np.diag(d.covariance)
                a["e"].append(np.sum(err[:3] ** 2))
                a["pv"].append(np.sum(cov[:3]))
                a["ea"].append(np.sum(err[3:] ** 2))
                a["av"].append(np.sum(cov[3:]))
                a["k"].append(len(idx))
                a["ts"].append(float(np.min(times)))
                a["gross"] += int(np.any(np.abs(err) > 6 * np.sqrt(cov)))
                a["tsel"].append(tsel)
                a["tm"].append(sel.seconds)
                a["bad"] += int(np.sum(bad[idx]))
        for m in methods:
            a, r = acc[m], per[m]
            ok = len(a["e"]) > 0
            nan = float("nan")
            r["rms_position_m"].append(float(np.sqrt(np.mean(a["e"]))) if ok else nan)
            r["predicted_position_m"].append(float(np.sqrt(np.mean(a["pv"]))) if ok else nan)
            r["rms_attitude_rad"].append(float(np.sqrt(np.mean(a["ea"]))) if ok else nan)
            r["predicted_attitude_rad"].append(float(np.sqrt(np.mean(a["av"]))) if ok else nan)
            r["k"].append(float(np.mean(a["k"])) if ok else nan)
            r["estimate_seconds"].append(float(np.median(a["ts"])) if ok else nan)
            r["select_seconds"].append(float(np.median(a["tsel"])) if ok else nan)
            r["method_seconds"].append(float(np.median(a["tm"])) if ok else nan)
            r["failures"].append(int(a["fail"]))
            r["outliers_selected"].append(int(a["bad"]))
            r["gross_errors"].append(int(a["gross"]))
        ransac["seconds"].append(float(np.median(rs["t"])) if rs["t"] else float("nan"))
        ransac["n_visible"].append(float(np.mean(rs["nv"])) if rs["nv"] else 0.0)
        ransac["n_inliers"].append(float(np.mean(rs["ni"])) if rs["ni"] else 0.0)
        ransac["missed_outliers"].append(int(np.sum(rs["miss"])))
        ransac["rejected_inliers"].append(int(np.sum(rs["rej"])))
        if progress:
            progress(f"frame {f + 1}/{cfg.frames}: range {ranges[f]:.2f} m")
    summary = {}
    base = per.get("all")
    for m in methods:
        r = per[m]
        pe, pp = np.array(r["rms_position_m"]), np.array(r["predicted_position_m"])
        ae, ap = np.array(r["rms_attitude_rad"]), np.array(r["predicted_attitude_rad"])
        ts, tsel = np.array(r["estimate_seconds"]), np.array(r["select_seconds"])
        s = {
            "mean_k": float(np.nanmean(r["k"])),
            "median_position_ratio": float(np.nanmedian(pe / pp)),
            "median_attitude_ratio": float(np.nanmedian(ae / ap)),
            "position_error_m_at_end": float(pe[-1]),
            "attitude_error_deg_at_end": float(np.degrees(ae[-1])),
            "position_error_m_at_start": float(pe[0]),
            "attitude_error_deg_at_start": float(np.degrees(ae[0])),
            "estimate_seconds_total": float(np.nansum(ts)),
            "select_seconds_total": float(np.nansum(tsel)),
            "method_seconds_total": float(np.nansum(r["method_seconds"])),
            "failures": int(np.sum(r["failures"])),
            "outliers_selected": int(np.sum(r["outliers_selected"])),
            "gross_errors": int(np.sum(r["gross_errors"])),
            "trials": int(cfg.frames * cfg.trials),
        }
        if base is not None:
            tb = np.nansum(base["estimate_seconds"])
            s["estimate_time_vs_all"] = float(s["estimate_seconds_total"] / tb)
            s["select_plus_estimate_vs_all"] = float(
                (s["estimate_seconds_total"] + s["select_seconds_total"]) / (tb + np.nansum(base["select_seconds"]))
            )
            s["method_plus_estimate_vs_all"] = float(
                (s["estimate_seconds_total"] + s["method_seconds_total"]) / (tb + np.nansum(base["method_seconds"]))
            )
            s["position_error_vs_all"] = float(np.nanmedian(pe / np.array(base["rms_position_m"])))
        summary[m] = s
    return {
        "config": asdict(cfg),
        "methods": methods,
        "range_m": [float(v) for v in ranges],
        "per_method": per,
        "ransac": ransac,
        "summary": summary,
        "seconds_total": time.perf_counter() - t_start,
    }
