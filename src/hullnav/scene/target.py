"""A spacecraft target: a triangle mesh in the target frame, its keypoints and its materials.

``Target.from_mesh`` takes a file that trimesh reads (OBJ, STL, GLB/GLTF, PLY, OFF) or a
``trimesh.Trimesh``; every check names the problem and raises :class:`hullnav.InvalidInputError`.
Limits (so that a hostile file cannot exhaust memory or time):

* a file: a regular file (not a directory, device or FIFO) of at most :data:`MAX_FILE_BYTES`
  bytes with one of the extensions in :data:`EXTENSIONS`;
* a mesh: at least 1 face of non-zero area, at most :data:`MAX_FACES` faces and
  :data:`MAX_VERTICES` vertices, finite coordinates of magnitude at most :data:`MAX_COORD_M` m, a
  bounding box diagonal of at least :data:`MIN_DIAG_M` m;
* keypoints: (m, 3), 1 ≤ m ≤ :data:`MAX_KEYPOINTS`, finite, each within ``max_offset`` of the
  surface (default 1 % of the bounding-box diagonal).

trimesh is imported lazily: ``import hullnav.scene`` works without it, and building a target
without it raises an ImportError that names the ``[render]`` extra.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

import numpy as np

from ..core.errors import InvalidInputError
from .raycast import point_triangle_distance

#: Largest mesh file read, bytes (64 MiB).
MAX_FILE_BYTES = 64 * 1024 * 1024
#: Largest mesh, faces.
MAX_FACES = 200_000
#: Largest mesh, vertices.
MAX_VERTICES = 600_000
#: Most keypoints.
MAX_KEYPOINTS = 1000
#: Largest coordinate magnitude, metres.
MAX_COORD_M = 1e4
#: Smallest bounding-box diagonal, metres.
MIN_DIAG_M = 1e-3
#: File extensions read (lower case).
EXTENSIONS = (".obj", ".stl", ".glb", ".gltf", ".ply", ".off")

#: Default material: diffuse albedo, specular strength, Blinn-Phong exponent.
DEFAULT_ALBEDO, DEFAULT_SPECULAR, DEFAULT_SHININESS = 0.6, 0.2, 32.0

#: Relative tolerance (× bounding-box diagonal) of the ray casts at a keypoint (docs/scene.md).
RAY_TOL_REL = 1e-4


def _trimesh():
    try:
        import trimesh
    except ImportError as exc:  # pragma: no cover - exercised only without the extra
        raise ImportError("hullnav.scene needs trimesh: pip install 'hullnav[render]'") from exc
    return trimesh


class Target:
    """A target: mesh (metres, target frame), keypoints and per-face materials.

    Build one with :meth:`from_mesh` (or :func:`hullnav.scene.tango`); the attributes are
    read-only arrays.

    Attributes
    ----------
    name : str
        A label.
    mesh : trimesh.Trimesh
        The surface, metres, in the target frame (the frame of :class:`hullnav.Pose`).
    keypoints : numpy.ndarray, shape (m, 3)
        Keypoints in the target frame, metres.
    albedo, specular, shininess : numpy.ndarray, shape (F,)
        Per-face diffuse albedo (0–1), specular strength (0–1) and Blinn-Phong exponent.
    triangles : numpy.ndarray, shape (F, 3, 3)
        The faces' vertices (float64).
    face_normals : numpy.ndarray, shape (F, 3)
        Unit normals from the faces' winding (right-hand rule; zero for zero-area faces).
    keypoint_offset : numpy.ndarray, shape (m,)
        Each keypoint's distance from the surface, metres.
    keypoint_tol : numpy.ndarray, shape (m,)
        The distance (m) around each keypoint inside which ray hits are its own faces.
    keypoint_faces : tuple of numpy.ndarray
        Per keypoint, the faces it lies on (within its ``keypoint_tol``).
    """

    __slots__ = (
        "name",
        "mesh",
        "keypoints",
        "albedo",
        "specular",
        "shininess",
        "triangles",
        "face_normals",
        "keypoint_offset",
        "keypoint_tol",
        "keypoint_faces",
        "diag",
        "radius",
        "__weakref__",
    )

    def __init__(self, *args, **kwargs):
        raise TypeError("build a Target with Target.from_mesh(mesh, keypoints) or hullnav.scene.targets")

    def __repr__(self) -> str:
        return (
            f"Target({self.name!r}, faces={len(self.triangles)}, keypoints={len(self.keypoints)}, "
            f"diag={self.diag:.3g} m)"
        )

    @property
    def n_keypoints(self) -> int:
        """Number of keypoints."""
        return len(self.keypoints)

    @classmethod
    def from_mesh(
        cls,
        mesh,
        keypoints=None,
        *,
        corners: bool = False,
        name: str | None = None,
        albedo=None,
        specular=None,
        shininess=None,
        max_offset: float | None = None,
        corner_angle: float = np.pi / 4,
    ) -> Target:
        """A target from a mesh file or a ``trimesh.Trimesh`` and its keypoints.

        Parameters
        ----------
        mesh : str, os.PathLike or trimesh.Trimesh
            A file trimesh reads (extensions ``EXTENSIONS``: a multi-mesh scene is
            concatenated) or a mesh; metres, target frame.
        keypoints : array_like, shape (m, 3), optional
            Keypoints in the mesh frame (metres). Give these or ``corners=True``.
        corners : bool, optional
            Derive the keypoints from the mesh's sharp convex corners (:func:`hullnav.scene.sharp_corners`).
        name : str, optional
            A label (default: the file's stem, or "mesh").
        albedo, specular, shininess : float or array_like, shape (F,), optional
            Per-face materials. Default: albedo from the mesh's face colours when it has them
            (luminance), else 0.6; specular 0.2; shininess 32.
        max_offset : float, optional
            Largest distance (m) of a keypoint from the surface; default 1 % of the bounding-box
            diagonal. ``numpy.inf`` turns the check off.
        corner_angle : float, optional
            With ``corners=True``: the least angle defect (2π minus the face angles at the
            vertex, radians) of a corner; π/4 by default (a box corner has π/2).

        Returns
        -------
        Target

        Raises
        ------
        InvalidInputError
            An unreadable, empty, too large or non-finite mesh, bad keypoints or materials.
        ImportError
            trimesh is not installed (the ``[render]`` extra).
        """
        trimesh = _trimesh()
        label = name
        if isinstance(mesh, (str, os.PathLike)):
            tm = _load(mesh, trimesh)
            label = label or Path(mesh).stem
        elif isinstance(mesh, trimesh.Trimesh):
            tm = mesh.copy()
        else:
            raise InvalidInputError(f"mesh must be a file path or a trimesh.Trimesh, got {type(mesh).__name__}")
        label = str(label or "mesh")
        verts, faces = _check_mesh(tm)
        tm = trimesh.Trimesh(vertices=verts, faces=faces, process=False, visual=_visual_or_none(tm, len(faces)))
        tri = verts[faces]
        lo, hi = verts[faces.ravel()].min(axis=0), verts[faces.ravel()].max(axis=0)
        diag = float(np.linalg.norm(hi - lo))
        if not diag >= MIN_DIAG_M:
            raise InvalidInputError(f"mesh: bounding-box diagonal {diag:g} m is below {MIN_DIAG_M:g} m")
        if keypoints is not None and corners:
            raise InvalidInputError("give keypoints or corners=True, not both")
        if keypoints is None and not corners:
            raise InvalidInputError("no keypoints: give an (m, 3) array or corners=True")
        if corners:
            kp = sharp_corners(tm, min_angle=corner_angle)
            if len(kp) == 0:
                raise InvalidInputError("corners=True: the mesh has no sharp convex corner")
            if len(kp) > MAX_KEYPOINTS:
                raise InvalidInputError(f"corners=True: {len(kp)} corners, more than {MAX_KEYPOINTS}")
        else:
            kp = _check_keypoints(keypoints)
        nf = len(faces)
        alb = _material(albedo, nf, "albedo", _face_luminance(tm, nf), 0.0, 1.0)
        spe = _material(specular, nf, "specular", DEFAULT_SPECULAR, 0.0, 1.0)
        shi = _material(shininess, nf, "shininess", DEFAULT_SHININESS, 1.0, 1e4)

        dist = point_triangle_distance(kp, tri)
        offset = dist.min(axis=1)
        limit = 0.01 * diag if max_offset is None else float(max_offset)
        if not limit >= 0:
            raise InvalidInputError(f"max_offset must be >= 0, got {max_offset!r}")
        far = np.flatnonzero(offset > limit)
        if len(far):
            i = int(far[0])
            raise InvalidInputError(
                f"keypoint {i} {kp[i].tolist()} is {offset[i]:.4g} m from the surface, more than max_offset "
                f"{limit:.4g} m ({len(far)} keypoint(s) off the mesh: wrong units or frame?)"
            )
        tol = RAY_TOL_REL * diag + 1.01 * offset
        kfaces = tuple(np.flatnonzero(dist[i] <= tol[i]).astype(np.int64) for i in range(len(kp)))

        nrm = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        ln = np.linalg.norm(nrm, axis=1)
        nrm = np.where(ln[:, None] > 0, nrm / np.where(ln > 0, ln, 1.0)[:, None], 0.0)

        self = object.__new__(cls)
        set_ = object.__setattr__
        set_(self, "name", label)
        set_(self, "mesh", tm)
        for key, val in (
            ("keypoints", kp),
            ("albedo", alb),
            ("specular", spe),
            ("shininess", shi),
            ("triangles", tri),
            ("face_normals", nrm),
            ("keypoint_offset", offset),
            ("keypoint_tol", tol),
        ):
            arr = np.array(val, dtype=float)
            arr.setflags(write=False)
            set_(self, key, arr)
        for a in kfaces:
            a.setflags(write=False)
        set_(self, "keypoint_faces", kfaces)
        set_(self, "diag", diag)
        set_(self, "radius", float(np.linalg.norm(verts[faces.ravel()], axis=1).max()))
        return self


def _load(path, trimesh):
    p = Path(path)
    try:
        st = os.stat(p)
    except OSError as exc:
        raise InvalidInputError(f"mesh file {str(p)!r}: cannot stat it ({exc.strerror or exc})") from None
    if stat.S_ISDIR(st.st_mode):
        raise InvalidInputError(f"mesh file {str(p)!r} is a directory")
    if not stat.S_ISREG(st.st_mode):
        raise InvalidInputError(f"mesh file {str(p)!r} is not a regular file (a device, FIFO or socket)")
    if st.st_size == 0:
        raise InvalidInputError(f"mesh file {str(p)!r} is empty")
    if st.st_size > MAX_FILE_BYTES:
        raise InvalidInputError(
            f"mesh file {str(p)!r} is {st.st_size} bytes, more than the limit {MAX_FILE_BYTES} (MAX_FILE_BYTES)"
        )
    ext = p.suffix.lower()
    if ext not in EXTENSIONS:
        raise InvalidInputError(f"mesh file {str(p)!r}: extension {ext!r} not one of {', '.join(EXTENSIONS)}")
    try:
        loaded = trimesh.load(str(p), force="mesh", process=False)
    except Exception as exc:  # noqa: BLE001 - any parser failure is the file's problem, named
        raise InvalidInputError(
            f"mesh file {str(p)!r}: trimesh could not read it ({type(exc).__name__}: {exc})"
        ) from None
    if isinstance(loaded, list):  # some loaders return a list of meshes
        loaded = trimesh.util.concatenate(loaded) if loaded else None
    if not isinstance(loaded, trimesh.Trimesh):
        raise InvalidInputError(f"mesh file {str(p)!r}: no triangle mesh in it (got {type(loaded).__name__})")
    return loaded


def _check_mesh(tm) -> tuple[np.ndarray, np.ndarray]:
    try:
        verts = np.asarray(tm.vertices, dtype=float)
        faces = np.asarray(tm.faces)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"mesh: vertices/faces are not numeric arrays ({exc})") from None
    if verts.ndim != 2 or verts.shape[1] != 3 or len(verts) == 0:
        raise InvalidInputError(f"mesh: vertices must be (n, 3) with n >= 1, got shape {verts.shape}")
    if faces.ndim != 2 or faces.shape[1] != 3 or len(faces) == 0:
        raise InvalidInputError(f"mesh: no triangle faces (faces shape {faces.shape})")
    if len(faces) > MAX_FACES:
        raise InvalidInputError(f"mesh: {len(faces)} faces, more than the limit {MAX_FACES} (MAX_FACES)")
    if len(verts) > MAX_VERTICES:
        raise InvalidInputError(f"mesh: {len(verts)} vertices, more than the limit {MAX_VERTICES} (MAX_VERTICES)")
    if not np.issubdtype(faces.dtype, np.integer):
        raise InvalidInputError(f"mesh: face indices must be integers, got {faces.dtype}")
    if faces.min() < 0 or faces.max() >= len(verts):
        raise InvalidInputError(f"mesh: face indices outside 0..{len(verts) - 1}")
    faces = faces.astype(np.int64)
    used = verts[np.unique(faces)]
    if not np.isfinite(used).all():
        raise InvalidInputError("mesh: non-finite vertex coordinates (NaN or inf)")
    big = np.abs(used).max()
    if big > MAX_COORD_M:
        raise InvalidInputError(f"mesh: a coordinate of magnitude {big:g} m, more than {MAX_COORD_M:g} m (units?)")
    tri = verts[faces]
    area = np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    if not (area > 0).any():
        raise InvalidInputError("mesh: every face has zero area")
    return np.ascontiguousarray(verts), np.ascontiguousarray(faces)


def _check_keypoints(keypoints) -> np.ndarray:
    try:
        kp = np.array(keypoints, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"keypoints must be a numeric (m, 3) array ({exc})") from None
    if kp.ndim != 2 or kp.shape[1] != 3:
        raise InvalidInputError(f"keypoints must be an (m, 3) array, got shape {kp.shape}")
    if not 1 <= len(kp) <= MAX_KEYPOINTS:
        raise InvalidInputError(f"keypoints: need 1 to {MAX_KEYPOINTS} points, got {len(kp)}")
    bad = ~np.isfinite(kp).all(axis=1)
    if bad.any():
        raise InvalidInputError(f"keypoints: non-finite coordinates at index {int(np.flatnonzero(bad)[0])}")
    return kp


def _visual_or_none(tm, nf):
    try:
        if tm.visual.kind == "face" and len(tm.visual.face_colors) == nf:
            return tm.visual
    except (AttributeError, ValueError, TypeError):
        pass
    return None


def _face_luminance(tm, nf) -> np.ndarray | float:
    vis = _visual_or_none(tm, nf)
    if vis is None:
        return DEFAULT_ALBEDO
    rgb = np.asarray(vis.face_colors, dtype=float)[:, :3] / 255.0
    return rgb @ np.array([0.2126, 0.7152, 0.0722])


def _material(value, nf, what, default, lo, hi) -> np.ndarray:
    if value is None:
        value = default
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidInputError(f"{what} must be a number or an (F,) array") from None
    if arr.ndim == 0:
        arr = np.full(nf, float(arr))
    if arr.shape != (nf,):
        raise InvalidInputError(f"{what} must be a number or one value per face ({nf}), got shape {arr.shape}")
    if not (np.isfinite(arr).all() and (arr >= lo).all() and (arr <= hi).all()):
        raise InvalidInputError(f"{what}: every value must be finite and in [{lo:g}, {hi:g}]")
    return arr


def sharp_corners(mesh, *, min_angle: float = np.pi / 4, tol: float | None = None) -> np.ndarray:
    """The mesh's sharp convex corners: vertices with a large angle defect and all neighbours behind.

    Vertices are merged first (coincident copies of a corner count once). A vertex is a corner
    when 2π minus the sum of its faces' angles there is at least ``min_angle`` (a box corner:
    π/2, a cone's apex: almost 2π, a vertex on a flat face or an edge: 0) and every vertex of its
    faces lies on or behind each of those faces' planes (convex; ``tol`` metres, default 1e-6 ×
    the bounding-box diagonal).

    Parameters
    ----------
    mesh : trimesh.Trimesh
        The mesh.
    min_angle : float, optional
        Least angle defect, radians.
    tol : float, optional
        Convexity tolerance, metres.

    Returns
    -------
    numpy.ndarray, shape (c, 3)
        The corners, in lexicographic order of their coordinates.
    """
    trimesh = _trimesh()
    m = trimesh.Trimesh(vertices=np.asarray(mesh.vertices, float), faces=np.asarray(mesh.faces), process=False)
    m.merge_vertices(merge_tex=True, merge_norm=True)
    v, f = np.asarray(m.vertices), np.asarray(m.faces)
    if len(f) == 0:
        return np.zeros((0, 3))
    diag = float(np.linalg.norm(v.max(axis=0) - v.min(axis=0)))
    tol = 1e-6 * diag if tol is None else float(tol)
    tri = v[f]
    angle_sum = np.zeros(len(v))
    for k in range(3):
        a = tri[:, (k + 1) % 3] - tri[:, k]
        b = tri[:, (k + 2) % 3] - tri[:, k]
        cosang = np.einsum("ij,ij->i", a, b) / np.maximum(np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1), 1e-300)
        np.add.at(angle_sum, f[:, k], np.arccos(np.clip(cosang, -1.0, 1.0)))
    used = np.zeros(len(v), bool)
    used[f.ravel()] = True
    cand = np.flatnonzero(used & (2 * np.pi - angle_sum >= min_angle))
    nrm = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    ln = np.linalg.norm(nrm, axis=1)
    nrm = nrm / np.maximum(ln, 1e-300)[:, None]
    out = []
    vf = [[] for _ in range(len(v))]
    for fi, row in enumerate(f):
        for vi in row:
            vf[vi].append(fi)
    for vi in cand:
        fs = np.array(vf[vi])
        fs = fs[ln[fs] > 0]
        if len(fs) == 0:
            continue
        nb = np.unique(f[fs].ravel())
        h = np.einsum("fi,ni->fn", nrm[fs], v[nb] - v[vi])
        if (h <= tol).all():
            out.append(v[vi])
    if not out:
        return np.zeros((0, 3))
    pts = np.array(out)
    order = np.lexsort(pts.T[::-1])
    return pts[order]
