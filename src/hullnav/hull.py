"""Planar convex hulls in the C++ core (``hullnav/hull.hpp``), with exact orientation tests.

``convex_hull(xy)`` returns int64 indices into ``xy``, counter-clockwise, starting at the vertex
with the lowest x (then the lowest y). Every input has a defined answer (docs/hull.md): the strict
hull (points on an edge are not vertices), coincident points once (the smallest index), all points
collinear -> the two end points, one or two distinct points -> those points, no points -> empty.
"""

from __future__ import annotations

import numpy as np

from . import _core
from .errors import InvalidInputError

#: Hull algorithms: name -> core code.
HULL_METHODS = {"monotone": 0, "graham": 1, "chan": 2}

_hull = _core.convex_hull
_ndarray = np.ndarray


def _as_xy(xy) -> np.ndarray:
    try:
        a = np.asarray(xy, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"convex_hull: xy must be an (n, 2) array of numbers ({exc})") from None
    if a.ndim == 1 and a.size == 0:
        a = a.reshape(0, 2)
    if a.ndim != 2 or a.shape[1] != 2:
        raise InvalidInputError(f"convex_hull: xy must have shape (n, 2), got {a.shape}")
    return a


def convex_hull(xy, method: str = "monotone", k: int | None = None) -> np.ndarray:
    """Indices (int64) of the strict convex hull of the points ``xy`` (shape (n, 2)), CCW.

    method: ``"monotone"`` (Andrew's monotone chain, the default and fastest), ``"graham"``
    (Graham's scan as the paper describes it) or ``"chan"`` (Chan's algorithm; with ``k`` the
    paper's two-stage variant: groups of at most k points, Graham in each group, then a wrap over
    the group hulls that stops after k vertices).  ``k`` applies to ``"chan"`` only.

    Raises InvalidInputError for NaN/inf coordinates, a bad shape, an unknown method or a bad k.
    """
    try:
        code = HULL_METHODS[method]
    except (KeyError, TypeError):
        raise InvalidInputError(f"convex_hull: method must be one of {', '.join(HULL_METHODS)}; got {method!r}") from None
    if k is None:
        kk = -1
    else:
        if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or k < 1:
            raise InvalidInputError(f"convex_hull: k must be a positive integer or None, got {k!r}")
        if code != 2:
            raise InvalidInputError("convex_hull: k (a cap on the vertex count) applies to method='chan' only")
        kk = int(k)
    if type(xy) is _ndarray:
        r = _hull(xy, code, kk)
        if r is not None:
            return r
    r = _hull(_as_xy(xy), code, kk)
    if r is None:  # pragma: no cover - _as_xy guarantees a float64 (n, 2) array
        raise InvalidInputError("convex_hull: xy must be an (n, 2) float64 array")
    return r


def orient2d(a, b, c) -> int:
    """Exact sign of the orientation of points a, b, c: +1 counter-clockwise, -1 clockwise, 0."""
    return _core.orient2d(float(a[0]), float(a[1]), float(b[0]), float(b[1]), float(c[0]), float(c[1]))
