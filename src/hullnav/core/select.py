"""Feature-point selection: ``select`` is one call into the C++ selection engine.

The whole selection policy — visibility, planarity, ``k=None`` as the hull size, the 4/6-point
minimum, every method and the exchange start policy, the final DOP, the certificate — is the core's
``hullnav::select`` (cpp/include/hullnav/engine.hpp), the same function a flight program calls.
This module only checks and converts the arguments and returns the engine's :class:`Selection`.
"""

from __future__ import annotations

import math
import secrets

import numpy as np

from .. import _core
from .errors import InvalidInputError
from .model import SIGMA_MAX, SIGMA_MIN, Camera, Pose, _check, _sigma, as_points, check_pixels


def check_hull_tol(tol) -> float:
    """hull_tol_px as a float: finite and >= 0."""
    if isinstance(tol, bool) or not isinstance(tol, (int, float, np.integer, np.floating)):
        raise InvalidInputError(f"hull_tol_px must be a number >= 0, got {tol!r}")
    t = float(tol)
    if not (math.isfinite(t) and t >= 0):
        raise InvalidInputError(f"hull_tol_px must be finite and >= 0, got {tol!r}")
    return t

Selection = _core.Selection
Method = _core.Method
Criterion = _core.Criterion
ExchangeStart = _core.ExchangeStart

CRITERIA = ("pdop", "adop", "gdop", "logdet")

_METHOD = {
    "hull": Method.hull, "chan": Method.chan, "max-area": Method.max_area, "greedy": Method.greedy,
    "exchange": Method.exchange, "relaxation": Method.relaxation, "optimal": Method.optimal,
    "brute-force": Method.brute_force, "random": Method.random, "all": Method.all,
}
_DOCS = {
    "hull": "convex hull of the visible image points (the paper's selection); k caps it by the paper's wrap",
    "chan": "the paper's two-stage Chan/Graham hull, stopped after k vertices",
    "max-area": "largest-area k-gon among the hull vertices (the exact capped hull)",
    "greedy": "greedy backward elimination (or direction='forward' selection) with rank-2 updates",
    "exchange": "best-improvement swap search with rank-2 updates from the hull / greedy starts (recommended)",
    "relaxation": "continuous relaxation (Frank-Wolfe bound), rounded to the k largest weights",
    "optimal": "exact branch and bound on the continuous relaxation (certified; gap_tol, time_limit)",
    "brute-force": "every k-subset in revolving-door order with rank-2 updates, multithreaded",
    "random": "k visible points drawn uniformly without replacement (a baseline; seed)",
    "all": "every visible point (k is ignored unless given)",
}
_CRIT = {"pdop": Criterion.pdop, "adop": Criterion.adop, "gdop": Criterion.gdop, "logdet": Criterion.logdet}
_START = {"auto": ExchangeStart.auto, "hull": ExchangeStart.hull, "forward": ExchangeStart.forward,
          "backward": ExchangeStart.backward, "greedy": ExchangeStart.backward}
_DIRECTION = {"backward": -1, "forward": 1}
_ATT = {"euler": 0, "rotvec": 1}
OPTIONS = ("sigma_px", "attitude", "certify", "time_limit", "gap_tol", "seed", "threads", "start", "both_below",
           "restarts", "direction", "max_nodes", "max_subsets", "rel_tol", "max_iter", "hull_tol_px", "pixels")


def methods() -> dict[str, str]:
    """The selection methods and a one-line description of each."""
    return dict(_DOCS)


def min_points(planar: bool) -> int:
    """Smallest subset a method may return: 4 on a planar target, 6 otherwise (the engine's rule)."""
    return 4 if planar else 6


def check_method(method) -> None:
    if type(method) is not str or method not in _METHOD:
        raise InvalidInputError(f"unknown method {method!r}; choose from {', '.join(sorted(_METHOD))}")


def _lookup(table: dict, value, what: str):
    try:
        return table[value]
    except (KeyError, TypeError):
        raise InvalidInputError(f"{what} must be one of {', '.join(table)}; got {value!r}") from None


def _num(value, what: str, kind=float):
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise InvalidInputError(f"{what} must be a real number, got {value!r}")
    if kind is int:
        if isinstance(value, (float, np.floating)):
            raise InvalidInputError(f"{what} must be an integer, got {value!r}")
        return int(value)
    return float(value)


_SETTINGS_CACHE: dict = {}


#: max-area's dynamic programme takes (k + 1) x m doubles and as many integers from the workspace
#: (sized for k = m when k is None): at most this many entries, 512 MiB (the memory bound of issue #13).
MAX_AREA_ENTRIES = 1 << 25


