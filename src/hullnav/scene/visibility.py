"""Keypoint visibility and illumination by ray casting against the target's mesh.

* ``in_fov``: the keypoint projects inside the image and lies in front of the camera
  (:func:`hullnav.project`, the camera's distortion included);
* ``occluded``: the segment from the camera centre to the keypoint crosses a face of the mesh
  farther than ``keypoint_tol`` from the keypoint (its own faces do not count) — any face, so a
  panel or boom in front of a bus corner hides it (non-convex self-occlusion), not only the
  faces turned away;
* ``lit`` (with a Sun direction): the ray from the keypoint towards the Sun leaves the mesh
  without a hit (not in shadow) and at least one face the keypoint lies on faces the Sun.

The ray casts are Möller–Trumbore in NumPy (:mod:`hullnav.scene.raycast`), checked against
trimesh's own intersector in tests/test_scene.py.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.errors import InvalidInputError
from ..core.model import Camera, Pose, project
from .raycast import rays_blocked, segments_blocked
from .target import Target


@dataclass(frozen=True)
class Visibility:
    """Per-keypoint visibility and illumination (returned by :func:`visibility`).

    Parameters
    ----------
    in_fov : numpy.ndarray of bool, shape (m,)
        In front of the camera and projecting inside the image.
    occluded : numpy.ndarray of bool, shape (m,)
        The line of sight from the camera centre crosses the mesh before the keypoint.
    lit : numpy.ndarray of bool, shape (m,) or None
        Not in shadow and on at least one face turned to the Sun (None without a Sun).
    shadowed : numpy.ndarray of bool, shape (m,) or None
        The ray towards the Sun hits the mesh (None without a Sun).
    sun_facing : numpy.ndarray of bool, shape (m,) or None
        At least one of the keypoint's faces is turned to the Sun (None without a Sun).
    """

    in_fov: np.ndarray
    occluded: np.ndarray
    lit: np.ndarray | None = None
    shadowed: np.ndarray | None = None
    sun_facing: np.ndarray | None = None

    @property
    def visible(self) -> np.ndarray:
        """In the field of view and not occluded."""
        return self.in_fov & ~self.occluded

    @property
    def detectable(self) -> np.ndarray:
        """Visible and lit (visible alone without a Sun)."""
        return self.visible if self.lit is None else self.visible & self.lit

    def __len__(self) -> int:
        return len(self.in_fov)


def check_target(target) -> Target:
    if not isinstance(target, Target):
        raise InvalidInputError(f"target must be a hullnav.scene.Target, got {type(target).__name__}")
    return target


def check_pose(pose) -> tuple[np.ndarray, np.ndarray]:
    if not isinstance(pose, Pose):
        raise InvalidInputError(f"pose must be a hullnav.Pose, got {type(pose).__name__}")
    return np.asarray(pose.rotation, dtype=float), np.asarray(pose.position, dtype=float)


def check_camera(camera) -> Camera:
    if not isinstance(camera, Camera):
        raise InvalidInputError(f"camera must be a hullnav.Camera, got {type(camera).__name__}")
    if not (camera.width > 0 and camera.height > 0):
        raise InvalidInputError("camera: needs an image size (width, height > 0)")
    return camera


def check_sun(sun) -> np.ndarray | None:
    """The unit Sun direction (camera frame) or None; raises on a bad vector."""
    if sun is None:
        return None
    try:
        s = np.array(sun, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise InvalidInputError("sun must be a 3-vector (towards the Sun, camera frame)") from None
    if s.shape != (3,) or not np.isfinite(s).all():
        raise InvalidInputError(f"sun must be a finite 3-vector (towards the Sun, camera frame), got {sun!r}")
    n = float(np.linalg.norm(s))
    if not n > 1e-12:
        raise InvalidInputError("sun: zero vector (give the direction towards the Sun)")
    return s / n


def camera_centre_in_target(R: np.ndarray, t: np.ndarray) -> np.ndarray:
    """The camera centre in the target frame: ``-Rᵀ t``."""
    return -R.T @ t


def visibility(camera: Camera, pose: Pose, target: Target, sun=None) -> Visibility:
    """Which keypoints the camera sees, and which are lit, by ray casting against the mesh.

    Parameters
    ----------
    camera : Camera
        The camera (with an image size).
    pose : Pose
        The target's pose in the camera frame (position t = target origin in the camera frame,
        rotation R target → camera).
    target : Target
        The target.
    sun : array_like, shape (3,), optional
        Direction towards the Sun in the camera frame (any length > 0). Without it ``lit``,
        ``shadowed`` and ``sun_facing`` are None.

    Returns
    -------
    Visibility

    Raises
    ------
    InvalidInputError
        A bad camera, pose, target or Sun vector.
    """
    camera = check_camera(camera)
    target = check_target(target)
    R, t = check_pose(pose)
    s = check_sun(sun)
    kp = target.keypoints
    in_fov = np.asarray(project(camera, pose, kp).visible, dtype=bool)
    c = camera_centre_in_target(R, t)
    starts = np.broadcast_to(c, kp.shape)
    occluded, _ = segments_blocked(starts, kp, target.triangles, 0.0, target.keypoint_tol)
    if s is None:
        return Visibility(in_fov=in_fov, occluded=occluded)
    s_t = R.T @ s  # towards the Sun, target frame
    shadowed = rays_blocked(kp, np.broadcast_to(s_t, kp.shape), target.triangles, target.keypoint_tol)
    facing = np.array([bool((target.face_normals[f] @ s_t > 0).any()) for f in target.keypoint_faces])
    lit = ~shadowed & facing
    return Visibility(in_fov=in_fov, occluded=occluded, lit=lit, shadowed=shadowed, sun_facing=facing)


def backface_visible(camera: Camera, pose: Pose, target: Target) -> np.ndarray:
    """Face-normal (back-face) culling alone: a keypoint counts as seen when one of its faces faces the camera.

    The convex-body assumption (what the Basilisk sensor did before): right on a convex target,
    wrong on a non-convex one, where a panel or boom in front of a corner hides it although the
    corner's faces face the camera. Kept to show that (tests/test_scene.py); use :func:`visibility`.

    Parameters
    ----------
    camera : Camera
        The camera.
    pose : Pose
        The target's pose.
    target : Target
        The target.

    Returns
    -------
    numpy.ndarray of bool, shape (m,)
        In the field of view and on at least one face turned to the camera.
    """
    camera = check_camera(camera)
    target = check_target(target)
    R, t = check_pose(pose)
    c = camera_centre_in_target(R, t)
    in_fov = np.asarray(project(camera, pose, target.keypoints).visible, dtype=bool)
    out = np.zeros(len(in_fov), bool)
    for i, faces in enumerate(target.keypoint_faces):
        to_cam = c - target.keypoints[i]
        out[i] = bool((target.face_normals[faces] @ to_cam > 0).any())
    return in_fov & out
