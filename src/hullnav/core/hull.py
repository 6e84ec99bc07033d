"""Planar convex hulls in the C++ core (``hullnav/hull.hpp``), with exact orientation tests.

``convex_hull(xy)`` returns int64 indices into ``xy``, counter-clockwise, starting at the vertex
with the lowest x (then the lowest y). Every input has a defined answer (docs/hull.md): the strict
hull (points on an edge are not vertices), coincident points once (the smallest index), all points
collinear -> the two end points, one or two distinct points -> those points, no points -> empty.
"""

from __future__ import annotations

from .. import _core

#: Hull algorithms.
HULL_METHODS = ("monotone", "graham", "chan")

#: convex_hull(xy, method="monotone", k=None) -> int64 indices. Implemented in the binding itself
#: (src/bindings/bind_hull.cpp) so that a ten-point hull costs well under a microsecond per call.
convex_hull = _core.convex_hull


def orient2d(a, b, c) -> int:
    """Exact sign of the orientation of points a, b, c: +1 counter-clockwise, -1 clockwise, 0."""
    return _core.orient2d(float(a[0]), float(a[1]), float(b[0]), float(b[1]), float(c[0]), float(c[1]))
