"""Feature-point selection: ``select`` is one call into the C++ selection engine.

The whole selection policy — visibility, planarity, ``k=None`` as the hull size, the 4/6-point
minimum, every method and the exchange start policy, the final DOP, the certificate — is the core's
``hullnav::select`` (cpp/include/hullnav/engine.hpp), the same function a flight program calls.

The settings travel in one shape: the keywords of :func:`select` become one
:class:`SelectSettings` (the C++ ``hullnav::SelectSettings`` itself, bound with nanobind) in
:func:`select_settings`, and the engine checks it with the same C++ ``check()`` a flight program
runs.  This module adds only what Python needs: names for the enums (strings or the exported
enums), ``None`` where it means "no limit" or "the default", and type checks (a bool is not a
number, a float is not an integer), every failure an :class:`InvalidInputError` naming the option.
"""

from __future__ import annotations

import secrets

import numpy as np

from .. import _core
from .errors import InvalidInputError
from .model import SIGMA_MAX, SIGMA_MIN, Camera, Pose, _check, _sigma, as_points, point_cov_rows

Selection = _core.Selection
Method = _core.Method
Criterion = _core.Criterion
ExchangeStart = _core.ExchangeStart
Attitude = _core.Attitude
SelectSettings = _core.SelectSettings

CRITERIA = ("pdop", "adop", "gdop", "logdet")

# The names a keyword may use for an enum value; each enum member stands for itself too.
_METHOD = {
    "hull": Method.hull,
    "chan": Method.chan,
    "max-area": Method.max_area,
    "greedy": Method.greedy,
    "exchange": Method.exchange,
    "relaxation": Method.relaxation,
    "optimal": Method.optimal,
    "brute-force": Method.brute_force,
    "random": Method.random,
    "all": Method.all,
}
_CRIT = {"pdop": Criterion.pdop, "adop": Criterion.adop, "gdop": Criterion.gdop, "logdet": Criterion.logdet}
_START = {
    "auto": ExchangeStart.auto,
    "hull": ExchangeStart.hull,
    "forward": ExchangeStart.forward,
    "backward": ExchangeStart.backward,
    "greedy": ExchangeStart.backward,
}
_ATT = {"euler": Attitude.euler, "rotvec": Attitude.rotvec}
_DIRECTION = {"backward": -1, "forward": 1}
for _table in (_METHOD, _CRIT, _START, _ATT):
    _table.update({v: v for v in list(_table.values())})
del _table

_DOCS = {
    "hull": "convex hull of the visible image points (the paper's selection); k caps it by the paper's wrap",
    "chan": "the paper's two-stage Chan/Graham hull, stopped after k vertices",
    "max-area": "largest-area k-gon among the hull vertices (the exact capped hull)",
    "greedy": "greedy backward elimination (or direction='forward' selection) with rank-2 updates",
    "exchange": "best-improvement swap search with rank-2 updates from the hull / greedy starts (recommended)",
    "relaxation": "continuous relaxation (Frank-Wolfe bound), rounded to the k largest weights",
    "optimal": "exact branch and bound on the continuous relaxation (certified; gap_tol, time_limit)",
    "brute-force": "every k-subset in revolving-door order with rank-2 updates (threads)",
    "random": "k visible points drawn uniformly without replacement (a baseline; seed)",
    "all": "every visible point (k is ignored unless given)",
}

#: {option: (what it does, the methods that read it)}: the SelectSettings fields, from the binding.
_OPTION_TABLE = SelectSettings.options()
#: The options every method reads (besides method, k and criterion).
COMMON_OPTIONS = tuple(
    n for n, (_, ms) in _OPTION_TABLE.items() if len(ms) == len(_DOCS) and n not in ("method", "k", "criterion")
)
#: Every keyword option of :func:`select` (the SelectSettings fields but method, k and criterion).
OPTIONS = tuple(n for n in _OPTION_TABLE if n not in ("method", "k", "criterion"))
_OPTION_SET = frozenset(OPTIONS)
_DEFAULTS = SelectSettings()


def _templates() -> dict:
    """{(method, criterion): SelectSettings with those two set}, for every name and enum member: a
    constant table built here once (setting an enum field through nanobind costs about 1 us, copying
    a struct a third of that).  Not a cache: nothing a call passes is ever stored."""
    out = {}
    for mk, mv in _METHOD.items():
        for ck, cv in _CRIT.items():
            t = SelectSettings()
            t.method, t.criterion = mv, cv
            out[mk, ck] = t
    return out


_TEMPLATES = _templates()
#: The templates a call may pass to the engine as they are (never mutated; random needs a fresh seed).
_AS_IS = {key: t for key, t in _TEMPLATES.items() if t.method is not Method.random}


def methods() -> dict[str, str]:
    """The selection methods: {name: one-line description, then the options it reads}.

    Every method also reads the common options (``attitude``, ``certify``, ``clamp_k``); the list
    after each description names the method-specific ones (scipy's ``show_options``, as a dict).

    Returns
    -------
    dict of str to str
        Method name (as ``select`` takes it) to its description and the options it reads.
    """
    out = {}
    for name, doc in _DOCS.items():
        own = [o for o, (_, ms) in _OPTION_TABLE.items() if name in ms and len(ms) < len(_DOCS)]
        out[name] = doc + (f" [options: {', '.join(own)}]" if own else "")
    return out


