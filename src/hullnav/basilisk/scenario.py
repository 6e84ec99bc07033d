"""The closed-loop approach in Basilisk: target tumbling in a circular LEO orbit, chaser on a V-bar
approach flown on the relative-navigation filter's estimate, the hullnav pose sensor as its only
relative measurement.  One run = one method and one noise seed; every method of a run shares the
noise draws (``default_rng([run, frame, seed])``), though not the trajectory (the loop is closed on
each method's own estimates).

Basilisk layout: process "bskProcess" with the task "dynTask" (``dynamicsStep``, priority 100:
two ``spacecraft.Spacecraft`` with Earth point-mass gravity and one ``extForceTorque`` on the
chaser) and the task "navTask" (``1/frameRate``, priority 50: ``HullnavPoseSensor`` ->
``RelNavFilterModule`` -> ``ApproachGuidance``, in that order), and ``scStateOutMsg`` recorders of both
spacecraft at the frame rate for the truth.
"""

from __future__ import annotations

import math
import time
import warnings
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass

import numpy as np
from Basilisk.simulation import extForceTorque, spacecraft
from Basilisk.utilities import SimulationBaseClass, macros, orbitalMotion, simIncludeGravBody

import hullnav

from ..core.spec import POINTS, parse_spec
from ._rot import dcm_to_mrp, hill_dcm, logm3, mrp_to_dcm
from .features import FeatureModel
from .filter import nees_bounds
from .modules import ApproachGuidance, RelNavFilterModule
from .sensor import HullnavPoseSensor

DEFAULT_METHODS = ("all", "hull", "hull@predicted", "exchange:gdop", "optimal:gdop", "random")
#: camera mounting on the chaser: camera z (boresight) = body +y, camera x = body +x, camera y = body -z
SIGMA_CB = tuple(dcm_to_mrp(np.array([[1.0, 0, 0], [0, 0, -1.0], [0, 1.0, 0]])))


@dataclass(frozen=True)
class ScenarioConfig:
    altitude_km: float = 500.0
    inclination_deg: float = 51.6
    target_mass: float = 400.0
    target_inertia: tuple = (250.0, 350.0, 450.0)  # kg m^2, principal
    tumble_deg_s: float = 2.0
    tumble_axis: tuple = (0.45, 0.35, 0.82)  # in T: not a principal axis
    target_sigma0: tuple = (0.1, -0.2, 0.3)  # MRP sigma_TN at t = 0
    chaser_mass: float = 150.0
    chaser_inertia: tuple = (40.0, 50.0, 60.0)
    sigma_v0: float = 0.05  # m/s: the chaser's initial velocity in H is drawn from
    # N(0, sigma_v0^2) per run (default_rng([run, 0x5630, seed]));
    # the filter starts at v = 0 with this sigma
    start_m: float = 50.0
    end_m: float = 2.0
    approach_s: float = 240.0
    hold_s: float = 20.0
    frame_hz: float = 1.0
    dynamics_step_s: float = 0.25
    target: str = "box"  # "box" (3-D) or "plate" (planar, features on both faces)
    box_size: tuple = (1.2, 1.0, 0.8)
    per_face: int = 10
    plate_size: float = 1.2
    plate_points: int = 60
    focal_px: float = 1000.0
    width: int = 1280
    height: int = 1024
    sigma_px: float = 0.5
    outlier_fraction: float = 0.1
    threshold_px: float = 3.0
    select_on: str = "measured"  # deprecated: "predicted" is the spec suffix "@predicted"
    frame_budget_s: float = 0.01  # select + estimate
    budget_limits_search: bool = True  # the budget is also the searches' time_limit (exchange,
    # optimal: flight-like, but then their choice depends on the
    # machine's load); False: only accounted (reproducible)
    q_acc: float = 1e-10  # m^2/s^3
    nis_gate: float | None = None  # RelNavFilterModule.nisGate (e.g. 22.46: chi2(6) 99.9 %)
    q_omega: float = 3e-7  # rad^2/s^3
    seed: int = 0

    def __post_init__(self):
        if self.select_on not in POINTS:
            raise hullnav.InvalidInputError(f"select_on must be 'measured' or 'predicted', got {self.select_on!r}")
        if self.select_on != "measured":
            warnings.warn(
                "ScenarioConfig.select_on is deprecated and will be removed in the next release; put the "
                "points in the method spec: 'hull@predicted'",
                DeprecationWarning,
                stacklevel=3,
            )

    def sensor_spec(self, method: str) -> str:
        """The pose sensor's spec for ``method``: the deprecated ``select_on="predicted"`` becomes the
        suffix of a spec without one."""
        if self.select_on == "measured" or parse_spec(method, points=True).points is not None:
            return method
        return method + "@predicted"

    def camera(self) -> hullnav.Camera:
        return hullnav.Camera(self.focal_px, width=self.width, height=self.height)

    def features(self) -> FeatureModel:
        if self.target == "box":
            return FeatureModel.box(self.box_size, self.per_face, self.seed)
        if self.target == "plate":
            return FeatureModel.plate(self.plate_size, self.plate_points, self.seed, two_sided=True)
        raise hullnav.InvalidInputError(f"target must be 'box' or 'plate', got {self.target!r}")

    @property
    def duration_s(self) -> float:
        return self.approach_s + self.hold_s


