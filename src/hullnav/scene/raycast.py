"""Vectorised ray casting against triangle meshes (Möller–Trumbore) and point–triangle distances.

NumPy only: no acceleration structure, so the cost is rays × triangles; the work is done in
chunks of at most :data:`CHUNK` ray–triangle pairs so memory stays bounded (about 50 MB a chunk).
Good for the keypoint-sized queries of :func:`hullnav.scene.visibility` (tens of rays against
meshes of up to :data:`hullnav.scene.target.MAX_FACES` triangles), not for per-pixel work.
"""

from __future__ import annotations

import numpy as np

#: Ray–triangle pairs per chunk.
CHUNK = 1 << 20

#: Barycentric slack: a ray through a shared edge or vertex hits one of the triangles there.
_BARY_EPS = 1e-9


def ray_hits(origins: np.ndarray, directions: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Ray parameters of every ray–triangle intersection (Möller–Trumbore, both sides of a face).

    Parameters
    ----------
    origins : numpy.ndarray, shape (n, 3)
        Ray origins.
    directions : numpy.ndarray, shape (n, 3)
        Ray directions (not necessarily unit: the parameter ``t`` is in units of this vector).
    triangles : numpy.ndarray, shape (F, 3, 3)
        Triangle vertices.

    Returns
    -------
    numpy.ndarray, shape (n, F)
        ``t`` of the hit point ``origin + t * direction`` per ray and triangle; ``inf`` where the
        ray (as a line, t of any sign) misses the triangle or is parallel to its plane.
    """
    o = np.asarray(origins, dtype=float).reshape(-1, 3)
    d = np.asarray(directions, dtype=float).reshape(-1, 3)
    tri = np.asarray(triangles, dtype=float).reshape(-1, 3, 3)
    n, f = len(o), len(tri)
    out = np.full((n, f), np.inf)
    if n == 0 or f == 0:
        return out
    v0 = tri[:, 0]
    e1 = tri[:, 1] - v0
    e2 = tri[:, 2] - v0
    scale = np.maximum(np.linalg.norm(e1, axis=1) * np.linalg.norm(e2, axis=1), 1e-300)
    step = max(1, CHUNK // f)
    for a in range(0, n, step):
        b = min(n, a + step)
        dd = d[a:b, None, :]  # (k, 1, 3)
        pvec = np.cross(dd, e2[None])  # (k, F, 3)
        det = np.einsum("kfi,fi->kf", pvec, e1)
        dnorm = np.linalg.norm(d[a:b], axis=1)[:, None]
        ok = np.abs(det) > 1e-12 * scale[None] * np.maximum(dnorm, 1e-300)
        inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
        tvec = o[a:b, None, :] - v0[None]  # (k, F, 3)
        u = np.einsum("kfi,kfi->kf", tvec, pvec) * inv
        qvec = np.cross(tvec, e1[None])
        v = np.einsum("kfi,kfi->kf", np.broadcast_to(dd, qvec.shape), qvec) * inv
        t = np.einsum("kfi,fi->kf", qvec, e2) * inv
        hit = ok & (u >= -_BARY_EPS) & (v >= -_BARY_EPS) & (u + v <= 1.0 + _BARY_EPS)
        out[a:b] = np.where(hit, t, np.inf)
    return out


def segments_blocked(
    starts: np.ndarray, ends: np.ndarray, triangles: np.ndarray, tol_start, tol_end
) -> tuple[np.ndarray, np.ndarray]:
    """Whether each segment start → end crosses a triangle strictly between its two ends.

    A hit counts when its distance from the start is above ``tol_start`` and below the segment's
    length minus ``tol_end`` (metres): the faces at the two ends do not block.

    Parameters
    ----------
    starts, ends : numpy.ndarray, shape (n, 3)
        Segment ends.
    triangles : numpy.ndarray, shape (F, 3, 3)
        Triangle vertices.
    tol_start, tol_end : float or numpy.ndarray, shape (n,)
        Distances (m) at the two ends inside which hits are ignored.

    Returns
    -------
    blocked : numpy.ndarray of bool, shape (n,)
    first : numpy.ndarray, shape (n,)
        Distance from the start of the first blocking hit (``inf`` where none).
    """
    s = np.asarray(starts, dtype=float).reshape(-1, 3)
    e = np.asarray(ends, dtype=float).reshape(-1, 3)
    d = e - s
    length = np.linalg.norm(d, axis=1)
    t = ray_hits(s, d, triangles)  # in units of the segment
    dist = t * length[:, None]
    lo = np.broadcast_to(np.asarray(tol_start, dtype=float), length.shape)[:, None]
    hi = (length - np.broadcast_to(np.asarray(tol_end, dtype=float), length.shape))[:, None]
    valid = (dist > lo) & (dist < hi)
    first = np.where(valid, dist, np.inf).min(axis=1) if dist.shape[1] else np.full(len(s), np.inf)
    return np.isfinite(first), first


def rays_blocked(origins: np.ndarray, directions: np.ndarray, triangles: np.ndarray, tol_start) -> np.ndarray:
    """Whether each ray (unbounded, forward) hits a triangle farther than ``tol_start`` from its origin.

    Parameters
    ----------
    origins, directions : numpy.ndarray, shape (n, 3)
        Ray origins and directions (any non-zero length).
    triangles : numpy.ndarray, shape (F, 3, 3)
        Triangle vertices.
    tol_start : float or numpy.ndarray, shape (n,)
        Distance (m) from the origin inside which hits are ignored.

    Returns
    -------
    numpy.ndarray of bool, shape (n,)
    """
    d = np.asarray(directions, dtype=float).reshape(-1, 3)
    d = d / np.linalg.norm(d, axis=1, keepdims=True)
    t = ray_hits(origins, d, triangles)
    lo = np.broadcast_to(np.asarray(tol_start, dtype=float), (len(d),))[:, None]
    return ((t > lo) & np.isfinite(t)).any(axis=1)


def point_triangle_distance(points: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Euclidean distance from each point to each (closed, filled) triangle.

    Parameters
    ----------
    points : numpy.ndarray, shape (m, 3)
    triangles : numpy.ndarray, shape (F, 3, 3)

    Returns
    -------
    numpy.ndarray, shape (m, F)
    """
    p = np.asarray(points, dtype=float).reshape(-1, 3)
    tri = np.asarray(triangles, dtype=float).reshape(-1, 3, 3)
    m, f = len(p), len(tri)
    out = np.empty((m, f))
    if m == 0 or f == 0:
        return out
    a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
    nrm = np.cross(b - a, c - a)
    area2 = np.linalg.norm(nrm, axis=1)
    good = area2 > 1e-300
    unit = np.where(good[:, None], nrm / np.where(good, area2, 1.0)[:, None], 0.0)
    step = max(1, CHUNK // f)
    for i in range(0, m, step):
        j = min(m, i + step)
        q = p[i:j, None, :]  # (k, 1, 3)
        h = np.einsum("kfi,fi->kf", q - a[None], unit)  # signed plane distance
        proj = q - h[..., None] * unit[None]
        # barycentric coordinates of the projection (sub-triangle areas along the normal)
        wa = np.einsum("kfi,fi->kf", np.cross(b[None] - proj, c[None] - proj), unit)
        wb = np.einsum("kfi,fi->kf", np.cross(c[None] - proj, a[None] - proj), unit)
        wc = np.einsum("kfi,fi->kf", np.cross(a[None] - proj, b[None] - proj), unit)
        inside = good[None] & (wa >= 0) & (wb >= 0) & (wc >= 0)
        best = np.minimum(
            np.minimum(_seg_dist(q, a, b), _seg_dist(q, b, c)),
            _seg_dist(q, c, a),
        )
        out[i:j] = np.where(inside, np.abs(h), best)
    return out


def _seg_dist(q: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ab = b - a
    den = np.maximum(np.einsum("fi,fi->f", ab, ab), 1e-300)
    t = np.clip(np.einsum("kfi,fi->kf", q - a[None], ab) / den[None], 0.0, 1.0)
    closest = a[None] + t[..., None] * ab[None]
    return np.linalg.norm(q - closest, axis=-1)