def method_options(method) -> tuple[str, ...]:
    """The options ``method`` reads (a name or a :class:`Method`): its own and the common ones."""
    name = _core_name(_enum(_METHOD, method, "method"))
    return tuple(o for o, (_, ms) in _OPTION_TABLE.items() if name in ms and o not in ("method", "k", "criterion"))


def _core_name(m) -> str:
    return next(n for n, v in _METHOD.items() if v is m and type(n) is str)


def min_points(planar: bool) -> int:
    """Smallest subset a method may return: 4 on a planar target, 6 otherwise (the engine's rule)."""
    return 4 if planar else 6


def check_method(method) -> None:
    """Raise InvalidInputError unless ``method`` names a selection method (a name or a Method)."""
    _enum(_METHOD, method, "method")


def _bad(name: str, value) -> InvalidInputError:
    """The error for an option's value: the C++ text of what the option must be, and the value."""
    return InvalidInputError(f"{SelectSettings.message(name)}, got {value!r}")


def _enum(table: dict, value, name: str):
    try:
        r = table.get(value)
    except TypeError:  # unhashable
        r = None
    if r is None:
        raise _bad(name, value)
    return r


_K_MAX = 1 << 62  # beyond any point count: a larger k becomes this (the engine says it exceeds them, or clamps)
_RANDOM = frozenset(n for n, v in _METHOD.items() if v is Method.random)


def _k(k) -> int:
    if (type(k) is int or isinstance(k, np.integer)) and k >= 1:
        return min(int(k), _K_MAX)
    raise InvalidInputError(f"k must be None (the hull size) or an integer >= 1, got {k!r}")


def _direction(v):
    if type(v) is str and v in _DIRECTION:
        return _DIRECTION[v]
    raise InvalidInputError(f"direction must be 'backward' or 'forward', got {v!r}")


def _time_limit(v):
    if v is not None and isinstance(v, (float, np.floating)) and v == float("inf"):
        raise _bad("time_limit", v)  # None is the one way to say "no limit"
    return v


# Options whose keyword is more than the field's C++ type: the enums' names, and what None means.
_CONVERT = {
    "method": lambda v: _enum(_METHOD, v, "method"),
    "criterion": lambda v: _enum(_CRIT, v, "criterion"),
    "start": lambda v: _enum(_START, v, "start"),
    "attitude": lambda v: _enum(_ATT, v, "attitude"),
    "direction": _direction,
    "threads": lambda v: 0 if v is None else v,  # None: all cores
    "max_nodes": lambda v: _DEFAULTS.max_nodes if v is None else v,  # None: the default
    "max_iter": lambda v: 0 if v is None else v,  # None: automatic
    "hull_tol_px": lambda v: _DEFAULTS.hull_tol_px if v is None else v,
    "time_limit": _time_limit,  # None: no limit (the one spelling)
    "seed": lambda v: v,  # None: fresh entropy (below)
}
_BOOL_FIELDS = frozenset(n for n in OPTIONS if type(getattr(_DEFAULTS, n)) is bool)
_NUMBER = (int, float, np.integer, np.floating)


def _set(s: SelectSettings, name: str, value) -> None:
    """One option onto the settings, or an InvalidInputError naming it (never a binding TypeError)."""
    conv = _CONVERT.get(name)
    v = value if conv is None else conv(value)
    if name in _BOOL_FIELDS:
        if not isinstance(v, (bool, np.bool_)):
            raise _bad(name, value)
        v = bool(v)
    elif isinstance(v, (bool, np.bool_)):  # a bool is not a number
        raise _bad(name, value)
    try:
        setattr(s, name, v)
    except (TypeError, OverflowError):  # a string, a float for an integer, an integer beyond the C++ type
        raise _bad(name, value) from None


def _settings(method, k, criterion, options: dict, who: str) -> SelectSettings:
    """Keywords -> SelectSettings (types and names; the ranges are the C++ check()'s).  Nothing is
    remembered between calls: the same keywords give the same settings or the same error."""
    try:
        base = _TEMPLATES.get((method, criterion))
    except TypeError:  # an unhashable method or criterion
        base = None
    if base is None:
        _enum(_METHOD, method, "method")
        _enum(_CRIT, criterion, "criterion")
    s = SelectSettings(base)
    if k is not None:
        s.k = k if type(k) is int and 0 < k < _K_MAX else _k(k)
    for name, value in options.items():
        if name not in _OPTION_SET:
            unknown = sorted(n for n in options if n not in _OPTION_SET)
            raise InvalidInputError(
                f"{who}: unknown option(s) {', '.join(unknown)}; valid options: {', '.join(OPTIONS)}"
            )
        if value is not None or name != "seed":
            _set(s, name, value)
    if method in _RANDOM and options.get("seed") is None:
        s.seed = secrets.randbits(64)  # seed=None: fresh entropy (a fixed seed repeats the draw)
    return s


