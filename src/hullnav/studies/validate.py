"""Monte Carlo check that DOP predicts the real error of a pose estimator, on the campaign engine.

:func:`validate` builds a campaign (:func:`campaign_config`), runs it with
:func:`hullnav.campaign.run` (in this process, on a local pool or on Dask; resumable) and
summarises the store (:func:`summarise`).  Each trial (:func:`validation_trial`): random feature
points on the target, the pose, one draw of unit Gaussian pixel noise shared by every method; per
method label, select, add sigma times that noise to the selected points' image coordinates,
estimate the pose (``estimate_pose``) and record the error and the predicted covariance's
diagonal.  Every trial's generator is ``default_rng([trial, experiment_id, seed])``, so the summary
does not depend on how the trials were split, resumed or distributed (only ``timing`` does).
Numbers only: plots live in ``hullnav.report``, the command line in ``hullnav.cli.validate``.
"""

from __future__ import annotations

import json
import math
import tempfile
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from ..core.errors import HullnavError, InvalidInputError
from ..core.spec import parse_spec
from ._config import FOCAL_MM, HEIGHT, PIXEL_UM, WIDTH, available_methods

DEFAULT_METHODS = ("hull", "exchange", "exchange:gdop", "all")
DEFAULT_SIGMAS = (0.1, 0.25, 0.5, 1, 2, 4, 8)
DEFAULT_RANGES = (3, 5, 10, 20, 40)
DEFAULT_DEPTHS = (0.0, 0.25, 0.5, 1.0)
TRIAL = "hullnav.studies.validate:validation_trial"
#: method options read (and removed before ``select``) by :func:`validation_trial`
OWN_OPTIONS = ("init", "sigma_px", "spec")


@dataclass(frozen=True)
class Scenario:
    """The validation's base experiment."""

    position: tuple = (0.5, 1.0, 10.0)  # m
    attitude_deg: tuple = (30.0, 10.0, 25.0)  # the paper's (phi, theta, psi)
    n_points: int = 20
    sigma_px: float = 0.5
    target_size: float = 1.0  # side of the square target, m
    depth: float = 0.0  # extent of the target along its z axis, m (0: planar)
    focal_mm: float = FOCAL_MM  # the paper's Table 1 sensor (hullnav.core.sensor)
    pixel_um: float = PIXEL_UM
    width: int = WIDTH
    height: int = HEIGHT


# --------------------------------------------------------------------------------------------
# the trial function (runs in the campaign's workers)


def validation_trial(cfg: dict, exp: dict, trial: int, rng: np.random.Generator) -> list[dict]:
    """One trial of the validation campaign: one row per method label.

    Draws the points (``campaign.trial.draw_points``: x, y, then z for a target with ``depth_m``),
    the pose, then one (n, 2) unit normal noise draw shared by every label.  A label's options
    ``init`` ("truth": the true pose as the estimator's initial guess, a tracking filter's prior;
    "cold": none) and ``sigma_px`` (its noise level) are this function's; the rest go to ``select``.
    Row: status/error, k, n_visible, pdop/adop/gdop of the subset, ``seconds`` (the estimator's time),
    indices, the pose, and ``extra`` = {"err": estimate - truth (6), "pred_var": diag(sigma^2 G) (6)}.
    """
    from ..campaign.trial import camera_of, draw_points, draw_pose, method_seed
    from ..core.estimate import estimate_pose
    from ..core.model import Pose, dop, project
    from ..core.select import select

    cam = camera_of(cfg)
    pts = draw_points(exp["target"], exp["n"], rng)
    pose6 = draw_pose(exp, rng)
    pose = Pose.from_euler(pose6[:3], pose6[3:], degrees=True)
    posed = dict(zip(("tx", "ty", "tz", "phi", "theta", "psi"), pose6))
    xy_true = project(cam, pose, pts).xy
    noise = rng.standard_normal(xy_true.shape)  # one draw, shared by every method and noise level
    truth = np.r_[pose.position, pose.euler_rad]
    out = []
    for label in exp["methods"]:
        m = cfg["methods"][label]
        opts = dict(m["options"])
        init = opts.pop("init", "truth")
        sigma = float(opts.pop("sigma_px", cfg["camera"]["sigma_px"]))
        opts.pop("spec", None)
        row = {"method": label, **posed}
        try:
            sel = select(
                cam,
                pose,
                pts,
                method=m["method"],
                k=m["k"],
                criterion=m["criterion"],
                sigma_px=sigma,
                time_limit=m["time_limit"],
                seed=method_seed(trial, exp["id"], cfg["seed"], label),
                **opts,
            )
            idx = np.asarray(sel.indices, dtype=np.int64)
            xy = xy_true[idx] + sigma * noise[idx]
            t0 = time.perf_counter()
            est = estimate_pose(cam, pts[idx], xy, initial=pose if init == "truth" else None, sigma_px=sigma)
            dt = time.perf_counter() - t0
            err = np.r_[est.pose.position, est.pose.euler_rad] - truth
            err[3:] = (err[3:] + np.pi) % (2 * np.pi) - np.pi
            d = dop(cam, pose, pts, subset=idx, sigma_px=sigma)
            row.update(
                status="ok",
                k=int(len(idx)),
                n_visible=sel.n_visible,
                pdop=d.pdop,
                adop=d.adop,
                gdop=d.gdop,
                seconds=dt,
                indices=idx,
                extra={"err": [float(v) for v in err], "pred_var": [float(v) for v in np.diag(d.covariance)]},
            )
        except HullnavError as exc:
            row.update(status="error", error=f"{type(exc).__name__}: {exc}")
        out.append(row)
    return out


