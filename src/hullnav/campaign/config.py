"""Campaign configuration: parse and validate (TOML or a dict), normalise, expand into experiments.

A campaign is a set of *experiments* × ``trials``.  An experiment is one cell of a grid: a
scenario (camera pose, possibly with ranges drawn per trial) and a number of target points ``n``;
the methods run in it are the union of the methods of every grid that contains the cell.  All
methods of one trial see the same random points, so paired ratios (hull vs optimal) are exact.

Identifiers (documented in docs/campaigns.md):

* an experiment's *key* is the canonical JSON of
  ``{"attitude_deg": ..., "n": ..., "position": ..., "target": {"center_m": ..., "size_m": ...}}``
  (the pose specification as written, each component a number or a ``[lo, hi]`` range);
* its *id* is the first 63 bits of the SHA-256 of the key.  The id depends only on the experiment's
  parameters, never on its position in the config, so reordering grids or adding point counts does
  not change any existing experiment's numbers;
* trial ``t`` of experiment ``e`` draws everything from
  ``numpy.random.default_rng([t, e, root_seed])`` (NumPy's documented pattern, never ``seed + i``).
"""

from __future__ import annotations

import hashlib
import json
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..core.sensor import PAPER_SENSOR
from .errors import ConfigError

SCHEMA_VERSION = 1
POSE_PARAMS = ("tx", "ty", "tz", "phi", "theta", "psi")
CRITERIA = ("pdop", "adop", "gdop", "logdet")
DEFAULT_TRIAL = "hullnav.campaign.trial:selection_trial"
PAPER_CAMERA = PAPER_SENSOR  # camera.preset = "paper"
#: What a configuration's ``study`` may be ("paper-2019" is made by ``hullnav reproduce`` only and
#: "validation" by ``hullnav validate``: their reports need their own grids, so a campaign file may
#: not claim them).
STUDIES = ("generic", "paper-2019", "validation", "speedplus")
FILE_STUDIES = ("generic",)

# Limits, checked before anything is planned or allocated (docs/campaigns.md, "Limits").
MAX_TRIALS = 10_000_000  # trials of one campaign, all experiments together
MAX_EXPERIMENTS = 100_000  # grid cells (point counts x scenarios) of one campaign
MAX_POINTS = 100_000  # target points of one experiment
MAX_CONFIG_BYTES = 1 << 20  # a campaign file (1 MiB)
MAX_TIME_LIMIT = 1e6  # seconds: a method's time_limit (about 11.6 days; the CLI's --time-limit has the same bound)


# --------------------------------------------------------------------------------------------
# small validators (every message names the key)


def _n(v: int) -> str:
    return f"{v:,}".replace(",", " ") if abs(v) < 10**30 else f"about 2^{abs(v).bit_length()}"


def _type_name(v) -> str:
    return type(v).__name__


def _num(v, key: str, *, positive: bool = False, nonneg: bool = False) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ConfigError(f"{key}: expected a number, got {v!r}")
    v = float(v)
    if not math.isfinite(v):
        raise ConfigError(f"{key}: must be finite, got {v}")
    if positive and v <= 0:
        raise ConfigError(f"{key}: must be > 0, got {v:g}")
    if nonneg and v < 0:
        raise ConfigError(f"{key}: must be >= 0, got {v:g}")
    return v


def _int(v, key: str, *, minimum: int | None = None, maximum: int | None = None) -> int:
    if isinstance(v, bool) or not isinstance(v, int):
        raise ConfigError(f"{key}: expected an integer, got {v!r}")
    if minimum is not None and v < minimum:
        raise ConfigError(f"{key}: must be >= {minimum}, got {v}")
    if maximum is not None and v > maximum:
        raise ConfigError(f"{key}: must be <= {_n(maximum)} (the limit), got {_n(v)}")
    return int(v)


def _str(v, key: str) -> str:
    if not isinstance(v, str) or not v:
        raise ConfigError(f"{key}: expected a non-empty string, got {v!r}")
    if any(ord(c) < 32 or ord(c) == 127 for c in v):  # NUL, escape sequences, newlines: never in a name
        raise ConfigError(f"{key}: control characters are not allowed, got {v[:80]!r}")
    return v