def _sim_one(cfg: ScenarioConfig, method: str, run: int, noise_seed: int | None = None) -> dict:
    """One closed-loop approach; returns per-frame arrays.  The run's random draws (the chaser's
    initial velocity, each frame's pixel noise and mismatches) come from ``default_rng([run, ...,
    noise_seed])``; ``noise_seed`` defaults to ``cfg.seed`` (which also fixes the feature model).  The
    Monte Carlo campaign (:mod:`hullnav.basilisk.montecarlo`) derives it per trial."""
    parse_spec(method, points=True)
    noise_seed = cfg.seed if noise_seed is None else int(noise_seed)
    sim = SimulationBaseClass.SimBaseClass()
    proc = sim.CreateNewProcess("bskProcess")
    dyn_ns = macros.sec2nano(cfg.dynamics_step_s)
    frame_ns = macros.sec2nano(1.0 / cfg.frame_hz)
    proc.addTask(sim.CreateNewTask("dynTask", dyn_ns), 100)
    proc.addTask(sim.CreateNewTask("navTask", frame_ns), 50)

    target = spacecraft.Spacecraft()
    target.ModelTag = "target"
    chaser = spacecraft.Spacecraft()
    chaser.ModelTag = "chaser"
    for sc, m, I in ((target, cfg.target_mass, cfg.target_inertia), (chaser, cfg.chaser_mass, cfg.chaser_inertia)):
        sc.hub.mHub = m
        sc.hub.r_BcB_B = [[0.0], [0.0], [0.0]]
        sc.hub.IHubPntBc_B = np.diag(I).tolist()
        sim.AddModelToTask("dynTask", sc, 20)
    grav = simIncludeGravBody.gravBodyFactory()
    earth = grav.createEarth()
    earth.isCentralBody = True
    mu = earth.mu
    grav.addBodiesTo(target)
    grav.addBodiesTo(chaser)
    ext = extForceTorque.ExtForceTorque()
    ext.ModelTag = "chaserForceTorque"
    chaser.addDynamicEffector(ext)
    sim.AddModelToTask("dynTask", ext, 30)

    oe = orbitalMotion.ClassicElements()
    oe.a = orbitalMotion.REQ_EARTH * 1e3 + cfg.altitude_km * 1e3
    oe.e, oe.i, oe.Omega, oe.omega, oe.f = 0.0, math.radians(cfg.inclination_deg), 0.3, 0.0, 0.2
    rT, vT = orbitalMotion.elem2rv(mu, oe)
    rT, vT = np.asarray(rT, float), np.asarray(vT, float)
    HN = hill_dcm(rT, vT)
    n = math.sqrt(mu / oe.a**3)
    r0_H = np.array([0.0, -cfg.start_m, 0.0])  # chaser behind the target on V-bar
    rC = rT + HN.T @ r0_H
    v0_H = np.random.default_rng([run, 0x5630, noise_seed]).normal(0.0, cfg.sigma_v0, 3)
    vC = vT + HN.T @ (v0_H + np.cross([0.0, 0.0, n], r0_H))  # v0_H relative to the Hill frame
    target.hub.r_CN_NInit, target.hub.v_CN_NInit = rT.tolist(), vT.tolist()
    chaser.hub.r_CN_NInit, chaser.hub.v_CN_NInit = rC.tolist(), vC.tolist()
    target.hub.sigma_BNInit = [[s] for s in cfg.target_sigma0]
    ax = np.asarray(cfg.tumble_axis, float)
    target.hub.omega_BN_BInit = [[w] for w in math.radians(cfg.tumble_deg_s) * ax / np.linalg.norm(ax)]
    chaser.hub.sigma_BNInit = [[s] for s in dcm_to_mrp(HN)]  # body = Hill frame: +y (boresight) at the target
    chaser.hub.omega_BN_BInit = [[0.0], [0.0], [n]]

    sensor = HullnavPoseSensor()
    sensor.ModelTag = "hullnavPoseSensor"
    sensor.camera, sensor.features = cfg.camera(), cfg.features()
    sensor.cameraPos_B, sensor.sigma_CB = [0.0, 0.0, 0.0], list(SIGMA_CB)
    sensor.method, sensor.sigmaPx = cfg.sensor_spec(method), cfg.sigma_px
    sensor.outlierFraction, sensor.thresholdPx = cfg.outlier_fraction, cfg.threshold_px
    sensor.frameBudget, sensor.seed, sensor.runId = cfg.frame_budget_s, noise_seed, run
    sensor.budgetLimitsSearch = bool(cfg.budget_limits_search)
    sensor.chaserStateInMsg.subscribeTo(chaser.scStateOutMsg)
    sensor.targetStateInMsg.subscribeTo(target.scStateOutMsg)

    filt = RelNavFilterModule()
    filt.ModelTag = "relNavFilter"
    filt.cameraPos_B, filt.sigma_CB = sensor.cameraPos_B, sensor.sigma_CB
    filt.chaserMass, filt.qAcc, filt.qOmega = cfg.chaser_mass, cfg.q_acc, cfg.q_omega
    filt.nisGate = cfg.nis_gate
    filt.sigmaV0 = cfg.sigma_v0
    filt.relPoseInMsg.subscribeTo(sensor.relPoseOutMsg)
    filt.chaserStateInMsg.subscribeTo(chaser.scStateOutMsg)
    filt.targetStateInMsg.subscribeTo(target.scStateOutMsg)

    guid = ApproachGuidance()
    guid.ModelTag = "approachGuidance"
    guid.filterModule = filt
    guid.startRange, guid.endRange, guid.approachTime = cfg.start_m, cfg.end_m, cfg.approach_s
    guid.chaserMass = cfg.chaser_mass
    guid.chaserStateInMsg.subscribeTo(chaser.scStateOutMsg)
    guid.targetStateInMsg.subscribeTo(target.scStateOutMsg)
    filt.cmdForceInMsg.subscribeTo(guid.cmdForceOutMsg)
    ext.cmdForceInertialInMsg.subscribeTo(guid.cmdForceOutMsg)
    ext.cmdTorqueInMsg.subscribeTo(guid.cmdTorqueOutMsg)

    sim.AddModelToTask("navTask", sensor, 30)
    sim.AddModelToTask("navTask", filt, 20)
    sim.AddModelToTask("navTask", guid, 10)
    recT = target.scStateOutMsg.recorder(frame_ns)
    recC = chaser.scStateOutMsg.recorder(frame_ns)
    sim.AddModelToTask("dynTask", recT, 0)
    sim.AddModelToTask("dynTask", recC, 0)

    t0 = time.perf_counter()
    sim.InitializeSimulation()
    sim.ConfigureStopTime(macros.sec2nano(cfg.duration_s))
    sim.ExecuteSimulation()
    wall = time.perf_counter() - t0
    return _collect(cfg, sensor, filt, recT, recC, wall)


