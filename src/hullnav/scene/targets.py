"""Shipped targets: a Tango-like spacecraft (the SPEED+ keypoints) and a boom-and-panel satellite.

Both meshes are built here, procedurally, from boxes and cones (no downloaded mesh):

* :func:`tango` — the 11 public keypoints of the SPEED+ baseline (``data/tango_keypoints.csv``,
  from tpark94/speedplusbaseline ``src/utils/tangoPoints.mat``, MIT licence, text and attribution
  in ``data/``) on a body of our own consistent with them: a bus box whose bottom corners are
  keypoints 4–7, a solar panel on top whose top corners are keypoints 0–3 (it overhangs the bus
  in ±y, so it hides the bottom corners from above and shades the bus sides), and three antennas
  (slender cones) whose apexes are keypoints 8–10.
* :func:`boomsat` — a larger, strongly non-convex satellite: bus, two solar wings on yokes, a
  dish on a mast that overhangs the bus's top corners, a feed horn, a magnetometer boom; 18
  keypoints (bus corners, wing corners, boom tip, feed tip).
"""

from __future__ import annotations

import csv
import functools
from pathlib import Path

import numpy as np

from .target import Target, _trimesh

DATA = Path(__file__).resolve().parent / "data"

#: Materials (albedo, specular, shininess) of the parts.
MLI = (0.55, 0.45, 24.0)  # the bus's foil: bright, glossy
CELLS = (0.12, 0.6, 80.0)  # solar cells: dark, mirror-like
FRAME = (0.45, 0.2, 16.0)  # panel edges, yokes, masts
WHITE = (0.8, 0.25, 12.0)  # antennas, dish (white paint)


def tango_keypoints() -> np.ndarray:
    """The 11 Tango keypoints of the SPEED+ baseline, metres, Tango body frame (a copy).

    Returns
    -------
    numpy.ndarray, shape (11, 3)
        ``tango3Dpoints`` of tpark94/speedplusbaseline ``src/utils/tangoPoints.mat`` (MIT),
        transposed, values unchanged.
    """
    rows = []
    with open(DATA / "tango_keypoints.csv", newline="") as fh:
        for row in csv.reader(line for line in fh if not line.startswith("#")):
            if row and row[0] != "index":
                rows.append([float(x) for x in row[1:4]])
    return np.array(rows)


def _box(lo, hi):
    trimesh = _trimesh()
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    m = trimesh.creation.box(extents=hi - lo)
    m.apply_translation((lo + hi) / 2)
    return m


def _cone(base, apex, radius, sections=8):
    """A cone from the centre of its base disc to its apex (an exact vertex)."""
    trimesh = _trimesh()
    base, apex = np.asarray(base, float), np.asarray(apex, float)
    axis = apex - base
    h = float(np.linalg.norm(axis))
    m = trimesh.creation.cone(radius=radius, height=h, sections=sections)
    rot = trimesh.geometry.align_vectors([0.0, 0.0, 1.0], axis / h)
    m.apply_transform(rot)
    m.apply_translation(base)
    # put the apex exactly on the requested point (the transform leaves ~1e-16 m of rounding)
    v = np.array(m.vertices)
    k = int(np.argmin(np.linalg.norm(v - apex, axis=1)))
    v[k] = apex
    m.vertices = v
    return m


def _cylinder(a, b, radius, sections=24):
    trimesh = _trimesh()
    return trimesh.creation.cylinder(radius=radius, segment=[a, b], sections=sections)


def _assemble(parts):
    trimesh = _trimesh()
    meshes, alb, spe, shi = [], [], [], []
    for mesh, (a, s, n) in parts:
        meshes.append(mesh)
        nf = len(mesh.faces)
        alb.append(np.full(nf, a))
        spe.append(np.full(nf, s))
        shi.append(np.full(nf, n))
    mesh = trimesh.util.concatenate(meshes)
    return mesh, np.concatenate(alb), np.concatenate(spe), np.concatenate(shi)