def _check_max_area_memory(k, m) -> None:
    if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or k is None:
        kk = m    # None (the hull size; sized for the worst case) -- or invalid: the engine refuses it
    else:
        kk = m if not 0 < k <= m else int(k)
    if (kk + 1) * m > MAX_AREA_ENTRIES:
        need = (kk + 1) * m * 16 / 2 ** 30
        raise InvalidInputError(
            f"method 'max-area' with {m} points and k={'None' if k is None else k} needs (k + 1) x {m} workspace "
            f"entries ({need:.1f} GiB), more than the limit of {MAX_AREA_ENTRIES} (512 MiB); pass a smaller k "
            f"(k * points <= {MAX_AREA_ENTRIES}), or use method='exchange'")


def engine_args(method, k, criterion, sigma_px, m, attitude, certify, time_limit, gap_tol, seed, threads, start,
                both_below, restarts, direction, max_nodes, max_subsets, rel_tol, max_iter, unknown: dict, who: str) -> tuple:
    """Check and convert the selection arguments for the engine (shared by select and select_from_image).

    Returns the engine's positional arguments from ``method`` on (k is passed through: the engine
    checks it).  Settings already seen are converted once (a small cache), so a repeated call costs
    one dictionary lookup here."""
    if method == "max-area":
        _check_max_area_memory(k, m)
    if not unknown and time_limit is None and seed is None and (type(sigma_px) is float or type(sigma_px) is int):
        key = (method, criterion, attitude, certify, gap_tol, threads, start, both_below, restarts, direction,
               max_nodes, max_subsets, rel_tol, max_iter)
        try:
            t = _SETTINGS_CACHE.get(key)
        except TypeError:   # an unhashable argument: the full check says what is wrong
            t = None
        if t is not None and SIGMA_MIN <= sigma_px <= SIGMA_MAX:
            return (t[0], k, *t[1])
        r = _engine_args(method, k, criterion, sigma_px, m, attitude, certify, time_limit, gap_tol, seed, threads,
                         start, both_below, restarts, direction, max_nodes, max_subsets, rel_tol, max_iter, unknown, who)
        if r[0] is not Method.random and len(_SETTINGS_CACHE) < 256:
            _SETTINGS_CACHE[key] = (r[0], r[2:])
        return r
    return _engine_args(method, k, criterion, sigma_px, m, attitude, certify, time_limit, gap_tol, seed, threads,
                        start, both_below, restarts, direction, max_nodes, max_subsets, rel_tol, max_iter, unknown, who)


def _engine_args(method, k, criterion, sigma_px, m, attitude, certify, time_limit, gap_tol, seed, threads, start,
                 both_below, restarts, direction, max_nodes, max_subsets, rel_tol, max_iter, unknown: dict, who: str) -> tuple:
    if unknown:
        raise InvalidInputError(f"{who}: unknown option(s) {', '.join(sorted(unknown))}; "
                                f"valid options: {', '.join(OPTIONS)}")
    meth = _METHOD.get(method) if type(method) is str else None
    if meth is None:
        check_method(method)
    crit = _CRIT.get(criterion) if type(criterion) is str else None
    if crit is None:
        raise InvalidInputError(f"criterion must be one of {', '.join(CRITERIA)}; got {criterion!r}")
    att = _ATT.get(attitude) if type(attitude) is str else None
    if att is None:
        raise InvalidInputError(f"attitude must be one of {sorted(_ATT)}, got {attitude!r}")
    if time_limit is None:
        tl = math.inf
    else:
        tl = _num(time_limit, "time_limit")
        if not (math.isfinite(tl) and tl > 0):
            raise InvalidInputError(f"time_limit must be a finite number of seconds > 0 (or None for no limit), "
                                    f"got {time_limit!r}")
    gap_tol = _num(gap_tol, "gap_tol")
    if not (math.isfinite(gap_tol) and gap_tol >= 0):
        raise InvalidInputError(f"gap_tol must be a finite number >= 0 (0: exact), got {gap_tol!r}")
    rel_tol = _num(rel_tol, "rel_tol")
    if not (math.isfinite(rel_tol) and 0 < rel_tol < 1):
        raise InvalidInputError(f"rel_tol must be a finite number in (0, 1), got {rel_tol!r}")
    max_subsets = _num(max_subsets, "max_subsets")
    if not max_subsets > 0:   # inf: no cap; NaN and <= 0 refused
        raise InvalidInputError(f"max_subsets must be > 0 (inf: no cap), got {max_subsets!r}")
    if seed is None:
        sd = secrets.randbits(64) if meth is Method.random else 0
    else:
        sd = _num(seed, "seed", int)
        if not 0 <= sd < 2 ** 64:
            raise InvalidInputError(f"seed must be an integer in [0, 2**64), got {seed!r}")
    th = 0 if threads is None else _num(threads, "threads", int)
    if not 0 <= th <= 1024:
        raise InvalidInputError(f"threads must be None (all cores) or an integer in 0..1024, got {threads!r}")
    st = _START[start] if start == "auto" else _lookup(_START, start, "start")
    dirn = -1 if direction == "backward" else _lookup(_DIRECTION, direction, "direction")
    if restarts is True or restarts is False:
        restarts = 8 if restarts else 0
    ints = []
    for name, v in (("both_below", both_below), ("restarts", restarts), ("max_nodes", max_nodes),
                    ("max_iter", max_iter)):
        v = 0 if v is None else _num(v, name, int)
        if not 0 <= v < 2 ** 62:
            raise InvalidInputError(f"{name} must be an integer >= 0, got {v!r}")
        ints.append(v)
    return (meth, k, crit, _sigma(sigma_px, m)[1], att, bool(certify), tl, gap_tol, sd, th, st, ints[0], ints[1],
            dirn, ints[2], max_subsets, rel_tol, ints[3])