def _collect(cfg, sensor, filt, recT, recC, wall) -> dict:
    times = np.round(recT.times() * 1e-9, 6)
    recT_w = recT.omega_BN_B
    idx = {t: i for i, t in enumerate(times)}
    F = len(sensor.frames)

    out = {
        k: np.full(F, np.nan)
        for k in (
            "t",
            "range_m",
            "meas_pos_err",
            "meas_att_err",
            "meas_nees",
            "meas_pred_pos",
            "meas_pred_att",
            "filt_pos_err",
            "filt_att_err",
            "filt_pos_nees",
            "filt_att_nees",
            "filt_vel_nees",
            "filt_rate_nees",
            "nis",
            "filt_pos_3sigma",
            "filt_att_3sigma",
            "k",
            "n_seen",
            "reject_s",
            "select_s",
            "estimate_s",
            "select_estimate_s",
        )
    }
    out["valid"] = np.zeros(F, bool)
    out["in_budget"] = np.zeros(F, bool)
    out["outliers_selected"] = np.zeros(F, int)
    for j, rec in enumerate(sensor.frames):
        t = round(rec["t"], 6)
        out["t"][j], out["range_m"][j] = t, rec["range"]
        res, truth = rec["result"], rec["truth"]
        out["n_seen"][j] = res.n_seen
        if res.valid:
            out["valid"][j] = True
            e = np.r_[
                np.asarray(truth.position) - np.asarray(res.pose.position),
                logm3(np.asarray(truth.rotation) @ np.asarray(res.pose.rotation).T),
            ]
            cov = res.covariance
            out["meas_pos_err"][j], out["meas_att_err"][j] = np.linalg.norm(e[:3]), np.linalg.norm(e[3:])
            out["meas_pred_pos"][j], out["meas_pred_att"][j] = (
                math.sqrt(np.trace(cov[:3, :3])),
                math.sqrt(np.trace(cov[3:, 3:])),
            )
            out["meas_nees"][j] = float(e @ np.linalg.solve(cov, e))
            out["k"][j] = res.k
            out["outliers_selected"][j] = res.outliers_selected
            s = res.seconds
            out["reject_s"][j], out["select_s"][j], out["estimate_s"][j] = s["reject"], s["select"], s["estimate"]
            out["select_estimate_s"][j] = s["select_estimate"]
            out["in_budget"][j] = rec.get("in_budget", True)
        fl = filt.log[j] if j < len(filt.log) else None
        if fl is None or "r" not in fl or t not in idx:
            continue
        i = idx[t]
        tgt = _payload(recT, i)
        chs = _payload(recC, i)
        from .modules import relative_hill

        r_true, v_true = relative_hill(chs, tgt)
        C_NT_true = mrp_to_dcm(tgt.sigma_BN).T
        P = fl["P"]
        er = r_true - fl["r"]
        ea = logm3(C_NT_true @ fl["C_NT"].T)
        out["filt_pos_err"][j], out["filt_att_err"][j] = np.linalg.norm(er), np.linalg.norm(ea)
        out["filt_pos_nees"][j] = float(er @ np.linalg.solve(P[0:3, 0:3], er))
        out["filt_att_nees"][j] = float(ea @ np.linalg.solve(P[6:9, 6:9], ea))
        ev = v_true - fl["v"]
        out["filt_vel_nees"][j] = float(ev @ np.linalg.solve(P[3:6, 3:6], ev))
        ew = np.asarray(recT_w[i]) - fl["w"]
        out["filt_rate_nees"][j] = float(ew @ np.linalg.solve(P[9:12, 9:12], ew))
        out["filt_pos_3sigma"][j] = 3 * math.sqrt(np.trace(P[0:3, 0:3]))
        out["filt_att_3sigma"][j] = 3 * math.sqrt(np.trace(P[6:9, 6:9]))
        out["nis"][j] = fl["nis"] if fl["updated"] is True else np.nan
    out["wall_s"] = wall
    return out


