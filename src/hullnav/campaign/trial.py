"""What a worker runs: a chunk of trials of one experiment.

A *trial function* ``fn(cfg, exp, trial, rng) -> list[dict]`` returns one dict per method (keys
from :data:`schema.COLUMNS` plus ``method``); ``rng`` is ``default_rng([trial, exp["id"], cfg["seed"]])``.
The built-in one, :func:`selection_trial`, draws the target points and the pose and calls
:func:`hullnav.select` for every method of the experiment.  Everything here is a pure function of
(config, experiment, trial) — nothing depends on which process runs it or in what order.
"""

from __future__ import annotations

import importlib
import json
import math
import traceback
import zlib

import numpy as np

from .schema import COLUMNS

_FN_CACHE: dict[str, object] = {}
_CAMERA_CACHE: dict[tuple, object] = {}


def trial_rng(trial: int, experiment_id: int, root_seed: int) -> np.random.Generator:
    """The generator of one trial (NumPy's documented pattern for independent streams)."""
    return np.random.default_rng([int(trial), int(experiment_id), int(root_seed)])


def import_by_name(path: str):
    """``"module:qualname"`` -> the object (only for names :mod:`.registry` accepted)."""
    mod, _, name = path.partition(":")
    obj = importlib.import_module(mod)
    for part in name.split("."):
        obj = getattr(obj, part)
    return obj


def resolve(path: str):
    """The trial function of a configuration's ``trial`` (a name the parent process accepted:
    see :mod:`.registry`)."""
    fn = _FN_CACHE.get(path)
    if fn is None:
        fn = _FN_CACHE[path] = import_by_name(path)
    return fn


def _row(exp_id: int, trial: int, d: dict) -> tuple:
    extra = d.get("extra")
    ind = d.get("indices")
    vals = []
    for c in COLUMNS:
        v = d.get(c)
        if c == "extra":
            v = json.dumps(extra, sort_keys=True, default=str) if extra else None
        elif c == "indices":
            v = None if ind is None else json.dumps([int(i) for i in ind])
        elif isinstance(v, (np.floating, np.integer)):
            v = v.item()
        if isinstance(v, float) and not math.isfinite(v):
            v = None if math.isnan(v) else v
        vals.append(v)
    return (int(exp_id), int(trial), str(d["method"]), *vals)


def run_chunk(cfg: dict, exp: dict, trials: list[int]) -> list[tuple]:
    """Run trials of one experiment; return their store rows (every method of every trial).

    A trial function that raises is recorded as an error row for each of the experiment's
    methods (with the exception text), so no trial is ever lost.
    """
    fn = resolve(cfg["trial"])
    rows: list[tuple] = []
    for t in trials:
        rng = trial_rng(t, exp["id"], cfg["seed"])
        try:
            out = fn(cfg, exp, t, rng)
        except Exception as exc:  # noqa: BLE001 - recorded, not lost
            msg = f"{type(exc).__name__}: {exc}"
            out = [{"method": m, "status": "error", "error": msg} for m in exp["methods"]]
        for d in out:
            rows.append(_row(exp["id"], t, d))
    return rows


# --------------------------------------------------------------------------------------------
# the built-in trial: random planar points, hullnav.select per method


def camera_of(cfg: dict):
    from ..core.model import Camera

    c = cfg["camera"]
    key = (c["focal_mm"], c["pixel_um"], c["width"], c["height"])
    cam = _CAMERA_CACHE.get(key)
    if cam is None:
        cam = _CAMERA_CACHE[key] = Camera.from_sensor(*key)
    return cam


def draw_points(target: dict, n: int, rng: np.random.Generator) -> np.ndarray:
    """n points uniform on the target rectangle of size size_m centred on center_m, on the plane
    z = 0 — or, with ``depth_m`` > 0, uniform in z over [-depth_m/2, depth_m/2] (drawn after x, y,
    so a planar target draws exactly what it always did)."""
    w, h = target["size_m"]
    cx, cy = target["center_m"]
    u = rng.random((n, 2))
    pts = np.zeros((n, 3))
    pts[:, 0] = cx + (u[:, 0] - 0.5) * w
    pts[:, 1] = cy + (u[:, 1] - 0.5) * h
    depth = float(target.get("depth_m", 0.0))
    if depth > 0:
        pts[:, 2] = (rng.random(n) - 0.5) * depth
    return pts


def draw_pose(exp: dict, rng: np.random.Generator) -> list[float]:
    """The trial's (tx, ty, tz, phi, theta, psi) [m, deg]; a [lo, hi] component is drawn uniformly
    (after the points, in that order)."""
    out = []
    for c in list(exp["position"]) + list(exp["attitude_deg"]):
        if isinstance(c, (list, tuple)):
            out.append(float(rng.uniform(c[0], c[1])))
        else:
            out.append(float(c))
    return out


def method_seed(trial: int, exp_id: int, root_seed: int, label: str) -> int:
    """A per-(trial, method) seed for randomised methods, independent of the other methods."""
    ss = np.random.SeedSequence([int(trial), int(exp_id), int(root_seed), zlib.crc32(label.encode())])
    return int(ss.generate_state(1)[0])


#: Selection arguments the built-in trial sets itself (so a method's ``options`` may not).
_TRIAL_SETS = {
    "seed": "it is derived per trial and method from the campaign's seed",
    "time_limit": "set methods.<label>.time_limit instead",
    "sigma_px": "set camera.sigma_px instead",
}


