"""Scenario families for the selection benchmark and the robustness tests (issue #11).

Each family maps (rng, n) to (camera, pose, points, sigma_px): the layouts a real corner detector
produces on a spacecraft, not only the paper's uniform square.  Geometry: Camera.paper(); the target
is about 1 m across; poses are the paper's ([0.5, 1, 10] m, [30, 10, 25] deg) unless the family says
otherwise.  sigma_px is 1.0 except in "sigma-spread".
"""

from __future__ import annotations

import numpy as np

import hullnav

CAM = hullnav.Camera.paper()
PAPER_POSE = hullnav.Pose.from_euler([0.5, 1.0, 10.0], [30.0, 10.0, 25.0], degrees=True)


def _planar(xy):
    return np.c_[xy, np.zeros(len(xy))]


def uniform(rng, n):
    return CAM, PAPER_POSE, _planar(rng.uniform(-0.5, 0.5, (n, 2))), 1.0


def _clusters(rng, n, s):
    c = rng.uniform(-0.45, 0.45, (4, 2))
    return CAM, PAPER_POSE, _planar(c[np.arange(n) % 4] + rng.normal(0, s, (n, 2))), 1.0


def clusters_2cm(rng, n):
    return _clusters(rng, n, 0.02)


def clusters_2mm(rng, n):
    return _clusters(rng, n, 0.002)


def rim(rng, n):
    """Points on the rim of a 1 m disc (radius 0.5 m +- 5 mm)."""
    a = rng.uniform(0, 2 * np.pi, n)
    r = 0.5 + rng.normal(0, 0.005, n)
    return CAM, PAPER_POSE, _planar(np.c_[r * np.cos(a), r * np.sin(a)]), 1.0


def two_lines(rng, n):
    """Two parallel edges 0.8 m apart (1 mm noise)."""
    s = rng.uniform(-0.5, 0.5, n)
    y = np.where(np.arange(n) % 2 == 0, -0.4, 0.4) + rng.normal(0, 0.001, n)
    return CAM, PAPER_POSE, _planar(np.c_[s, y]), 1.0


def crossing_lines(rng, n):
    """The two diagonals of the square (1 mm noise)."""
    s = rng.uniform(-0.5, 0.5, n)
    sg = np.where(np.arange(n) % 2 == 0, 1.0, -1.0)
    return CAM, PAPER_POSE, _planar(np.c_[s, sg * s] + rng.normal(0, 0.001, (n, 2))), 1.0


def box(rng, n):
    """A 1 x 1 x 0.5 m box: points on its five faces facing away from -z (non-coplanar)."""
    face = rng.integers(0, 5, n)
    p = rng.uniform(-0.5, 0.5, (n, 3))
    p[:, 2] = rng.uniform(-0.5, 0.0, n)
    p[face == 0, 2] = -0.5
    p[face == 1, 0] = -0.5
    p[face == 2, 0] = 0.5
    p[face == 3, 1] = -0.5
    p[face == 4, 1] = 0.5
    return CAM, PAPER_POSE, p, 1.0


def two_planes(rng, n):
    """The target plane and a panel at right angles to it (x = 0.5, z in [-0.5, 0])."""
    p = np.c_[rng.uniform(-0.5, 0.5, (n, 2)), np.zeros(n)]
    h = np.arange(n) % 2 == 1
    p[h, 0] = 0.5
    p[h, 2] = rng.uniform(-0.5, 0.0, h.sum())
    return CAM, PAPER_POSE, p, 1.0


def random_3d(rng, n):
    return CAM, PAPER_POSE, rng.uniform(-0.5, 0.5, (n, 3)), 1.0


def oblique(rng, n):
    """Viewed 60-75 deg off the target normal."""
    th = rng.uniform(60, 75)
    pose = hullnav.Pose.from_euler([0.5, 1.0, 10.0], [th, 10.0, 25.0], degrees=True)
    return CAM, pose, _planar(rng.uniform(-0.5, 0.5, (n, 2))), 1.0


def close_range(rng, n):
    """0.4-0.6 m from a 1 m target: part of it is outside the image (those points are not visible)."""
    z = rng.uniform(0.4, 0.6)
    pose = hullnav.Pose.from_euler([0.05, 0.05, z], [5.0, 5.0, 10.0], degrees=True)
    return CAM, pose, _planar(rng.uniform(-0.5, 0.5, (n, 2))), 1.0


def far_range(rng, n):
    z = rng.uniform(30, 50)
    pose = hullnav.Pose.from_euler([0.5, 1.0, z], [30.0, 10.0, 25.0], degrees=True)
    return CAM, pose, _planar(rng.uniform(-0.5, 0.5, (n, 2))), 1.0


def sigma_spread(rng, n):
    """Uniform points, per-point sigma log-uniform over a 10x spread (0.3 - 3 px)."""
    return CAM, PAPER_POSE, _planar(rng.uniform(-0.5, 0.5, (n, 2))), np.exp(rng.uniform(np.log(0.3), np.log(3.0), n))


FAMILIES = {
    "uniform": uniform,
    "clusters-2cm": clusters_2cm,
    "clusters-2mm": clusters_2mm,
    "rim": rim,
    "two-lines": two_lines,
    "crossing-lines": crossing_lines,
    "box": box,
    "two-planes": two_planes,
    "random-3d": random_3d,
    "oblique": oblique,
    "close-range": close_range,
    "far-range": far_range,
    "sigma-spread": sigma_spread,
}
