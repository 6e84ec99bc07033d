"""The target's feature model: points in the target body frame T with the outward normal of the face
each lies on, and what a camera sees of them.

A point is *seen* when (1) the face it lies on faces the camera (self-occlusion of a convex body by
its face normals: n_C . S^c < 0, with S^c the point and n_C its normal in the camera frame), (2) it
is in front of the camera and (3) it projects inside the image bounds (``hullnav.project``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import hullnav


@dataclass(frozen=True)
class FeatureModel:
    points: np.ndarray  # (m, 3) metres in the target body frame T
    normals: np.ndarray  # (m, 3) unit outward normals of the faces the points lie on (T frame)
    kind: str = "custom"

    def __post_init__(self):
        p = np.ascontiguousarray(self.points, float)
        n = np.asarray(self.normals, float)
        if p.ndim != 2 or p.shape[1] != 3 or n.shape != p.shape:
            raise hullnav.InvalidInputError("FeatureModel: points and normals must both have shape (m, 3)")
        if not (np.isfinite(p).all() and np.isfinite(n).all()):
            raise hullnav.InvalidInputError("FeatureModel: points and normals must be finite")
        ln = np.linalg.norm(n, axis=1)
        if np.any(ln < 1e-12):
            raise hullnav.InvalidInputError("FeatureModel: every normal must be non-zero")
        object.__setattr__(self, "points", p)
        object.__setattr__(self, "normals", n / ln[:, None])

    @classmethod
    def plate(cls, size: float = 2.0, n: int = 60, seed: int = 0, two_sided: bool = False) -> FeatureModel:
        """A planar target: n points on a size x size plate in its z = 0 plane, on its +z face, or
        (``two_sided``) n // 2 on each face (a thin panel seen from either side)."""
        rng = np.random.default_rng([0, 7, seed])
        p = np.zeros((n, 3))
        p[:, :2] = rng.uniform(-size / 2, size / 2, (n, 2))
        nrm = np.tile([0.0, 0.0, 1.0], (n, 1))
        if two_sided:
            nrm[n // 2 :, 2] = -1.0
        return cls(p, nrm, "plate")

    @classmethod
    def box(cls, size=(2.0, 1.6, 1.2), per_face: int = 12, seed: int = 0) -> FeatureModel:
        """A 3-D target: per_face points on each of the six faces of a box (edges ``size``, m)."""
        rng = np.random.default_rng([0, 8, seed])
        half = np.asarray(size, float) / 2
        pts, nrm = [], []
        for axis in range(3):
            for sign in (-1.0, 1.0):
                p = rng.uniform(-half, half, (per_face, 3)) * 0.95
                p[:, axis] = sign * half[axis]
                n = np.zeros(3)
                n[axis] = sign
                pts.append(p)
                nrm.append(np.tile(n, (per_face, 1)))
        return cls(np.vstack(pts), np.vstack(nrm), "box")

    def seen(self, camera: hullnav.Camera, pose: hullnav.Pose):
        """(mask of seen points, projection) at the pose (S^c = R S^t + t)."""
        proj = hullnav.project(camera, pose, self.points)
        R, t = np.asarray(pose.rotation), np.asarray(pose.position)
        Sc = self.points @ R.T + t
        facing = np.einsum("ij,ij->i", self.normals @ R.T, Sc) < 0.0
        return proj.visible & facing, proj
