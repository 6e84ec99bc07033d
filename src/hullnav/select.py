"""Feature-point selection: one entry point, ``select``, and a registry of methods.

Every method has the same signature and return convention (as PoseLib's solvers do): it receives a
:class:`Problem` (the visible points, their image coordinates and Jacobian rows, the criterion) and
the subset size ``k`` (already resolved: ``k=None`` means the size of the image-plane convex hull,
the paper's convention) and returns a :class:`MethodResult` with indices *into the visible set*.
``select`` maps them back to input indices, evaluates PDOP/ADOP/GDOP in the core and times the call.

Methods register themselves with :func:`register`; each documents its preconditions.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from . import _core
from .errors import InvalidInputError, TooFewPointsError
from .model import VISIBLE, Camera, Pose, _attitude, _check, _sigma, as_points

CRITERIA = ("pdop", "adop", "gdop", "logdet")


@dataclass
class Problem:
    """What a selection method sees. All arrays are over the *visible* points only."""

    camera: Camera
    pose: Pose
    points: np.ndarray          # (n, 3) visible target-frame points
    xy: np.ndarray              # (n, 2) image coordinates, px from the principal point
    H: np.ndarray               # (n, 2, 6) Jacobian rows
    weights: np.ndarray | None  # (n,) 1/sigma_i^2, or None for unit weights
    criterion: str
    planar: bool                # all target points at z = 0 (the paper's assumption)
    attitude: int = 0
    options: dict = field(default_factory=dict)
    _hull: np.ndarray | None = None

    @property
    def n(self) -> int:
        return len(self.xy)

    def hull(self) -> np.ndarray:
        """Counter-clockwise strict convex hull of the visible image points (indices into them)."""
        if self._hull is None:
            from .hull import convex_hull

            self._hull = convex_hull(self.xy)
        return self._hull


@dataclass
class MethodResult:
    indices: np.ndarray                  # into the visible set
    lower_bound: float | None = None     # proven lower bound on the best criterion value of size k
    nodes: int | None = None
    status: str = "ok"                   # "ok", or "time_limit" when a limit stopped the search
    extra: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Selection:
    """A selected subset and how good it is."""

    indices: np.ndarray        # int64 indices into the input points
    k: int
    method: str
    criterion: str
    pdop: float                # m/px
    adop: float                # rad/px
    gdop: float
    value: float               # the criterion's value for this subset
    seconds: float             # wall time of the selection (not of the DOP evaluation)
    n_points: int
    n_visible: int
    lower_bound: float | None = None
    gap: float | None = None   # value / lower_bound - 1 (a proven bound on the relative excess)
    nodes: int | None = None
    status: str = "ok"
    extra: dict = field(default_factory=dict)

    def as_dict(self) -> dict:
        d = {k: getattr(self, k) for k in ("k", "method", "criterion", "pdop", "adop", "gdop", "value",
                                             "seconds", "n_points", "n_visible", "lower_bound", "gap",
                                             "nodes", "status")}
        d["indices"] = [int(i) for i in self.indices]
        d.update(self.extra)
        return d


MethodFn = Callable[[Problem, int], MethodResult]
_METHODS: dict[str, MethodFn] = {}
_DOCS: dict[str, str] = {}


def register(name: str, doc: str = ""):
    """Decorator: register a selection method under ``name``."""

    def deco(fn: MethodFn) -> MethodFn:
        _METHODS[name] = fn
        _DOCS[name] = doc or (fn.__doc__ or "").strip().splitlines()[0]
        return fn

    return deco


def methods() -> dict[str, str]:
    """The registered methods and a one-line description of each."""
    _load_builtin()
    return dict(_DOCS)


def criterion_value(criterion: str, d) -> float:
    """The criterion's value from a Dop (logdet: log det of the covariance G; smaller is better)."""
    if criterion == "pdop":
        return d.pdop
    if criterion == "adop":
        return d.adop
    if criterion == "gdop":
        return d.gdop
    sign, ld = np.linalg.slogdet(d.G)
    return float(ld)


def min_points(planar: bool) -> int:
    """Smallest subset a method may return: 4 on a planar target, 6 otherwise (as issue #4 asks:
    with 6 general points the pose is also fixed without the P4P ambiguities)."""
    return 4 if planar else 6


_LOADED = False


def _load_builtin() -> None:
    # Importing the method modules registers them (once).
    global _LOADED
    if _LOADED:
        return
    _LOADED = True
    from . import _methods_basic  # noqa: F401
    try:
        from . import _methods_hull  # noqa: F401
    except ImportError:  # pragma: no cover - during development of the hull module
        pass
    try:
        from . import _methods_dop  # noqa: F401
    except ImportError:  # pragma: no cover
        pass


def make_problem(camera, pose, points, criterion="pdop", sigma_px=1.0, attitude="euler", **options) -> tuple[Problem, np.ndarray, int]:
    """Project and linearise; returns (problem, visible input indices, number of input points)."""
    _check(camera, pose)
    pts = as_points(points)
    if criterion not in CRITERIA:
        raise InvalidInputError(f"criterion must be one of {', '.join(CRITERIA)}; got {criterion!r}")
    att = _attitude(attitude)
    H, xy, status = _core.linearise(camera, pose, pts, att)
    if np.any(status == 3):
        raise InvalidInputError(f"points are not finite (NaN or inf) at rows {np.flatnonzero(status == 3)[:8].tolist()}")
    ok = status == VISIBLE
    all_visible = bool(ok.all())
    vis = np.arange(len(pts), dtype=np.int64) if all_visible else np.flatnonzero(ok).astype(np.int64)
    _, sig = _sigma(sigma_px, len(pts))
    if sig is not None and not (np.all(np.isfinite(sig)) and np.all(sig > 0)):
        raise InvalidInputError("sigma_px must be finite and > 0 for every point")
    w = None if sig is None else np.ascontiguousarray(1.0 / sig[vis] ** 2)
    if all_visible:  # the common case: no copies
        vp, vxy, vH = pts, xy, H
    else:
        vp, vxy, vH = np.ascontiguousarray(pts[vis]), np.ascontiguousarray(xy[vis]), np.ascontiguousarray(H[vis])
    prob = Problem(camera=camera, pose=pose, points=vp, xy=vxy, H=vH, weights=w, criterion=criterion,
                   planar=not pts[:, 2].any(), attitude=att, options=options)
    return prob, vis, len(pts)


