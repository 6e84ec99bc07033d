"""The paper's selection methods: the image-plane convex hull of the visible points.

``"hull"``  the strict convex hull of the visible image points (Andrew's monotone chain).  With
            ``k`` smaller than the hull, the paper's rule: the first k vertices of its wrap
            (clockwise in image (x, y) from the lowest-x vertex; see docs/hull.md).
            With ``k`` at least the hull size: the whole hull (fewer than k points).
``"chan"``  the paper's two-stage algorithm (its section 3): groups of at most k points, Graham's
            scan in each group, then a wrap over the group hulls from the lowest-x point that
            stops after k vertices.  ``k=None`` (resolved by ``select`` to the hull size) gives the
            whole hull.
"""

from __future__ import annotations

from .hull import convex_hull
from .select import MethodResult, Problem, register


@register("hull", "convex hull of the visible image points (the paper's selection); k caps it by the paper's wrap")
def _hull(prob: Problem, k: int) -> MethodResult:
    h = prob.hull()
    if k >= len(h):
        return MethodResult(h.copy(), extra={"hull_size": int(len(h))})
    idx = convex_hull(prob.xy, "chan", k=k)
    return MethodResult(idx, extra={"hull_size": int(len(h)), "capped": True})


@register("chan", "the paper's two-stage Chan/Graham hull, stopped after k vertices")
def _chan(prob: Problem, k: int) -> MethodResult:
    idx = convex_hull(prob.xy, "chan", k=k)
    return MethodResult(idx, extra={"capped": bool(len(idx) >= k and k < len(prob.hull()))})