def _register() -> None:
    # campaign files may only name registered trial functions (hullnav.campaign.registry)
    from ..campaign.registry import register_trial

    assert register_trial(validation_trial) == TRIAL


_register()


# --------------------------------------------------------------------------------------------
# the campaign


def _num_label(x: float) -> str:
    return f"{float(x):g}".replace(".", "p").replace("-", "m")


def _labels(methods) -> dict[str, str]:
    """spec ('exchange:gdop') -> a campaign method label ('exchange_gdop'), unique."""
    out: dict[str, str] = {}
    for spec in methods:
        base = "".join(c if c.isalnum() or c == "-" else "_" for c in spec.replace(":", "_")) or "m"
        lab, i = base, 2
        while lab in out.values():
            lab, i = f"{base}_{i}", i + 1
        out[spec] = lab
    return out


def _key(x: float) -> str:
    return f"{float(x):g}"


def campaign_config(
    sc: Scenario,
    methods=DEFAULT_METHODS,
    trials: int = 1000,
    seed: int = 0,
    sigmas=DEFAULT_SIGMAS,
    ranges=DEFAULT_RANGES,
    depths=DEFAULT_DEPTHS,
    sweep_trials: int = 300,
    inits=("truth", "cold"),
) -> dict:
    """The validation as a normalised campaign configuration.

    Grids: ``main`` (the scenario, ``trials`` trials, every method with each start in ``inits``),
    and with ``sweep_trials`` trials each: ``noise`` (tracking start, one label per method and noise
    level), ``range`` (a ``tz`` sweep), ``depth-<d>`` (the target given a depth extent).  The sweeps
    share their base cell (same pose, points, trials), so the noise sweep's base sigma, the range
    sweep's base range and the depth sweep's base depth are the same trials.
    """
    from ..campaign.config import normalise

    methods = available_methods(methods)
    lab = _labels(methods)
    mdefs: dict = {}

    def label(spec, init, sigma):
        name, crit, _ = parse_spec(spec)
        ln = (
            lab[spec]
            + ("" if init == "truth" else f"-{init}")
            + ("" if float(sigma) == float(sc.sigma_px) else f"-s{_num_label(sigma)}")
        )
        mdefs.setdefault(
            ln, {"method": name, "criterion": crit, "options": {"init": init, "sigma_px": float(sigma), "spec": spec}}
        )
        return ln

    pos, att = [float(v) for v in sc.position], [float(v) for v in sc.attitude_deg]
    target = {"size_m": [float(sc.target_size)] * 2, "center_m": [0.0, 0.0], "depth_m": float(sc.depth)}
    grids = [
        {
            "name": "main",
            "points": [int(sc.n_points)],
            "position": pos,
            "attitude_deg": att,
            "methods": [label(s, i, sc.sigma_px) for i in inits for s in methods],
        }
    ]
    sweep = {"points": [int(sc.n_points)], "position": pos, "attitude_deg": att, "trials": int(sweep_trials)}
    if sigmas:
        grids.append({**sweep, "name": "noise", "methods": [label(s, "truth", sg) for sg in sigmas for s in methods]})
    base = [label(s, "truth", sc.sigma_px) for s in methods]
    if ranges:
        grids.append({**sweep, "name": "range", "methods": base, "sweep": {"tz": [float(z) for z in ranges]}})
    for dz in depths:
        grids.append({**sweep, "name": f"depth-{_key(dz)}", "methods": base, "target": {"depth_m": float(dz)}})
    raw = {
        "name": "validation",
        "study": "validation",
        "seed": int(seed),
        "trials": int(trials),
        "trial": TRIAL,
        "camera": {
            "focal_mm": float(sc.focal_mm),
            "pixel_um": float(sc.pixel_um),
            "width": int(sc.width),
            "height": int(sc.height),
            "sigma_px": float(sc.sigma_px),
        },
        "target": target,
        "methods": mdefs,
        "grid": grids,
    }
    return normalise(raw)


