"""Targets from meshes, ray-cast visibility and illumination, headless rendering with ground truth.

Built on :mod:`hullnav.core` only (the layer above it). The numeric parts (targets, visibility)
need trimesh; rendering needs moderngl with a headless EGL context (the ``[render]`` extra,
docs/scene.md).

* :class:`Target`, :meth:`Target.from_mesh` — a mesh (file or ``trimesh.Trimesh``), keypoints,
  materials; :func:`tango`, :func:`boomsat` — the shipped targets;
* :func:`visibility` → :class:`Visibility` — field of view, occlusion by ray casting, illumination;
* :func:`render` → :class:`Frame` — image, keypoints in OpenCV pixels, visibility, depth, mask;
* :func:`speedplus_camera` — the SPEED+ camera preset.
"""

from __future__ import annotations

from .cameras import speedplus_camera
from .render import Earth, Frame, RenderUnavailableError, render
from .target import Target, sharp_corners
from .targets import boomsat, tango, tango_keypoints
from .visibility import Visibility, backface_visible, visibility

__all__ = [
    "Target",
    "sharp_corners",
    "tango",
    "tango_keypoints",
    "boomsat",
    "Visibility",
    "visibility",
    "backface_visible",
    "Frame",
    "Earth",
    "render",
    "RenderUnavailableError",
    "speedplus_camera",
]