def _table(v, key: str) -> dict:
    if not isinstance(v, dict):
        raise ConfigError(f"{key}: expected a table, got {_type_name(v)}")
    return v


def _unknown(d: dict, allowed, key: str) -> None:
    extra = sorted(set(d) - set(allowed))
    if extra:
        where = f"{key}." if key else ""
        raise ConfigError(f"{where}{extra[0]}: unknown key (allowed: {', '.join(sorted(allowed))})")


def _component(v, key: str):
    """A pose component: a number, or [lo, hi] drawn uniformly per trial."""
    if isinstance(v, list):
        if len(v) != 2:
            raise ConfigError(f"{key}: a range must be [lo, hi], got {v!r}")
        lo, hi = _num(v[0], f"{key}[0]"), _num(v[1], f"{key}[1]")
        if not lo < hi:
            raise ConfigError(f"{key}: range needs lo < hi, got [{lo:g}, {hi:g}]")
        return [lo, hi]
    return _num(v, key)


def _vec3(v, key: str, *, ranges: bool = False) -> list:
    if not isinstance(v, list) or len(v) != 3:
        raise ConfigError(f"{key}: expected 3 values, got {v!r}")
    return [(_component(x, f"{key}[{i}]") if ranges else _num(x, f"{key}[{i}]")) for i, x in enumerate(v)]


# --------------------------------------------------------------------------------------------
# normalisation


def _norm_camera(d) -> dict:
    if d is None:
        d = {}
    d = _table(d, "camera")
    _unknown(d, ("preset", "focal_mm", "pixel_um", "width", "height", "sigma_px"), "camera")
    preset = d.get("preset", "paper")
    if preset != "paper":
        raise ConfigError(f'camera.preset: only "paper" is known, got {preset!r}')
    out = dict(PAPER_CAMERA)
    for k in ("focal_mm", "pixel_um"):
        if k in d:
            out[k] = _num(d[k], f"camera.{k}", positive=True)
    for k in ("width", "height"):
        if k in d:
            out[k] = _int(d[k], f"camera.{k}", minimum=1)
    out["focal_mm"], out["pixel_um"] = float(out["focal_mm"]), float(out["pixel_um"])
    out["sigma_px"] = _num(d.get("sigma_px", 1.0), "camera.sigma_px", positive=True)
    return out


#: The ``scene`` table of the speedplus study (rendered frames): key -> (kind, minimum, maximum).
SCENE_KEYS = {
    "target": ("name", None, None),
    "camera": ("name", None, None),
    "k": ("int", 4, MAX_POINTS),
    "earth_share": ("num", 0.0, 1.0),
    "max_phase_deg": ("num", 0.0, 180.0),
    "fov_fraction": ("num", 0.01, 1.0),
    "prior_position": ("num", 0.0, 1.0),
    "prior_attitude_deg": ("num", 0.0, 90.0),
    "noise_sigma": ("num", 0.0, 100.0),
    "blur_sigma": ("num", 0.0, 20.0),
    "generic": ("bool", None, None),
    "threshold_px": ("num", 0.01, 1000.0),
    "time_limit": ("num", 0.001, 3600.0),
}


def _norm_scene(d) -> dict:
    d = _table(d, "scene")
    _unknown(d, tuple(SCENE_KEYS), "scene")
    missing = [k for k in SCENE_KEYS if k not in d]
    if missing:
        raise ConfigError(f"scene: missing {', '.join(missing)}")
    out: dict[str, Any] = {}
    for k, (kind, lo, hi) in SCENE_KEYS.items():
        v, key = d[k], f"scene.{k}"
        if kind == "name":
            out[k] = _str(v, key)
            continue
        if kind == "bool":
            if not isinstance(v, bool):
                raise ConfigError(f"{key}: expected true or false, got {v!r}")
            out[k] = v
            continue
        v = _int(v, key, minimum=lo, maximum=hi) if kind == "int" else _num(v, key)
        if kind == "num" and not lo <= v <= hi:
            raise ConfigError(f"{key}: must be in [{lo:g}, {hi:g}], got {v:g}")
        out[k] = v
    return out