def check_options(method, k=None, criterion: str = "pdop", *, who: str = "select", **options) -> None:
    """Check selection arguments without selecting: the same checks and conversions as
    :func:`select` (unknown options, types, ranges), for configurations that are validated before
    anything runs (campaign files).  Raises InvalidInputError naming the argument."""
    import inspect

    params = {name: p.default for name, p in inspect.signature(select).parameters.items()
              if p.kind is inspect.Parameter.KEYWORD_ONLY}
    unknown = {name: v for name, v in options.items() if name not in params}
    args = {**params, **{name: v for name, v in options.items() if name in params}}
    sigma = args.pop("sigma_px")
    _engine_args(method, k, criterion, sigma, np.size(sigma), args.pop("attitude"), args.pop("certify"),
                 args.pop("time_limit"), args.pop("gap_tol"), args.pop("seed"), args.pop("threads"),
                 args.pop("start"), args.pop("both_below"), args.pop("restarts"), args.pop("direction"), args.pop("max_nodes"),
                 args.pop("max_subsets"), args.pop("rel_tol"), args.pop("max_iter"), unknown, who)
    if k is not None and (isinstance(k, bool) or not isinstance(k, (int, np.integer)) or k < 1):
        raise InvalidInputError(f"k must be None (the hull size) or an integer >= 1, got {k!r}")


def select(camera: Camera, pose: Pose, points, method: str = "hull", k: int | None = None,
           criterion: str = "pdop", *, sigma_px=1.0, attitude: str = "euler", certify: bool = False,
           time_limit: float | None = None, gap_tol: float = 1e-4, seed: int | None = None,
           threads: int | None = None, start: str = "auto", both_below: int = 40, restarts: int | bool = 8,
           direction: str = "backward",
           max_nodes: int | None = None, max_subsets: float = 2e9, rel_tol: float = 1e-7,
           max_iter: int | None = None, hull_tol_px: float = 0.0, pixels: str = "centered",
           **unknown) -> Selection:
    """Select k of the visible feature points with ``method`` (one call into the C++ engine).

    Points behind the camera or outside the image are never selected (they are not visible).
    ``k=None`` means the number of vertices of the image-plane convex hull of the visible points
    (raised to the 4 (planar) or 6 points a pose needs for the DOP-aware methods).
    ``criterion``: pdop, adop, gdop or logdet, weighted by ``sigma_px`` when it is per point.
    ``certify``: add a proven lower bound on the best k-subset (``.lower_bound``, ``.gap``).
    ``time_limit`` (s, finite > 0, or None): bounds optimal, brute-force and exchange; a stopped
    search returns its best subset with status "time_limit".  ``gap_tol``: optimal stops once the
    proven relative gap is at most this (0: exact).  ``seed``: random.  ``threads``: brute-force
    (None: all cores).  ``start``: exchange/optimal starts ("auto", "hull", "forward", "backward");
    ``both_below``: with "auto", backward greedy too when n <= it.  ``restarts``: exchange's
    perturbation restarts from its best start (8; 0 or False: none).  ``direction``: greedy.
    ``max_nodes``: optimal.  ``max_subsets``: brute-force refuses more subsets without a time limit.
    ``rel_tol``, ``max_iter``: relaxation and certificate.  Unknown options are refused.
    ``hull_tol_px`` (default 0: the exact strict hull, the paper's selection): the hull drops
    vertices within this distance (px) of the line through their neighbours (docs/hull.md); at a
    known pose the projections are exact, so 0 is the default here, while
    :func:`select_from_image` defaults to 1 px for measured points (docs/cameras.md).
    ``pixels``: accepted for the same signature as the image-based calls; ``select`` takes no
    image coordinates, so it changes nothing here.
    See :func:`methods` and docs/selection.md.
    """
    if type(camera) is not Camera or type(pose) is not Pose:
        _check(camera, pose)
    if pixels != "centered":
        check_pixels(pixels)
    tol = 0.0 if type(hull_tol_px) is float and hull_tol_px == 0.0 else check_hull_tol(hull_tol_px)
    pts = as_points(points)
    a = engine_args(method, k, criterion, sigma_px, pts.shape[0], attitude, certify, time_limit, gap_tol, seed,
                    threads, start, both_below, restarts, direction, max_nodes, max_subsets, rel_tol, max_iter,
                    unknown, "select")
    return _core.select(camera, pose, pts, *a, None, None, False, tol)
