"""Monte Carlo over the Basilisk approach on hullnav's campaign engine (resumable, local pool or Dask).

The campaign (:func:`campaign_config`) has one experiment: the scenario (a :class:`ScenarioConfig`,
carried in every method's ``options.scenario``, identical for all), one method label per selection
method (``options.spec``: ``"exchange:gdop"``, ``"hull@predicted"``, ...).  Trial ``t`` is run ``t``
of every method: :func:`approach_trial` flies one closed-loop Basilisk approach per method label.

Seeds (the project's convention): trial ``t`` of experiment ``e`` gets
``rng = default_rng([t, e, root_seed])``; the trial draws one 63-bit ``run_seed = rng.integers(2**63)``
and every method of the trial flies with it, so the methods of a run share the chaser's initial
velocity (``default_rng([t, 0x5630, run_seed])``) and every frame's pixel noise and mismatches
(``default_rng([t, frame, run_seed])``), though not the trajectory (each loop is closed on its own
estimate).  The feature model is fixed by ``scenario.seed``.  Nothing depends on the worker, the
chunking or a resume; only the timings (and a method whose choice depends on the frame budget,
``optimal`` with ``frame_budget_s`` as its time limit) depend on the machine.

Per row (one method, one run): ``status``, ``k`` (rounded mean points used), ``n_visible`` (mean
features seen), ``seconds`` (the run's total estimator time), and ``extra`` = ``{"run": the run's
figures (:func:`run_figures`), "frames": the per-frame records (6 significant digits)}``.
:func:`load` rebuilds :func:`hullnav.basilisk.run_approach`'s result from a store, so the same
summary, table and figures come out of either path (``hullnav.report.basilisk``).
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict

import numpy as np

TRIAL = "hullnav.basilisk.montecarlo:approach_trial"
#: per-frame records kept in the store (everything :func:`hullnav.basilisk.scenario.summarize` and the
#: figures read)
FRAME_KEYS = (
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
    "valid",
    "in_budget",
    "outliers_selected",
)


def _labels(methods) -> dict[str, str]:
    """spec ('exchange:gdop', 'hull@predicted') -> a campaign label ('exchange_gdop', 'hull_predicted')."""
    out: dict[str, str] = {}
    for spec in methods:
        base = "".join(c if c.isalnum() or c == "-" else "_" for c in spec) or "m"
        lab, i = base, 2
        while lab in out.values():
            lab, i = f"{base}_{i}", i + 1
        out[spec] = lab
    return out


def _scenario_dict(scen) -> dict:
    return {k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(scen).items()}


def scenario_of(d: dict):
    """The :class:`ScenarioConfig` of a campaign's ``options.scenario`` (lists back to tuples)."""
    from .scenario import ScenarioConfig

    kw = {k: (tuple(v) if isinstance(v, list) else v) for k, v in d.items()}
    return ScenarioConfig(**kw)


def campaign_config(scen=None, methods=None, runs: int = 10, seed: int = 0, name: str = "basilisk-approach") -> dict:
    """The Monte Carlo as a normalised campaign configuration: ``runs`` trials of one experiment,
    one label per method spec.  ``seed`` is the campaign's root seed (the runs' noise);
    ``scen.seed`` fixes the feature model."""
    from ..campaign.config import normalise
    from ..core.spec import parse_spec
    from .scenario import DEFAULT_METHODS, ScenarioConfig

    scen = ScenarioConfig() if scen is None else scen
    methods = list(DEFAULT_METHODS if methods is None else methods)
    lab = _labels(methods)
    sd = _scenario_dict(scen)
    mdefs = {}
    for spec in methods:
        name_, crit, _ = parse_spec(spec, points=True)
        mdefs[lab[spec]] = {"method": name_, "criterion": crit, "options": {"spec": spec, "scenario": sd}}
    feats = scen.features()
    raw = {
        "name": name,
        "seed": int(seed),
        "trials": int(runs),
        "trial": TRIAL,
        "camera": {
            "focal_mm": float(scen.focal_px) * 0.01,
            "pixel_um": 10.0,
            "width": int(scen.width),
            "height": int(scen.height),
            "sigma_px": float(scen.sigma_px),
        },
        "methods": mdefs,
        "grid": [
            {
                "name": "approach",
                "points": [int(len(feats.points))],
                "methods": [lab[m] for m in methods],
                "position": [0.0, 0.0, float(scen.start_m)],
                "attitude_deg": [0.0, 0.0, 0.0],
            }
        ],
    }
    return normalise(raw)