@functools.lru_cache(maxsize=1)
def _tango_target() -> Target:
    kp = tango_keypoints()
    x = 0.37
    y0, y1 = -0.264, 0.304  # bus y extent: keypoints 4-7
    z_top = 0.3215  # panel top: keypoints 0-3
    z_bus = z_top - 0.02  # the panel is 2 cm thick
    py = 0.385  # panel half extent in y
    bus = _box([-x, y0, 0.0], [x, y1, z_bus])
    panel_frame = _box([-x, -py, z_bus], [x, py, z_top])
    r = 0.008
    ant = [
        _cone([-0.25, y1 - 0.01, kp[8, 2]], kp[8], r),
        _cone([0.25, y1 - 0.01, kp[9, 2]], kp[9], r),
        _cone([kp[10, 0], y0 + 0.01, kp[10, 2]], kp[10], r),
    ]
    parts = [(bus, MLI), (panel_frame, FRAME)]
    # the panel's top face (solar cells) gets the cell material; the rest of the slab the frame's
    mesh, alb, spe, shi = _assemble(parts + [(a, WHITE) for a in ant])
    nb = len(bus.faces)
    top = np.flatnonzero(np.isclose(mesh.triangles[nb : nb + len(panel_frame.faces), :, 2], z_top).all(axis=1)) + nb
    alb[top], spe[top], shi[top] = CELLS
    return Target.from_mesh(mesh, kp, name="tango", albedo=alb, specular=spe, shininess=shi)


def tango() -> Target:
    """The Tango-like target: the SPEED+ baseline's 11 keypoints on a bus, panel and antennas.

    Bus 0.74 × 0.568 × 0.3015 m (x × y × z; keypoints 4–7 its bottom corners), a 2 cm solar panel
    0.74 × 0.77 m on top (keypoints 0–3 its top corners; it overhangs the bus by 12.1 cm in −y and
    8.1 cm in +y), three 8 mm antennas (cones, apexes keypoints 8–10). About 100 faces.

    Returns
    -------
    Target
        Named "tango"; the same object on every call (read-only).
    """
    return _tango_target()


@functools.lru_cache(maxsize=1)
def _boomsat_target() -> Target:
    h = 0.5  # bus half width (x, y)
    zb = 1.0  # bus height
    bus = _box([-h, -h, 0.0], [h, h, zb])
    wz = 0.6  # wing plane height
    wing_t = 0.02
    parts = [(bus, MLI)]
    kp = [[sx * h, sy * h, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (0.0, zb)]
    for s in (-1, 1):
        yoke = _box([-0.02, min(s * h, s * 1.0), wz - 0.02], [0.02, max(s * h, s * 1.0), wz + 0.02])
        wing = _box([-0.4, min(s * 1.0, s * 2.6), wz - wing_t / 2], [0.4, max(s * 1.0, s * 2.6), wz + wing_t / 2])
        parts += [(yoke, FRAME), (wing, CELLS)]
        kp += [[sx * 0.4, s * yy, wz + wing_t / 2] for sx in (-1, 1) for yy in (1.0, 2.6)]
    mast = _box([-0.03, -0.03, zb], [0.03, 0.03, zb + 0.25])
    dish = _cylinder([0.0, 0.0, zb + 0.25], [0.0, 0.0, zb + 0.31], 0.78, sections=32)
    feed_tip = [0.0, 0.0, zb + 0.55]
    feed = _cone([0.0, 0.0, zb + 0.30], feed_tip, 0.05)
    boom_tip = [-2.0, 0.0, 0.25]
    boom = _cone([-h + 0.02, 0.0, 0.25], boom_tip, 0.025)
    parts += [(mast, FRAME), (dish, WHITE), (feed, WHITE), (boom, FRAME)]
    kp += [boom_tip, feed_tip]
    mesh, alb, spe, shi = _assemble(parts)
    return Target.from_mesh(mesh, np.array(kp), name="boomsat", albedo=alb, specular=spe, shininess=shi)


def boomsat() -> Target:
    """A boom-and-panel satellite (procedural, non-convex; about 1 × 5.2 × 1.55 m).

    A 1 × 1 × 1 m bus (keypoints 0–7 its corners), two 0.8 × 1.6 m solar wings on yokes along ±y
    (keypoints 8–15: the corners of their +z faces), a dish of radius 0.78 m on a 25 cm mast that
    overhangs the bus's top corners, a feed horn (keypoint 17 its tip) and a 1.5 m magnetometer
    boom along −x (keypoint 16 its tip). The dish hides the bus's top corners from above and the
    wings and boom hide bus corners from the side.

    Returns
    -------
    Target
        Named "boomsat"; the same object on every call (read-only).
    """
    return _boomsat_target()


#: Shipped targets by name.
TARGETS = {"tango": tango, "boomsat": boomsat}


def get(name: str) -> Target:
    """A shipped target by name ("tango", "boomsat").

    Parameters
    ----------
    name : str
        The target's name.

    Returns
    -------
    Target

    Raises
    ------
    InvalidInputError
        An unknown name.
    """
    from ..core.errors import InvalidInputError

    if name not in TARGETS:
        raise InvalidInputError(f"unknown target {name!r}: one of {', '.join(TARGETS)}")
    return TARGETS[name]()