# --------------------------------------------------------------------------------------------
# summaries (from the store)


def _stats(recs: list[tuple], trials: int, failures: int, spec: str) -> dict:
    """Summary of one label in one experiment; recs = (k, seconds, err, pred_var) of the ok rows in
    trial order."""
    out = {"method": spec, "trials": trials, "failures": failures}
    if not recs:
        nan = float("nan")
        out.update(
            mean_k=0.0,
            rms_position_m=nan,
            predicted_position_m=nan,
            position_ratio=nan,
            rms_attitude_rad=nan,
            predicted_attitude_rad=nan,
            attitude_ratio=nan,
            axis_std=[nan] * 6,
            axis_predicted=[nan] * 6,
            outliers=0,
            mean_estimator_seconds=nan,
            median_estimator_seconds=nan,
        )
        return out
    E = np.array([r[2] for r in recs])
    V = np.array([r[3] for r in recs])
    z = np.abs(E) / np.sqrt(V)
    rp, pp = float(np.sqrt(np.mean(np.sum(E[:, :3] ** 2, 1)))), float(np.sqrt(np.mean(np.sum(V[:, :3], 1))))
    ra, pa = float(np.sqrt(np.mean(np.sum(E[:, 3:] ** 2, 1)))), float(np.sqrt(np.mean(np.sum(V[:, 3:], 1))))
    out.update(
        mean_k=math.fsum(r[0] for r in recs) / len(recs),
        rms_position_m=rp,
        predicted_position_m=pp,
        position_ratio=rp / pp,
        rms_attitude_rad=ra,
        predicted_attitude_rad=pa,
        attitude_ratio=ra / pa,
        axis_std=[float(v) for v in np.sqrt(np.mean(E**2, 0))],
        axis_predicted=[float(v) for v in np.sqrt(np.mean(V, 0))],
        outliers=int(np.sum(np.any(z > 6, axis=1))),
        mean_estimator_seconds=math.fsum(r[1] for r in recs) / len(recs),
        median_estimator_seconds=float(np.median([r[1] for r in recs])),
    )
    return out


def _load(store, cfg: dict) -> dict:
    """(experiment id, label) -> summary dict, from every row of the store in key order."""
    from ..campaign.config import expand

    exps = {e.id: e for e in expand(cfg)}
    acc: dict[tuple, list] = {}
    fails: dict[tuple, int] = {}
    for eid, trial, label, status, k, secs, extra in store.rows(
        "experiment_id, trial, method, status, k, seconds, extra"
    ):
        if eid not in exps or trial >= exps[eid].trials:
            continue
        key = (eid, label)
        acc.setdefault(key, [])
        if status == "ok":
            x = json.loads(extra)
            acc[key].append((k, secs, x["err"], x["pred_var"]))
        else:
            fails[key] = fails.get(key, 0) + 1
    out = {}
    for key, recs in acc.items():
        spec = cfg["methods"][key[1]]["options"]["spec"]
        out[key] = _stats(recs, len(recs) + fails.get(key, 0), fails.get(key, 0), spec)
    return out