def check_config(cfg: dict) -> None:
    """The trial's configuration check (before the first trial): every label has ``options`` =
    ``{"spec", "scenario"}``, the specs are methods the pose sensor runs, the scenarios are one and
    the same valid :class:`ScenarioConfig`."""
    from ..campaign.errors import ConfigError
    from ..core.errors import InvalidInputError
    from ..core.select import check_options
    from ..core.spec import parse_spec

    first = None
    for label, m in cfg["methods"].items():
        key = f"methods.{label}.options"
        o = m["options"]
        extra = sorted(set(o) - {"spec", "scenario"})
        if extra or "spec" not in o or "scenario" not in o:
            raise ConfigError(
                f"{key}: the Basilisk approach trial needs exactly 'spec' and 'scenario'"
                + (f" (unknown: {', '.join(extra)})" if extra else "")
            )
        if not isinstance(o["spec"], str):
            raise ConfigError(f"{key}.spec: expected a method string such as 'exchange:gdop', got {o['spec']!r}")
        try:
            name, crit, _ = parse_spec(o["spec"], points=True)
            check_options(name, None, crit, who=f"{key}.spec")
        except InvalidInputError as exc:
            raise ConfigError(f"{key}.spec: {exc}") from None
        if first is None:
            first = o["scenario"]
            if not isinstance(first, dict):
                raise ConfigError(f"{key}.scenario: expected a table, got {type(first).__name__}")
            try:
                scen = scenario_of(first)
                scen.features()
            except TypeError as exc:
                raise ConfigError(f"{key}.scenario: {exc}") from None
            except InvalidInputError as exc:
                raise ConfigError(f"{key}.scenario: {exc}") from None
            if not (scen.frame_hz > 0 and scen.approach_s > 0 and scen.hold_s >= 0 and scen.start_m > scen.end_m > 0):
                raise ConfigError(
                    f"{key}.scenario: need frame_hz > 0, approach_s > 0, hold_s >= 0, start_m > end_m > 0"
                )
        elif o["scenario"] != first:
            raise ConfigError(f"{key}.scenario: differs from the first method's (one scenario per campaign)")


def _mean(a) -> float:
    a = np.asarray(a, float)
    a = a[np.isfinite(a)]
    return float(np.mean(a)) if a.size else float("nan")


def run_figures(rec: dict, scen) -> dict:
    """One run's figures: final-range (the hold) RMS errors of the single-frame pose and the filter,
    the run's mean NEES (position, attitude: 3 dof; NIS, measurement NEES: 6 dof) over the frames
    where it is defined, the share of valid frames within the frame budget, the estimator time."""
    t = np.asarray(rec["t"], float)
    fin = t >= scen.approach_s - 1e-9
    valid = np.asarray(rec["valid"], bool)
    inb = np.asarray(rec["in_budget"], bool)

    def rms(key, deg=False):
        a = np.asarray(rec[key], float)[fin]
        a = a[np.isfinite(a)]
        v = float(np.sqrt(np.mean(a**2))) if a.size else float("nan")
        return math.degrees(v) if deg else v

    return {
        "frames": int(len(t)),
        "valid_share": float(np.mean(valid)) if len(t) else float("nan"),
        "final_range_m": _mean(np.asarray(rec["range_m"], float)[fin]),
        "final_meas_rms_pos_m": rms("meas_pos_err"),
        "final_meas_rms_att_deg": rms("meas_att_err", True),
        "final_filt_rms_pos_m": rms("filt_pos_err"),
        "final_filt_rms_att_deg": rms("filt_att_err", True),
        "mean_pos_nees": _mean(rec["filt_pos_nees"]),
        "mean_att_nees": _mean(rec["filt_att_nees"]),
        "mean_nis": _mean(rec["nis"]),
        "mean_meas_nees": _mean(rec["meas_nees"]),
        "final_pos_nees": float(rec["filt_pos_nees"][-1]),
        "final_att_nees": float(rec["filt_att_nees"][-1]),
        "in_budget_share": float(np.sum(inb & valid) / max(int(np.sum(valid)), 1)),
        "estimate_s_total": float(np.nansum(np.asarray(rec["estimate_s"], float))),
        "select_estimate_s_total": float(np.nansum(np.asarray(rec["select_estimate_s"], float))),
        "mean_k": _mean(rec["k"]),
        "wall_s": float(rec["wall_s"]),
    }