def check_selection_config(cfg: dict) -> None:
    """The built-in trial's configuration check (run before the first trial): every method, k,
    criterion and option goes through the same argument check as :func:`hullnav.select` itself, so
    an unknown method, a misspelled option or a bad option value is refused up front."""
    from ..core.errors import InvalidInputError
    from ..core.select import check_options
    from .errors import ConfigError

    for label, m in cfg["methods"].items():
        key = f"methods.{label}"
        for opt in m["options"]:
            if opt in _TRIAL_SETS:
                raise ConfigError(f"{key}.options.{opt}: not an option of a campaign method ({_TRIAL_SETS[opt]})")
        try:
            check_options(
                m["method"],
                m["k"],
                m["criterion"],
                sigma_px=cfg["camera"]["sigma_px"],
                time_limit=m["time_limit"],
                who=f"{key}.options",
                **m["options"],
            )
        except ConfigError:
            raise
        except InvalidInputError as exc:
            raise ConfigError(f"{key}: {exc}") from None
    _check_sizes(cfg)


#: max-area's dynamic programme: (k + 1) x points workspace entries at most (the engine's limit, 512 MiB).
MAX_AREA_ENTRIES = 1 << 25
BRUTE_MAX_SUBSETS = 2e9  # brute force without a time limit: the engine's default max_subsets


def _check_sizes(cfg: dict) -> None:
    """The size limits the engine applies in every trial, checked here for each grid's point counts
    with every point visible (so `campaign check` refuses what `campaign run` would refuse trial by
    trial): max-area's workspace, brute force's subset count without a time limit."""
    from math import comb, lgamma, log

    from .errors import ConfigError

    for g in cfg["grid"]:
        for label in g["methods"]:
            m = cfg["methods"][label]
            for n in g["points"]:
                k = m["k"]
                where = f"grid {g['name']!r}, points = {n}, methods.{label}"
                if m["method"] == "max-area":
                    kk = n if k is None or k > n else k
                    if (kk + 1) * n > MAX_AREA_ENTRIES:
                        raise ConfigError(
                            f"{where}: max-area with {n} points and k = {'the hull size' if k is None else k} needs "
                            f"up to (k + 1) x {n} workspace entries, more than the limit of {MAX_AREA_ENTRIES}; "
                            "set a smaller k or use exchange"
                        )
                if m["method"] == "brute-force" and m["time_limit"] is None and k is not None and k <= n:
                    cap = float(m["options"].get("max_subsets", BRUTE_MAX_SUBSETS))
                    log_c = lgamma(n + 1) - lgamma(k + 1) - lgamma(n - k + 1)  # exact below, cheap for any n
                    if cap < float("inf") and (log_c > log(cap) + 1 or (log_c > log(cap) - 1 and comb(n, k) > cap)):
                        raise ConfigError(
                            f"{where}: brute force over C({n}, {k}) subsets, more than max_subsets = {cap:g}; set "
                            "time_limit, a larger max_subsets, or use optimal"
                        )


def selection_trial(cfg: dict, exp: dict, trial: int, rng: np.random.Generator) -> list[dict]:
    from ..core.errors import HullnavError
    from ..core.model import Pose
    from ..core.select import select

    cam = camera_of(cfg)
    pts = draw_points(exp["target"], exp["n"], rng)
    pose6 = draw_pose(exp, rng)
    pose = Pose.from_euler(pose6[:3], pose6[3:], degrees=True)
    posed = dict(zip(("tx", "ty", "tz", "phi", "theta", "psi"), pose6))
    sigma = cfg["camera"]["sigma_px"]
    chosen: dict[str, np.ndarray | None] = {}
    out = []
    for label in exp["methods"]:
        m = cfg["methods"][label]
        row = {"method": label, **posed}
        src = m["from"]
        if src is not None and chosen.get(src) is None:
            row.update(status="error", error=f"skipped: method {src!r} (its 'from') failed in this trial")
            chosen[label] = None
            out.append(row)
            continue
        cand = np.arange(exp["n"], dtype=np.int64) if src is None else chosen[src]
        try:
            s = select(
                cam,
                pose,
                pts[cand],
                method=m["method"],
                k=m["k"],
                criterion=m["criterion"],
                sigma_px=sigma,
                time_limit=m["time_limit"],
                seed=method_seed(trial, exp["id"], cfg["seed"], label),
                **m["options"],
            )
        except HullnavError as exc:
            row.update(status="error", error=f"{type(exc).__name__}: {exc}")
            chosen[label] = None
        except Exception as exc:  # noqa: BLE001 - a bug in a method: recorded with its traceback tail
            tb = traceback.format_exc(limit=3).strip().splitlines()[-1]
            row.update(status="error", error=f"{type(exc).__name__}: {exc} [{tb}]")
            chosen[label] = None
        else:
            idx = cand[s.indices]
            chosen[label] = idx
            row.update(
                status="ok",
                k=s.k,
                n_visible=s.n_visible,
                pdop=s.pdop,
                adop=s.adop,
                gdop=s.gdop,
                value=s.value,
                seconds=s.seconds,
                lower_bound=s.lower_bound,
                gap=s.gap,
                nodes=s.nodes,
                search_status=s.status,
                indices=idx,
                extra=s.extra or None,
            )
        out.append(row)
    return out