def _norm_target(d) -> dict:
    if d is None:
        d = {}
    d = _table(d, "target")
    _unknown(d, ("size_m", "center_m", "depth_m"), "target")
    size = d.get("size_m", [1.0, 1.0])
    center = d.get("center_m", [0.0, 0.0])
    if not isinstance(size, list) or len(size) != 2:
        raise ConfigError(f"target.size_m: expected [width, height] in metres, got {size!r}")
    if not isinstance(center, list) or len(center) != 2:
        raise ConfigError(f"target.center_m: expected [x, y] in metres, got {center!r}")
    out = {
        "size_m": [_num(s, f"target.size_m[{i}]", positive=True) for i, s in enumerate(size)],
        "center_m": [_num(c, f"target.center_m[{i}]") for i, c in enumerate(center)],
    }
    # depth extent along the target's z axis (points uniform in [-d/2, d/2]); only recorded when > 0,
    # so planar targets keep their keys (and experiment ids) unchanged
    depth = _num(d.get("depth_m", 0.0), "target.depth_m", nonneg=True)
    if depth > 0:
        out["depth_m"] = depth
    return out


def _norm_method(label: str, d) -> dict:
    key = f"methods.{label}"
    d = _table(d, key)
    _unknown(d, ("method", "k", "criterion", "from", "options", "time_limit"), key)
    m = {"method": _str(d.get("method", label), f"{key}.method")}
    k = d.get("k", "hull")
    if k == "hull" or k is None:
        m["k"] = None
    else:
        m["k"] = _int(k, f"{key}.k", minimum=1, maximum=MAX_POINTS)
    crit = d.get("criterion", "pdop")
    if crit not in CRITERIA:
        raise ConfigError(f"{key}.criterion: must be one of {', '.join(CRITERIA)}, got {crit!r}")
    m["criterion"] = crit
    src = d.get("from")
    if src is not None:
        src = _str(src, f"{key}.from")
        if src == label:
            raise ConfigError(f"{key}.from: a method cannot choose from its own output")
    m["from"] = src
    opts = d.get("options", {})
    m["options"] = dict(sorted(_table(opts, f"{key}.options").items()))
    if "time_limit" in d:
        m["time_limit"] = _num(d["time_limit"], f"{key}.time_limit", positive=True)
        if m["time_limit"] > MAX_TIME_LIMIT:
            raise ConfigError(f"{key}.time_limit: must be <= {MAX_TIME_LIMIT:g} s (the limit), got {m['time_limit']:g}")
    else:
        m["time_limit"] = None
    return m