def _compact(v):
    a = np.asarray(v)
    if a.dtype == bool:
        return [bool(x) for x in a]
    if a.dtype.kind in "iu":
        return [int(x) for x in a]
    return [None if not math.isfinite(x) else float(f"{x:.6g}") for x in a.astype(float)]


def approach_trial(cfg: dict, exp: dict, trial: int, rng: np.random.Generator) -> list[dict]:
    """One Monte Carlo run: one closed-loop Basilisk approach per method label (see the module
    docstring for the seeds and the row)."""
    from ..core.errors import HullnavError
    from .scenario import _sim_one

    run_seed = int(rng.integers(0, 2**63 - 1))
    out = []
    for label in exp["methods"]:
        o = cfg["methods"][label]["options"]
        scen = scenario_of(o["scenario"])
        row = {"method": label}
        try:
            rec = _sim_one(scen, o["spec"], trial, noise_seed=run_seed)
        except HullnavError as exc:
            row.update(status="error", error=f"{type(exc).__name__}: {exc}")
            out.append(row)
            continue
        fig = run_figures(rec, scen)
        fig["run_seed"] = run_seed
        row.update(
            status="ok",
            k=None if not math.isfinite(fig["mean_k"]) else int(round(fig["mean_k"])),
            n_visible=int(round(_mean(rec["n_seen"]))) if math.isfinite(_mean(rec["n_seen"])) else None,
            seconds=fig["estimate_s_total"],
            extra={"run": fig, "frames": {k: _compact(rec[k]) for k in FRAME_KEYS}},
        )
        out.append(row)
    return out


def _register() -> None:
    # campaign files may only name registered trial functions (hullnav.campaign.registry)
    from ..campaign.registry import register_trial

    assert register_trial(approach_trial, check=check_config) == TRIAL


_register()


# --------------------------------------------------------------------------------------------
# from the store


def _frames(d: dict, wall: float) -> dict:
    """A stored run's per-frame records as :func:`hullnav.basilisk.scenario.run_approach` gives them
    (lists; NaN where the store has null)."""
    out = {}
    for k, v in d.items():
        out[k] = (
            list(v)
            if k in ("valid", "in_budget", "outliers_selected")
            else [float("nan") if x is None else float(x) for x in v]
        )
    out["wall_s"] = wall
    return out


