"""Monte Carlo check that DOP predicts the real error of a pose estimator.

For each trial: random feature points on the target, select with each method, add Gaussian pixel
noise to the selected points' image coordinates, estimate the pose (``estimate_pose``) and compare
the error with the prediction sigma * DOP (and the per-axis standard deviations with the
covariance's diagonal).  Every trial's generator is ``default_rng([trial_id, experiment_id,
seed])``, so results do not depend on how the trials are split.  Numbers only: plots live in
``hullnav.plots``, the command line in ``hullnav.cli.validate``.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field, replace

import numpy as np

from .errors import HullnavError, InvalidInputError
from .estimate import estimate_pose
from .model import Camera, Pose, dop, project
from .select import methods as registered_methods
from .select import select

DEFAULT_METHODS = ("hull", "exchange", "all")


@dataclass(frozen=True)
class Scenario:
    """One validation experiment."""

    position: tuple = (0.5, 1.0, 10.0)        # m
    attitude_deg: tuple = (30.0, 10.0, 25.0)  # the paper's (phi, theta, psi)
    n_points: int = 20
    sigma_px: float = 0.5
    target_size: float = 1.0                  # side of the square target, m
    depth: float = 0.0                        # extent of the target along its z axis, m (0: planar)
    init: str = "truth"                       # "truth" (a tracking filter's prior) or "cold"
    focal_mm: float = 3.8
    pixel_um: float = 8.9
    width: int = 1280
    height: int = 768

    def camera(self) -> Camera:
        return Camera.from_sensor(self.focal_mm, self.pixel_um, self.width, self.height)

    def pose(self) -> Pose:
        return Pose.from_euler(list(self.position), list(self.attitude_deg))


def available_methods(requested) -> list[str]:
    have = registered_methods()
    out = [m for m in requested if m in have]
    missing = [m for m in requested if m not in have]
    if missing and not out:
        raise InvalidInputError(f"no such selection method(s): {', '.join(missing)}")
    return out


def target_points(rng, sc: Scenario) -> np.ndarray:
    n, s = sc.n_points, sc.target_size
    pts = np.zeros((n, 3))
    pts[:, :2] = rng.uniform(-s / 2, s / 2, (n, 2))
    if sc.depth > 0:
        pts[:, 2] = rng.uniform(-sc.depth / 2, sc.depth / 2, n)
    return pts


def run_trial(sc: Scenario, methods, trial_id: int, experiment_id: int, seed: int) -> dict:
    """One trial: per method, the error (6,), the predicted covariance diagonal (6,), the DOPs,
    the estimator's time, and whether it failed."""
    rng = np.random.default_rng([trial_id, experiment_id, seed])
    cam, pose = sc.camera(), sc.pose()
    pts = target_points(rng, sc)
    xy_true = project(cam, pose, pts).xy
    noise = rng.normal(0.0, sc.sigma_px, xy_true.shape)   # one noise draw shared by every method
    truth = np.r_[pose.position, pose.euler_rad]
    out = {}
    for m in methods:
        rec = {"ok": False}
        try:
            sel = select(cam, pose, pts, method=m, sigma_px=sc.sigma_px)
            idx = sel.indices
            xy = xy_true[idx] + noise[idx]
            t0 = time.perf_counter()
            est = estimate_pose(cam, pts[idx], xy, initial=pose if sc.init == "truth" else None,
                                sigma_px=sc.sigma_px)
            dt = time.perf_counter() - t0
            ang = est.pose.euler_rad
            err = np.r_[est.pose.position, ang] - truth
            err[3:] = (err[3:] + np.pi) % (2 * np.pi) - np.pi
            d = dop(cam, pose, pts, subset=idx, sigma_px=sc.sigma_px)
            rec = {"ok": True, "k": int(len(idx)), "err": err, "pred_var": np.diag(d.covariance).copy(),
                   "pdop": d.pdop, "adop": d.adop, "seconds": dt}
        except HullnavError as exc:
            rec = {"ok": False, "error": str(exc)}
        out[m] = rec
    return out


@dataclass
class MethodSummary:
    method: str
    trials: int
    failures: int
    mean_k: float
    rms_position_m: float            # sqrt(mean |dt|^2), measured
    predicted_position_m: float      # sqrt(mean sigma^2 PDOP^2)
    position_ratio: float            # measured / predicted
    rms_attitude_rad: float
    predicted_attitude_rad: float
    attitude_ratio: float
    axis_std: list = field(default_factory=list)        # measured per-axis std (t_x..psi)
    axis_predicted: list = field(default_factory=list)  # sqrt(mean predicted variance)
    outliers: int = 0                # trials with an error beyond 6 sigma (e.g. the planar ambiguity)
    mean_estimator_seconds: float = 0.0