def select(camera: Camera, pose: Pose, points, method: str = "hull", k: int | None = None,
           criterion: str = "pdop", *, sigma_px=1.0, attitude: str = "euler", certify: bool = False,
           time_limit: float | None = None, seed: int | None = None, **options) -> Selection:
    """Select k of the visible feature points with ``method``.

    Points behind the camera or outside the image are never selected (they are not visible).
    ``k=None`` means the number of vertices of the image-plane convex hull of the visible points.
    See :func:`methods` for the methods and docs/selection.md for each one's preconditions.
    """
    check_method(method)
    options = method_options(options, time_limit, seed, certify)
    prob, vis, m = make_problem(camera, pose, points, criterion, sigma_px, attitude, **options)
    return solve(prob, vis, m, method, k, as_points(points), sigma_px, certify)


def check_method(method: str) -> None:
    _load_builtin()
    if method not in _METHODS:
        raise InvalidInputError(f"unknown method {method!r}; choose from {', '.join(sorted(_METHODS))}")


def method_options(options: dict, time_limit, seed, certify) -> dict:
    options = dict(options)
    if time_limit is not None:
        tl = float(time_limit)
        if not (math.isfinite(tl) and tl > 0):
            raise InvalidInputError(f"time_limit must be finite and > 0 seconds (None = no limit); got {time_limit!r}")
        options["time_limit"] = tl
    if "gap_tol" in options:
        g = float(options["gap_tol"])
        if not (math.isfinite(g) and g >= 0):
            raise InvalidInputError(f"gap_tol must be finite and >= 0; got {options['gap_tol']!r}")
        options["gap_tol"] = g
    if seed is not None:
        options["seed"] = seed
    options["certify"] = certify
    return options


def solve(prob: Problem, vis: np.ndarray, m: int, method: str, k, points: np.ndarray, sigma_px, certify: bool,
          *, clamp_k: bool = False, what: str = "visible points", extra: dict | None = None) -> Selection:
    """Resolve k, run ``method`` on ``prob`` and evaluate the selection in the core.

    ``vis`` maps the problem's points to input rows; ``points`` are all m input points. ``clamp_k``:
    a k above the number of candidates takes them all instead of raising.
    """
    need = min_points(prob.planar)
    if prob.n < need:
        raise TooFewPointsError(f"need at least {need} {what}, got {prob.n} of {m}")
    if k is None:
        kk = len(prob.hull()) if method != "all" else prob.n
        kk = max(kk, need) if method not in ("hull", "chan") else kk
    else:
        if isinstance(k, bool) or not isinstance(k, (int, np.integer)):
            raise InvalidInputError(f"k must be an integer or None, got {k!r}")
        kk = int(k)
        if kk < need:
            raise InvalidInputError(f"k must be at least {need} to fix a pose, got {kk}")
        if kk > prob.n:
            if not clamp_k:
                raise InvalidInputError(f"k = {kk} exceeds the number of {what} ({prob.n})")
            kk = prob.n
    t0 = time.perf_counter()
    res = _METHODS[method](prob, kk)
    seconds = time.perf_counter() - t0
    sel = vis[np.asarray(res.indices, dtype=np.int64)]
    if len(sel) < need:
        raise TooFewPointsError(
            f"method {method!r} selected {len(sel)} points; a pose needs at least {need}")
    # DOP of the selected rows, from the Jacobian rows the method saw (no second linearisation).
    sig_s, _ = _sigma(sigma_px, m)
    d = _core.dop_rows(prob.H, np.ascontiguousarray(res.indices, dtype=np.int64), sig_s, prob.weights)
    value = criterion_value(prob.criterion, d)
    lb, gap = res.lower_bound, None
    if certify and lb is None:
        lb = certificate(prob, len(sel))
    if lb is not None:
        gap = _gap(prob.criterion, value, lb)
        if -1e-9 < gap < 0.0:   # bound and value agree to rounding: the search closed the gap
            lb, gap = value, 0.0
    return Selection(indices=sel, k=len(sel), method=method, criterion=prob.criterion, pdop=d.pdop, adop=d.adop,
                     gdop=d.gdop, value=value, seconds=seconds, n_points=m, n_visible=prob.n, lower_bound=lb,
                     gap=gap, nodes=res.nodes, status=res.status, extra={**res.extra, **(extra or {})})


def _gap(criterion: str, value: float, lb: float) -> float:
    if criterion == "logdet":
        return float(value - lb)           # additive for log det
    return float(value / lb - 1.0) if lb > 0 else float("inf")


def certificate(prob: Problem, k: int) -> float:
    """A proven lower bound on the best criterion value over all k-subsets (see _methods_dop)."""
    _load_builtin()
    from . import _methods_dop

    return _methods_dop.lower_bound(prob, k)