def load(store) -> dict:
    """:func:`hullnav.basilisk.run_approach`'s result, rebuilt from a Monte Carlo store (a ``Store``
    or its directory): the runs present for *every* method (trial order), their per-frame records,
    :func:`hullnav.basilisk.scenario.summarize` of them plus :func:`monte_carlo` of the per-run
    figures, and the failed rows.  Only complete runs count, so a partial store gives a smaller N."""
    from ..campaign.store import Store
    from ..core.errors import InvalidInputError
    from .scenario import summarize

    own = not isinstance(store, Store)
    st = Store(store, create=False) if own else store
    try:
        cfg = st.config()
        if cfg is None or cfg.get("trial") != TRIAL:
            raise InvalidInputError(f"{st.path}: not a Basilisk approach campaign (trial {TRIAL})")
        rows = st.rows("trial, method, status, error, extra")
        runs_info = st.runs()
    finally:
        if own:
            st.close()
    labels = cfg["grid"][0]["methods"]
    spec = {lab: cfg["methods"][lab]["options"]["spec"] for lab in labels}
    scen = scenario_of(cfg["methods"][labels[0]]["options"]["scenario"])
    by: dict[int, dict] = {}
    errors: dict[str, int] = {}
    for trial, label, status, error, extra in rows:
        if label not in spec:
            continue
        if status == "ok":
            by.setdefault(trial, {})[label] = json.loads(extra)
        else:
            errors[f"{spec[label]}: {error}"] = errors.get(f"{spec[label]}: {error}", 0) + 1
    trials = sorted(t for t, d in by.items() if len(d) == len(labels))
    per = {spec[lab]: [_frames(by[t][lab]["frames"], by[t][lab]["run"]["wall_s"]) for t in trials] for lab in labels}
    figs = {spec[lab]: [by[t][lab]["run"] for t in trials] for lab in labels}
    res = {
        "config": asdict(scen),
        "methods": [spec[lab] for lab in labels],
        "runs": len(trials),
        "trials": trials,
        "campaign": {"seed": cfg["seed"], "trials": cfg["trials"], "name": cfg["name"]},
        "per_method": per,
        "run_figures": figs,
        "failed": errors,
        "seconds_total": sum((r["finished"] or r["started"]) - r["started"] for r in runs_info),
    }
    if trials:
        res["summary"] = summarize(per, scen)
        res["monte_carlo"] = monte_carlo(figs)
    else:
        res["summary"], res["monte_carlo"] = {}, {}
    return res


def monte_carlo(figs: dict) -> dict:
    """Per method, over the N runs: the average of the runs' mean NEES against the two-sided 95 %
    bounds chi2(N d)/N (d = 3 for position and attitude, 6 for NIS and the measurement NEES; valid,
    and conservative, for a run's time average, whose variance is at most that of one frame's NEES),
    the same for the last frame's NEES (exact: one epoch), and the per-method table: final-range RMS
    errors over the runs, share of frames in budget, estimator time against ``all`` (same runs)."""
    from .filter import nees_bounds

    out = {}
    base = figs.get("all")
    for m, rs in figs.items():
        N = len(rs)
        b3, b6 = nees_bounds(3, N), nees_bounds(6, N)
        s = {"runs": N}
        for key, bnd in (
            ("mean_pos_nees", b3),
            ("mean_att_nees", b3),
            ("mean_nis", b6),
            ("mean_meas_nees", b6),
            ("final_pos_nees", b3),
            ("final_att_nees", b3),
        ):
            v = _mean([r[key] for r in rs])
            s[key] = {"mean": v, "bounds": [float(bnd[0]), float(bnd[1])], "within": bool(bnd[0] <= v <= bnd[1])}
        for key in ("final_meas_rms_pos_m", "final_filt_rms_pos_m"):
            s[key] = float(np.sqrt(_mean([r[key] ** 2 for r in rs])))
        for key in ("final_meas_rms_att_deg", "final_filt_rms_att_deg"):
            s[key] = float(np.sqrt(_mean([r[key] ** 2 for r in rs])))
        s["in_budget_share"] = _mean([r["in_budget_share"] for r in rs])
        s["estimate_s_total"] = float(sum(r["estimate_s_total"] for r in rs))
        s["mean_k"] = _mean([r["mean_k"] for r in rs])
        s["valid_share"] = _mean([r["valid_share"] for r in rs])
        s["final_range_m"] = _mean([r["final_range_m"] for r in rs])
        if base:
            s["estimate_time_vs_all"] = s["estimate_s_total"] / sum(r["estimate_s_total"] for r in base)
            s["estimate_time_saved_vs_all"] = 1.0 - s["estimate_time_vs_all"]
        out[m] = s
    return out


def run_campaign(
    out,
    scen=None,
    methods=None,
    runs: int = 10,
    seed: int = 0,
    *,
    resume: bool = False,
    workers: int | None = 1,
    scheduler=None,
    progress: str | None = None,
    commit_seconds: float = 5.0,
) -> dict:
    """Run (or resume) the Monte Carlo into ``out/results.sqlite``; returns :func:`load` of it."""
    from ..campaign import run

    cfg = campaign_config(scen, methods, runs, seed)
    run(cfg, out, resume=resume, workers=workers, scheduler=scheduler, progress=progress, commit_seconds=commit_seconds)
    return load(out)