def _norm_grid(i: int, d, methods: dict, target: dict) -> dict:
    key = f"grid[{i}]"
    d = _table(d, key)
    _unknown(d, ("name", "points", "methods", "position", "attitude_deg", "sweep", "target", "trials"), key)
    name = _str(d.get("name", f"grid{i}"), f"{key}.name")
    if len(name) > 100 or "/" in name or "\\" in name or name in (".", ".."):  # the report's file grid-<name>.png
        raise ConfigError(
            f"{key}.name: a grid name names a file: at most 100 characters, no '/' or '\\', got {name[:80]!r}"
        )
    key = f"grid[{i}] ({name})"
    if "points" not in d:
        raise ConfigError(f"{key}.points: missing (a list of point counts)")
    pts = d["points"]
    if not isinstance(pts, list) or not pts:
        raise ConfigError(f"{key}.points: expected a non-empty list of integers, got {pts!r}")
    pts = [_int(p, f"{key}.points[{j}]", minimum=4, maximum=MAX_POINTS) for j, p in enumerate(pts)]
    if len(set(pts)) != len(pts):
        raise ConfigError(f"{key}.points: duplicate point count")
    if "methods" not in d:
        raise ConfigError(f"{key}.methods: missing (a list of labels from [methods])")
    ml = d["methods"]
    if not isinstance(ml, list) or not ml:
        raise ConfigError(f"{key}.methods: expected a non-empty list of method labels, got {ml!r}")
    for j, lab in enumerate(ml):
        if not isinstance(lab, str) or lab not in methods:
            raise ConfigError(
                f"{key}.methods[{j}]: {lab!r} is not defined under [methods] (defined: {', '.join(methods) or 'none'})"
            )
    if len(set(ml)) != len(ml):
        raise ConfigError(f"{key}.methods: duplicate label")
    # every `from` dependency must be in the same grid
    for lab in ml:
        src = methods[lab]["from"]
        if src is not None and src not in ml:
            raise ConfigError(f"methods.{lab}.from: {src!r} must also be listed in {key}.methods")
    pos = _vec3(d.get("position", [0.5, 1.0, 10.0]), f"{key}.position", ranges=True)
    att = _vec3(d.get("attitude_deg", [30.0, 10.0, 25.0]), f"{key}.attitude_deg", ranges=True)
    sweep = d.get("sweep", {})
    sweep = _table(sweep, f"{key}.sweep")
    _unknown(sweep, POSE_PARAMS, f"{key}.sweep")
    sw = {}
    for p in POSE_PARAMS:
        if p in sweep:
            vals = sweep[p]
            if not isinstance(vals, list) or not vals:
                raise ConfigError(f"{key}.sweep.{p}: expected a non-empty list of numbers, got {vals!r}")
            sw[p] = [_num(v, f"{key}.sweep.{p}[{j}]") for j, v in enumerate(vals)]
    tgt = target
    if "target" in d:
        try:
            tgt = _norm_target({**target, **_table(d["target"], f"{key}.target")})
        except ConfigError as exc:
            raise ConfigError(f"{key}.{exc}") from None
    out = {
        "name": name,
        "points": pts,
        "methods": list(ml),
        "position": pos,
        "attitude_deg": att,
        "sweep": sw,
        "target": tgt,
    }
    if "trials" in d:  # recorded only when given: a grid's own trial count is part of its experiments' keys
        out["trials"] = _int(d["trials"], f"{key}.trials", minimum=1, maximum=MAX_TRIALS)
    return out


def normalise(raw: dict, *, studies=STUDIES) -> dict:
    """Validate a raw configuration (as read from TOML) and return it with every default filled.

    Everything is checked here, before any trial: the keys and their types, the limits
    (:data:`MAX_TRIALS` ...), that ``trial`` names a registered trial function, and that function's
    own check of the methods and options (for the built-in trial: :func:`hullnav.select`'s)."""
    raw = _table(raw, "config")
    _unknown(raw, ("name", "seed", "trials", "camera", "target", "methods", "grid", "trial", "study", "scene"), "")
    cfg: dict[str, Any] = {"schema": SCHEMA_VERSION}
    cfg["name"] = _str(raw.get("name", "campaign"), "name")
    cfg["seed"] = _int(raw.get("seed", 0), "seed", minimum=0)
    if "trials" not in raw:
        raise ConfigError("trials: missing (the number of trials per experiment)")
    cfg["trials"] = _int(raw["trials"], "trials", minimum=1, maximum=MAX_TRIALS)
    cfg["camera"] = _norm_camera(raw.get("camera"))
    cfg["target"] = _norm_target(raw.get("target"))
    cfg["trial"] = _str(raw.get("trial", DEFAULT_TRIAL), "trial")
    if ":" not in cfg["trial"]:
        raise ConfigError(f"trial: expected 'module:function', got {cfg['trial']!r}")
    from .registry import check_trial

    check_trial(cfg["trial"])  # refused before anything is imported
    cfg["study"] = _str(raw.get("study", "generic"), "study")
    if cfg["study"] not in studies:
        extra = (
            " ('paper-2019' is made by `hullnav reproduce`, 'validation' by `hullnav validate`)"
            if cfg["study"] in STUDIES
            else ""
        )
        raise ConfigError(f"study: must be one of {', '.join(studies)}, got {cfg['study']!r}{extra}")
    if "scene" in raw:
        if cfg["study"] != "speedplus":
            raise ConfigError("scene: only the speedplus study (made by `hullnav speedplus`) has a scene table")
        cfg["scene"] = _norm_scene(raw["scene"])
    if "methods" not in raw:
        raise ConfigError("methods: missing (a table of [methods.<label>] entries)")
    mt = _table(raw["methods"], "methods")
    if not mt:
        raise ConfigError("methods: no methods defined")
    methods = {}
    for lab, d in mt.items():
        if not lab.replace("_", "").replace("-", "").isalnum():
            raise ConfigError(f"methods.{lab}: labels may use letters, digits, '_' and '-' only")
        methods[lab] = _norm_method(lab, d)
    for lab, m in methods.items():
        if m["from"] is not None and m["from"] not in methods:
            raise ConfigError(f"methods.{lab}.from: {m['from']!r} is not defined under [methods]")
    _check_acyclic(methods)
    cfg["methods"] = methods
    if "grid" not in raw:
        raise ConfigError("grid: missing (at least one [[grid]] with points and methods)")
    grids = raw["grid"]
    if isinstance(grids, dict):
        grids = [grids]
    if not isinstance(grids, list) or not grids:
        raise ConfigError("grid: expected one or more [[grid]] tables")
    cfg["grid"] = [_norm_grid(i, g, methods, cfg["target"]) for i, g in enumerate(grids)]
    names = [g["name"] for g in cfg["grid"]]
    if len(set(names)) != len(names):
        raise ConfigError(f"grid: duplicate grid name {next(n for n in names if names.count(n) > 1)!r}")
    check_config(cfg)
    return cfg


