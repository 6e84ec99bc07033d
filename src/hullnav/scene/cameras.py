"""Named camera presets.

:func:`speedplus_camera`: the SPEED+ camera (1920 × 1200 px; K and the 5-term OpenCV distortion
of the SPEED+ dataset's ``camera.json``). The speedplusbaseline repository does not ship
``camera.json`` (it reads it from the dataset folder); the numbers below are the dataset's, as
copied verbatim in many public SPEED+ pipelines (docs/scene.md).
"""

from __future__ import annotations

import numpy as np

from ..core.model import Camera

#: SPEED+ camera matrix (px) and distortion (k1, k2, p1, p2, k3) of the dataset's camera.json.
SPEEDPLUS_K = np.array(
    [
        [2988.5795163815555, 0.0, 960.0],
        [0.0, 2988.3401159176124, 600.0],
        [0.0, 0.0, 1.0],
    ]
)
SPEEDPLUS_DIST = np.array(
    [-0.22383016606510672, 0.51409797089106379, -0.00066499611998340662, -0.00021404771667484594, -0.13124227429077406]
)
SPEEDPLUS_SIZE = (1920, 1200)


def speedplus_camera(*, distortion: bool = True, scale: float = 1.0) -> Camera:
    """The SPEED+ camera: 1920 × 1200 px, fx 2988.5795, fy 2988.3401, c = (960, 600), 5-term distortion.

    Parameters
    ----------
    distortion : bool, optional
        Include the dataset's lens distortion (default); False gives the pinhole camera.
    scale : float, optional
        Scale the image (size, focal lengths and principal point; e.g. 1/6 for a 320 × 200
        test camera with the same field of view). The distortion is unchanged (it acts on
        normalised coordinates).

    Returns
    -------
    Camera
    """
    if not (np.isfinite(scale) and 1e-3 <= scale <= 10):
        from ..core.errors import InvalidInputError

        raise InvalidInputError(f"scale must be in [1e-3, 10], got {scale!r}")
    K = SPEEDPLUS_K.copy()
    K[:2] *= scale
    size = (round(SPEEDPLUS_SIZE[0] * scale), round(SPEEDPLUS_SIZE[1] * scale))
    return Camera.from_opencv(K, SPEEDPLUS_DIST if distortion else None, size)