class _P:
    pass


def _payload(rec, i):
    p = _P()
    p.r_BN_N, p.v_BN_N, p.sigma_BN = rec.r_BN_N[i], rec.v_BN_N[i], rec.sigma_BN[i]
    return p


def _job(args):
    cfg, method, run = args
    out = _sim_one(cfg, method, run)
    return method, run, {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in out.items()}


def run_approach(
    cfg: ScenarioConfig = ScenarioConfig(), methods=DEFAULT_METHODS, runs: int = 1, workers: int = 1, progress=None
) -> dict:
    """Run ``runs`` closed-loop approaches per method (runs 0..runs-1); returns the per-frame records
    ``per_method[method][run]`` and the summary of :func:`summarize`."""
    methods = list(methods)
    for m in methods:
        parse_spec(m, points=True)  # the method name is checked in the sensor
    jobs = [(cfg, m, r) for r in range(runs) for m in methods]
    per = {m: [None] * runs for m in methods}
    t0 = time.perf_counter()
    if workers > 1:
        with ProcessPoolExecutor(workers) as ex:
            for m, r, out in ex.map(_job, jobs):
                per[m][r] = out
                if progress:
                    progress(f"{m} run {r}: {out['wall_s']:.1f} s")
    else:
        for job in jobs:
            m, r, out = _job(job)
            per[m][r] = out
            if progress:
                progress(f"{m} run {r}: {out['wall_s']:.1f} s")
    return {
        "config": asdict(cfg),
        "methods": methods,
        "runs": runs,
        "per_method": per,
        "summary": summarize(per, cfg),
        "seconds_total": time.perf_counter() - t0,
    }