def check_config(cfg: dict) -> None:
    """The checks that need the whole normalised configuration: the size limits, and the trial
    function (registered, and its own check of the methods).  ``run`` calls it again for a
    configuration built in Python."""
    from .registry import check_trial

    cells = 0
    trials = 0
    for g in cfg["grid"]:
        nscen = max(1, sum(len(v) for v in g["sweep"].values()))
        c = len(g["points"]) * nscen
        cells += c
        trials += c * g.get("trials", cfg["trials"])
    if cells > MAX_EXPERIMENTS:
        raise ConfigError(
            f"grid: {_n(cells)} experiments, more than the limit of {_n(MAX_EXPERIMENTS)}; split the campaign"
        )
    if trials > MAX_TRIALS:
        # grid cells shared by several grids count once: count exactly before refusing
        trials = sum(e.trials for e in expand(cfg))
        if trials > MAX_TRIALS:
            raise ConfigError(
                f"trials: {_n(trials)} trials in all, more than the limit of {_n(MAX_TRIALS)}; "
                "lower trials or split the campaign"
            )
    check_trial(cfg["trial"], cfg)


def _check_acyclic(methods: dict) -> None:
    for lab in methods:
        seen, cur = {lab}, methods[lab]["from"]
        while cur is not None:
            if cur in seen:
                raise ConfigError(f"methods.{lab}.from: circular 'from' chain")
            seen.add(cur)
            cur = methods[cur]["from"]


def load(path) -> dict:
    """Read and normalise a TOML campaign configuration."""
    p = Path(path)
    try:
        with open(p, "rb") as fh:
            data = fh.read(MAX_CONFIG_BYTES + 1)
        if len(data) > MAX_CONFIG_BYTES:
            raise ConfigError(f"{path}: larger than {MAX_CONFIG_BYTES >> 20} MiB, the limit for a campaign file")
        text = data.decode("utf-8")
    except FileNotFoundError:
        raise ConfigError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise ConfigError(f"{path}: is a directory") from None
    except PermissionError:
        raise ConfigError(f"{path}: permission denied") from None
    except UnicodeDecodeError:
        raise ConfigError(f"{path}: not a UTF-8 text file") from None
    try:
        raw = tomllib.loads(text)
    except (tomllib.TOMLDecodeError, ValueError, RecursionError) as exc:  # ValueError: a huge integer literal
        raise ConfigError(f"{path}: not valid TOML: {exc}") from None
    try:
        return normalise(raw, studies=FILE_STUDIES)
    except ConfigError as exc:
        raise ConfigError(f"{path}: {exc}") from None


def canonical(obj) -> str:
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=False)


def config_hash(cfg: dict) -> str:
    return hashlib.sha256(canonical(cfg).encode()).hexdigest()