def select_settings(method="hull", k: int | None = None, criterion="pdop", **options) -> SelectSettings:
    """The :class:`SelectSettings` that :func:`select` builds from these arguments, checked.

    Parameters
    ----------
    method, k, criterion
        As for :func:`select` (names or the exported enums).
    **options
        The keyword options of :func:`select` (the fields of :class:`SelectSettings`).

    Returns
    -------
    SelectSettings
        Valid settings (the C++ ``check()`` passed).

    Raises
    ------
    InvalidInputError
        Naming the first unknown option, wrong type or value out of range.
    """
    s = _settings(method, k, criterion, options, "select_settings")
    s.check()
    return s


def sigma_rows(sigma_px, m: int):
    """sigma_px for the engine: None for a scalar (it scales every DOP alike: the selection and its
    per-pixel DOP do not depend on it), else the checked (m,) array."""
    if type(sigma_px) is float and SIGMA_MIN <= sigma_px <= SIGMA_MAX:
        return None
    return _sigma(sigma_px, m)[1]


def check_options(method, k=None, criterion="pdop", *, who: str = "select", **options) -> None:
    """Check selection arguments without selecting: the same checks and conversions as
    :func:`select` (unknown options, types, ranges: :func:`select_settings`, plus ``sigma_px``), for
    configurations that are validated before anything runs (campaign files).  Raises
    InvalidInputError naming the argument."""
    sigma = options.pop("sigma_px", 1.0)
    _sigma(sigma, int(np.size(sigma)))
    _settings(method, k, criterion, options, who).check()


def select(
    camera: Camera,
    pose: Pose,
    points,
    method="hull",
    k: int | None = None,
    criterion="pdop",
    *,
    sigma_px=1.0,
    point_cov=None,
    **options,
) -> Selection:
    """Select k of the visible feature points with ``method`` (one call into the C++ engine).

    Points behind the camera or outside the image are never selected (they are not visible).

    Parameters
    ----------
    camera, pose
        The camera and the pose (target to camera) the points are projected and linearised at.
    points : (m, 3) array_like
        Target-frame points, metres.
    method : str or Method
        One of :func:`methods` (default ``"hull"``, the paper's selection), or a :class:`Method`.
    k : int or None
        Subset size; None: the number of vertices of the image-plane convex hull of the visible
        points (raised to the 4 (planar) or 6 points a pose needs for the DOP-aware methods).
    criterion : str or Criterion
        pdop, adop, gdop or logdet, weighted by ``sigma_px`` when it is per point.
    sigma_px : float or (m,) array_like
        Image noise (px); per point it weights the rows.
    point_cov : (m, 2, 2) or (2, 2) array_like, optional
        Per-point image covariances (px^2, centred pixels) instead of a per-point ``sigma_px``
        (which must stay at its default): each point's two Jacobian rows are whitened by the
        Cholesky factor of its covariance (U_i = L_i^-1 J_i), so every method, the criterion and
        the certificate use W = blockdiag(C_i^-1) (docs/model.md, "Per-point image covariances").
    **options
        The fields of :class:`SelectSettings` by name (docs/selection.md has the table;
        :func:`methods` says which a method reads): ``certify`` (add a proven lower bound,
        ``.lower_bound``, ``.gap``), ``time_limit`` (s, finite > 0, or None: the whole call is
        bounded; a stopped search returns its best subset with status "time_limit"), ``gap_tol``
        (optimal), ``seed`` (random; None: fresh entropy), ``threads`` (brute-force; default 1,
        None or 0: all cores), ``start`` (exchange/optimal: "auto", "hull", "forward", "backward"
        or an :class:`ExchangeStart`), ``both_below``, ``restarts`` (exchange, 2; 0: none),
        ``direction`` (greedy: "backward" or "forward"), ``max_nodes`` (optimal), ``max_subsets``
        (brute-force refuses more subsets without a time limit; inf: no cap), ``rel_tol`` and
        ``max_iter`` (relaxation, certificate), ``attitude`` ("euler" or "rotvec"), ``clamp_k``
        (default False: a k above the visible points is an error; True takes them all) and
        ``hull_tol_px`` (default 0, the exact strict hull: at a known pose the projections are exact;
        :func:`select_from_image` defaults to 1 px for measured points, docs/cameras.md).
        Unknown options are refused.

    Returns
    -------
    Selection
        The selected indices (into ``points``), their DOP, and the method's details.

    See :func:`methods` and docs/selection.md.
    """
    if type(camera) is not Camera or type(pose) is not Pose:
        _check(camera, pose)
    pts = as_points(points)
    s = None
    if k is None and not options:
        try:
            s = _AS_IS.get((method, criterion))
        except TypeError:
            pass
    if s is None:
        s = _settings(method, k, criterion, options, "select")
    if point_cov is None:
        return _core.select(camera, pose, pts, s, sigma_rows(sigma_px, pts.shape[0]))
    cov = point_cov_rows(point_cov, pts.shape[0], sigma_px)
    return _core.select(camera, pose, pts, s, None, point_cov=cov)