def consistency(records: list[dict], key: str, dof: int) -> dict:
    """Average NEES/NIS over runs at each frame against the two-sided 95 % chi-square bounds."""
    A = np.array([r[key] for r in records], float)  # (runs, frames)
    cnt = np.sum(np.isfinite(A), axis=0)
    ok = cnt == len(records)
    avg = np.full(A.shape[1] if A.ndim == 2 else 0, np.nan)
    if A.size:
        avg[ok] = A[:, ok].mean(axis=0)  # frames where every run has a value
    lo, hi = nees_bounds(dof, len(records))
    a = avg[ok]
    total = np.nansum(A[:, ok])
    N = A[:, ok].size
    glo, ghi = nees_bounds(dof, max(N, 1))
    return {
        "mean": float(np.mean(a)) if a.size else float("nan"),
        "frames": int(a.size),
        "share_within": float(np.mean((a >= lo) & (a <= hi))) if a.size else float("nan"),
        "share_above": float(np.mean(a > hi)) if a.size else float("nan"),
        "bounds": [lo, hi],
        "overall_mean": float(total / N) if N else float("nan"),
        "overall_bounds": [glo, ghi],
        "per_frame": [float(x) for x in avg],
    }


def summarize(per: dict, cfg: ScenarioConfig) -> dict:
    out = {}
    base = per.get("all")
    base_est = None
    if base is not None:
        base_est = np.nansum([np.nansum(r["estimate_s"]) for r in base])
    for m, recs in per.items():
        t = np.asarray(recs[0]["t"])
        final = t >= cfg.approach_s - 1e-9  # the hold at the final range
        cat = lambda key: np.concatenate([np.asarray(r[key], float)[final] for r in recs])  # noqa: E731
        valid = np.concatenate([np.asarray(r["valid"], bool) for r in recs])
        inb = np.concatenate([np.asarray(r["in_budget"], bool) for r in recs])
        est = np.nansum([np.nansum(r["estimate_s"]) for r in recs])
        s = {
            "final_range_m": float(np.nanmean(cat("range_m"))),
            "final_meas_rms_pos_m": float(np.sqrt(np.nanmean(cat("meas_pos_err") ** 2))),
            "final_meas_rms_att_deg": float(np.degrees(np.sqrt(np.nanmean(cat("meas_att_err") ** 2)))),
            "final_filt_rms_pos_m": float(np.sqrt(np.nanmean(cat("filt_pos_err") ** 2))),
            "final_filt_rms_att_deg": float(np.degrees(np.sqrt(np.nanmean(cat("filt_att_err") ** 2)))),
            "valid_share": float(np.mean(valid)),
            "in_budget_share": float(np.sum(inb & valid) / max(np.sum(valid), 1)),
            "mean_k": float(np.nanmean(np.concatenate([np.asarray(r["k"], float) for r in recs]))),
            "median_select_estimate_ms": 1e3
            * float(np.nanmedian(np.concatenate([np.asarray(r["select_estimate_s"], float) for r in recs]))),
            "median_reject_ms": 1e3
            * float(np.nanmedian(np.concatenate([np.asarray(r["reject_s"], float) for r in recs]))),
            "estimate_s_total": float(est),
            "outliers_selected": int(sum(np.sum(r["outliers_selected"]) for r in recs)),
            "wall_s_per_run": float(np.mean([r["wall_s"] for r in recs])),
            "meas_nees": consistency(recs, "meas_nees", 6),
            "filt_pos_nees": consistency(recs, "filt_pos_nees", 3),
            "filt_att_nees": consistency(recs, "filt_att_nees", 3),
            "filt_vel_nees": consistency(recs, "filt_vel_nees", 3),
            "filt_rate_nees": consistency(recs, "filt_rate_nees", 3),
            "nis": consistency(recs, "nis", 6),
        }
        if base_est:
            s["estimate_time_vs_all"] = float(est / base_est)
        out[m] = s
    return out
