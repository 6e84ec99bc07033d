"""The hull's default drops the interior points of an exactly collinear edge (issue #21, item 5).

The projections of an exactly collinear target edge come out strictly convex by rounding (about 1e-16
of the coordinates), which the exact predicates honour; the engine's hull drops a vertex within
kHullRoundingTol = 1e-12 of the coordinate scale of its neighbours' line whatever ``hull_tol_px``,
so a projected 6 x 5 grid keeps its 4 corners, while points in general position keep their exact hull.
"""

from __future__ import annotations

import numpy as np
import pytest

import hullnav


def grid(nx, ny):
    gx, gy = np.meshgrid(np.linspace(-0.5, 0.5, nx), np.linspace(-0.4, 0.4, ny))
    return np.c_[gx.ravel(), gy.ravel(), np.zeros(nx * ny)]


@pytest.mark.parametrize("nx,ny", [(6, 5), (10, 8), (4, 4), (3, 7)])
def test_projected_grid_hull_keeps_the_corners(nx, ny):
    cam = hullnav.Camera.paper()
    pts = grid(nx, ny)
    corners = {0, nx - 1, nx * (ny - 1), nx * ny - 1}
    rng = np.random.default_rng([nx, ny])
    checked = 0
    for _ in range(60):
        pose = hullnav.Pose.from_euler(
            [rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(3, 20)], rng.uniform(-40, 40, 3), degrees=True
        )
        try:
            s = hullnav.select(cam, pose, pts, "hull")
        except hullnav.HullnavError:
            continue
        if s.n_visible < nx * ny:
            continue
        assert set(s.indices.tolist()) == corners, (nx, ny, s.indices)
        checked += 1
    assert checked >= 20


def test_general_position_hull_is_the_exact_hull():
    """Uniform points (the paper's study): the default hull equals the strict hull from shapely."""
    shapely = pytest.importorskip("shapely")
    from shapely.geometry import MultiPoint

    cam = hullnav.Camera.paper()
    pose = hullnav.Pose.from_euler([0.5, 1.0, 10.0], [30.0, 10.0, 25.0], degrees=True)
    rng = np.random.default_rng(2019)
    for n in (10, 25, 60, 300):
        for _ in range(20):
            pts = np.c_[rng.uniform(-0.5, 0.5, (n, 2)), np.zeros(n)]
            s = hullnav.select(cam, pose, pts, "hull")
            xy = hullnav.project(cam, pose, pts).xy
            ring = MultiPoint([tuple(p) for p in xy]).convex_hull.exterior.coords[:-1]
            assert len(ring) == s.k
            assert {tuple(p) for p in xy[s.indices]} == {tuple(p) for p in ring}
    assert shapely.__version__