def summarise(trials: list[dict], methods) -> dict[str, MethodSummary]:
    res = {}
    for m in methods:
        recs = [t[m] for t in trials if t[m]["ok"]]
        fails = sum(1 for t in trials if not t[m]["ok"])
        if not recs:
            res[m] = MethodSummary(m, len(trials), fails, 0, *([float("nan")] * 6))
            continue
        E = np.array([r["err"] for r in recs])
        V = np.array([r["pred_var"] for r in recs])
        z = np.abs(E) / np.sqrt(V)
        rp, pp = float(np.sqrt(np.mean(np.sum(E[:, :3] ** 2, 1)))), float(np.sqrt(np.mean(np.sum(V[:, :3], 1))))
        ra, pa = float(np.sqrt(np.mean(np.sum(E[:, 3:] ** 2, 1)))), float(np.sqrt(np.mean(np.sum(V[:, 3:], 1))))
        res[m] = MethodSummary(
            method=m, trials=len(trials), failures=fails, mean_k=float(np.mean([r["k"] for r in recs])),
            rms_position_m=rp, predicted_position_m=pp, position_ratio=rp / pp,
            rms_attitude_rad=ra, predicted_attitude_rad=pa, attitude_ratio=ra / pa,
            axis_std=[float(v) for v in np.sqrt(np.mean(E**2, 0))],
            axis_predicted=[float(v) for v in np.sqrt(np.mean(V, 0))],
            outliers=int(np.sum(np.any(z > 6, axis=1))),
            mean_estimator_seconds=float(np.mean([r["seconds"] for r in recs])))
    return res


def run_experiment(sc: Scenario, methods, trials: int, experiment_id: int, seed: int) -> dict[str, MethodSummary]:
    ts = [run_trial(sc, methods, i, experiment_id, seed) for i in range(trials)]
    return summarise(ts, methods)


def validate(sc: Scenario, methods=DEFAULT_METHODS, trials: int = 1000, seed: int = 0,
             sigmas=(0.1, 0.25, 0.5, 1, 2, 4, 8), ranges=(3, 5, 10, 20, 40), depths=(0.0, 0.25, 0.5, 1.0),
             sweep_trials: int = 300, progress=None) -> dict:
    """The whole validation: the main experiment (cold and tracking starts), sweeps over the noise
    level, the range and the target's depth extent. Returns a JSON-ready dict."""
    methods = available_methods(methods)
    out = {"scenario": asdict(sc), "methods": methods, "trials": trials, "seed": seed, "timing": {}}
    exp = 0

    def step(label):
        if progress:
            progress(label)

    main = {}
    for init in ("truth", "cold"):
        step(f"main ({init} start)")
        r = run_experiment(replace(sc, init=init), methods, trials, exp, seed)
        main[init] = {m: asdict(s) for m, s in r.items()}
        exp += 1
    out["main"] = main
    out["timing"]["estimator_seconds"] = {m: main["truth"][m]["mean_estimator_seconds"] for m in methods}
    for init in main.values():
        for s in init.values():
            s.pop("mean_estimator_seconds", None)
    noise = {}
    for s in sigmas:
        step(f"sigma {s} px")
        r = run_experiment(replace(sc, sigma_px=float(s)), methods, sweep_trials, 100 + exp, seed)
        noise[str(s)] = {m: {"position_ratio": v.position_ratio, "attitude_ratio": v.attitude_ratio,
                             "outliers": v.outliers, "failures": v.failures} for m, v in r.items()}
        exp += 1
    out["noise_sweep"] = noise
    rng_sweep = {}
    for z in ranges:
        step(f"range {z} m")
        p = (sc.position[0], sc.position[1], float(z))
        r = run_experiment(replace(sc, position=p), methods, sweep_trials, 100 + exp, seed)
        rng_sweep[str(z)] = {m: {"position_ratio": v.position_ratio, "attitude_ratio": v.attitude_ratio,
                                 "rms_position_m": v.rms_position_m, "predicted_position_m": v.predicted_position_m,
                                 "outliers": v.outliers, "failures": v.failures} for m, v in r.items()}
        exp += 1
    out["range_sweep"] = rng_sweep
    depth = {}
    for dz in depths:
        step(f"depth {dz} m")
        r = run_experiment(replace(sc, depth=float(dz)), methods, sweep_trials, 100 + exp, seed)
        depth[str(dz)] = {m: {"predicted_position_m": v.predicted_position_m,
                              "predicted_attitude_rad": v.predicted_attitude_rad,
                              "position_ratio": v.position_ratio, "mean_k": v.mean_k,
                              "failures": v.failures} for m, v in r.items()}
        exp += 1
    out["depth_sweep"] = depth
    return out