def summarise(store, sc: Scenario | None = None) -> dict:
    """The validation's JSON-ready summary, computed from a campaign store (a ``Store`` or its
    directory) alone.  Everything except ``timing`` depends only on the stored numbers."""
    from ..campaign.config import expand
    from ..campaign.store import Store

    own = not isinstance(store, Store)
    st = Store(store, create=False) if own else store
    try:
        cfg = st.config()
        if cfg is None or cfg.get("study") != "validation":
            raise InvalidInputError(f"{st.path}: not a validation campaign")
        stats = _load(st, cfg)
        runs = st.runs()
    finally:
        if own:
            st.close()
    M = cfg["methods"]
    grids = {g["name"]: g for g in cfg["grid"]}
    exps = expand(cfg)

    def cell(grid, sp=None, sv=None):
        for e in exps:
            if (grid, sp, sv) in e.memberships:
                return e.id
        raise KeyError(grid)  # pragma: no cover

    main_e = cell("main")
    specs, inits = [], []
    for lab in grids["main"]["methods"]:
        o = M[lab]["options"]
        if o["spec"] not in specs:
            specs.append(o["spec"])
        if o["init"] not in inits:
            inits.append(o["init"])
    if sc is None:
        c, t = cfg["camera"], cfg["target"]
        g = grids["main"]
        sc = Scenario(
            position=tuple(g["position"]),
            attitude_deg=tuple(g["attitude_deg"]),
            n_points=g["points"][0],
            sigma_px=c["sigma_px"],
            target_size=t["size_m"][0],
            depth=t.get("depth_m", 0.0),
            focal_mm=c["focal_mm"],
            pixel_um=c["pixel_um"],
            width=c["width"],
            height=c["height"],
        )
    res: dict = {
        "scenario": asdict(sc),
        "methods": specs,
        "trials": cfg["trials"],
        "seed": cfg["seed"],
        "sweep_trials": next((g["trials"] for g in cfg["grid"] if g["name"] != "main"), None),
        "timing": {},
    }

    def by_spec(eid, labels):
        return {M[lab]["options"]["spec"]: stats[(eid, lab)] for lab in labels if (eid, lab) in stats}

    main = {}
    for init in inits:
        labs = [lab for lab in grids["main"]["methods"] if M[lab]["options"]["init"] == init]
        main[init] = by_spec(main_e, labs)
    # wall times: only here (the mean is sensitive to preemption on a shared machine; the median is not)
    res["timing"]["estimator_seconds"] = {m: s["mean_estimator_seconds"] for m, s in main.get("truth", {}).items()}
    res["timing"]["estimator_median_seconds"] = {
        init: {m: s["median_estimator_seconds"] for m, s in d.items()} for init, d in main.items()
    }
    res["timing"]["runs"] = [
        {
            "executor": r["executor"],
            "workers": r["workers"],
            "trials": r["done"],
            "status": r["status"],
            "seconds": None if r["finished"] is None else r["finished"] - r["started"],
        }
        for r in runs
    ]
    for d in main.values():
        for s in d.values():
            s.pop("mean_estimator_seconds", None)
            s.pop("median_estimator_seconds", None)
    res["main"] = main

    def pick(d, keys):
        return {m: {k: s[k] for k in keys} for m, s in d.items()}

    noise = {}
    if "noise" in grids:
        e = cell("noise")
        for lab in grids["noise"]["methods"]:
            o = M[lab]["options"]
            if (e, lab) in stats:
                s = stats[(e, lab)]
                noise.setdefault(_key(o["sigma_px"]), {})[o["spec"]] = {
                    k: s[k] for k in ("position_ratio", "attitude_ratio", "outliers", "failures")
                }
    res["noise_sweep"] = noise
    rng_sweep = {}
    if "range" in grids:
        for z in grids["range"]["sweep"]["tz"]:
            rng_sweep[_key(z)] = pick(
                by_spec(cell("range", "tz", z), grids["range"]["methods"]),
                ("position_ratio", "attitude_ratio", "rms_position_m", "predicted_position_m", "outliers", "failures"),
            )
    res["range_sweep"] = rng_sweep
    depth = {}
    for name, g in grids.items():
        if name.startswith("depth-"):
            depth[_key(g["target"].get("depth_m", 0.0))] = pick(
                by_spec(cell(name), g["methods"]),
                ("predicted_position_m", "predicted_attitude_rad", "position_ratio", "mean_k", "failures"),
            )
    res["depth_sweep"] = depth
    return res


def validate(
    sc: Scenario,
    methods=DEFAULT_METHODS,
    trials: int = 1000,
    seed: int = 0,
    sigmas=DEFAULT_SIGMAS,
    ranges=DEFAULT_RANGES,
    depths=DEFAULT_DEPTHS,
    sweep_trials: int = 300,
    *,
    out=None,
    resume: bool = False,
    workers: int | None = 1,
    scheduler=None,
    progress: str | None = "quiet",
    inits=("truth", "cold"),
    commit_seconds: float = 5.0,
) -> dict:
    """The whole validation as a campaign: the main experiment (tracking and cold starts), sweeps
    over the noise level, the range and the target's depth extent.  Runs into ``out`` (its
    ``results.sqlite``; a temporary folder when None) with :func:`hullnav.campaign.run` — ``resume``
    continues a stopped run, ``workers`` / ``scheduler`` choose where it runs — and returns the
    JSON-ready summary of :func:`summarise`."""
    from .. import campaign

    cfg = campaign_config(sc, methods, trials, seed, sigmas, ranges, depths, sweep_trials, inits)
    with tempfile.TemporaryDirectory(prefix="hullnav-validate-") as tmp:
        where = Path(tmp if out is None else out)
        info = campaign.run(
            cfg,
            where,
            resume=resume,
            workers=workers,
            scheduler=scheduler,
            progress=progress,
            commit_seconds=commit_seconds,
        )
        res = summarise(where, sc)
    res["timing"]["campaign"] = {
        k: info[k] for k in ("trials_run", "already", "trials_total", "wall_seconds", "workers", "executor")
    }
    return res