def diff_keys(a: dict, b: dict, prefix: str = "") -> list[str]:
    """Dotted keys where two normalised configurations differ (for the resume error)."""
    out = []
    for k in sorted(set(a) | set(b)):
        ka = f"{prefix}{k}"
        if k not in a or k not in b:
            out.append(ka)
        elif isinstance(a[k], dict) and isinstance(b[k], dict):
            out.extend(diff_keys(a[k], b[k], ka + "."))
        elif a[k] != b[k]:
            out.append(ka)
    return out


# --------------------------------------------------------------------------------------------
# expansion


@dataclass(frozen=True)
class Experiment:
    id: int
    key: str
    n: int
    position: tuple  # each a float or a (lo, hi) tuple
    attitude_deg: tuple
    target: dict  # {"size_m": [w, h], "center_m": [x, y]} (+ "depth_m" when > 0)
    methods: tuple  # labels, dependencies first
    memberships: tuple = field(default=())  # ((grid, sweep param or None, value or None), ...)
    trials: int = 0  # trials of this experiment (the campaign's, or its grid's own `trials`)

    def as_dict(self) -> dict:
        return {
            "id": self.id,
            "key": self.key,
            "n": self.n,
            "position": list(self.position),
            "attitude_deg": list(self.attitude_deg),
            "target": self.target,
            "methods": list(self.methods),
            "trials": self.trials,
        }


def experiment_key(n: int, position, attitude_deg, target: dict, trials: int | None = None) -> str:
    """The canonical key; ``trials`` only for a grid that sets its own trial count (so every
    experiment of a campaign without per-grid counts keeps the key it always had)."""
    d = {"attitude_deg": list(attitude_deg), "n": int(n), "position": list(position), "target": target}
    if trials is not None:
        d["trials"] = int(trials)
    return canonical(d)


def experiment_id(key: str) -> int:
    return int.from_bytes(hashlib.sha256(key.encode()).digest()[:8], "big") >> 1


def _scenarios(g: dict):
    """(position, attitude, sweep param, value) for a grid: the base pose, or one per sweep value."""
    base = list(g["position"]) + list(g["attitude_deg"])
    if not g["sweep"]:
        yield g["position"], g["attitude_deg"], None, None
        return
    for p in POSE_PARAMS:
        for v in g["sweep"].get(p, []):
            c = list(base)
            c[POSE_PARAMS.index(p)] = v
            yield c[:3], c[3:], p, v


def _freeze(v):
    return tuple(tuple(x) if isinstance(x, list) else x for x in v)


def expand(cfg: dict) -> list[Experiment]:
    """The campaign's experiments, sorted by id (a stable, config-order-independent order)."""
    cells: dict[int, dict] = {}
    order = list(cfg["methods"])
    for g in cfg["grid"]:
        for pos, att, sp, sv in _scenarios(g):
            for n in g["points"]:
                key = experiment_key(n, pos, att, g["target"], g.get("trials"))
                eid = experiment_id(key)
                c = cells.setdefault(
                    eid,
                    {
                        "key": key,
                        "n": n,
                        "pos": pos,
                        "att": att,
                        "target": g["target"],
                        "trials": g.get("trials", cfg["trials"]),
                        "methods": set(),
                        "mem": [],
                    },
                )
                if c["key"] != key:  # pragma: no cover - a 63-bit collision
                    raise ConfigError(f"experiment id collision between {c['key']} and {key}")
                c["methods"].update(g["methods"])
                c["mem"].append((g["name"], sp, sv))
    out = []
    for eid, c in cells.items():
        labels = _dependency_order([m for m in order if m in c["methods"]], cfg["methods"])
        out.append(
            Experiment(
                id=eid,
                key=c["key"],
                n=c["n"],
                position=_freeze(c["pos"]),
                attitude_deg=_freeze(c["att"]),
                target=c["target"],
                methods=tuple(labels),
                memberships=tuple(c["mem"]),
                trials=int(c["trials"]),
            )
        )
    out.sort(key=lambda e: e.id)
    return out


def _dependency_order(labels: list[str], methods: dict) -> list[str]:
    done: list[str] = []

    def visit(lab):
        if lab in done:
            return
        src = methods[lab]["from"]
        if src is not None:
            visit(src)
        done.append(lab)

    for lab in labels:
        visit(lab)
    return done


def n_tasks(cfg: dict) -> int:
    return sum(e.trials for e in expand(cfg))
