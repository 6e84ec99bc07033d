"""Pose estimation from the selected points (numpy in, numpy out; the solver is in the C++ core).

``estimate_pose(camera, points, image_xy)`` initialises without a guess by SQPnP, a globally
optimal PnP solver (planar or not; the linear DLT/homography starts remain as fallbacks;
docs/cold_start.md) or from ``initial``, then runs Levenberg–Marquardt on the paper's projection
model with the analytic Jacobian.  See docs/validation.md.
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from .. import _core
from .errors import InvalidInputError
from .model import Camera, Pose, _attitude, _sigma, as_points, point_cov_rows, real_array, to_centered


class PoorFitWarning(UserWarning):
    """A pose was found but its reprojection RMS is far above the stated sigma.

    Emitted by :func:`estimate_pose` (``warn=True``) when the estimate's ``fit_ok`` is False; the
    text is the estimate's ``warning``.
    """


PoseEstimate = _core.PoseEstimate

#: Levenberg-Marquardt iterations at most (a solve converges in well under 100).
MAX_ITERATIONS = 100_000


def check_correspondences(camera, points, image_xy, pixels: str = "centered") -> tuple[np.ndarray, np.ndarray]:
    """Validate a camera and m target points (m, 3) with their image points (m, 2); returns the
    image points in centred pixels (converted from OpenCV pixels for ``pixels="opencv"``)."""
    if not isinstance(camera, Camera):
        raise InvalidInputError(f"camera must be a hullnav.Camera, got {type(camera).__name__}")
    pts = as_points(points)
    xy = real_array(image_xy, "image_xy")
    if xy.ndim != 2 or xy.shape != (len(pts), 2):
        raise InvalidInputError(f"image_xy must have shape ({len(pts)}, 2), got {xy.shape}")
    # one reduction each (a NaN or inf makes the sum non-finite; a finite sum proves every value
    # finite); the elementwise test only when a sum is not finite (which huge finite values can do)
    if not (math.isfinite(pts.sum()) and math.isfinite(xy.sum())) and (
        not np.isfinite(pts).all() or not np.isfinite(xy).all()
    ):
        raise InvalidInputError("points and image_xy must be finite (no NaN or inf)")
    return pts, to_centered(camera, xy, pixels)


def estimate_pose(
    camera: Camera,
    points,
    image_xy,
    initial: Pose | None = None,
    sigma_px=1.0,
    *,
    attitude: str = "euler",
    both: bool = False,
    max_iterations: int = 50,
    pixels: str = "centered",
    warn: bool = True,
    point_cov=None,
    calibration_std=None,
):
    """Estimate the pose from target points and their image points (Levenberg-Marquardt).

    Without `initial` the SQPnP solution (a globally optimal PnP, planar or not) is refined, with
    its planar mirror for planar and nearly planar targets; the linear starts (homography or DLT)
    only where SQPnP gives no start that converges (docs/cold_start.md); with `initial` only that
    pose is refined, and 3 correspondences suffice.

    Parameters
    ----------
    camera : Camera
        The camera.
    points : array_like, shape (m, 3) or (m, 2)
        Target-frame points, metres ((m, 2) means z = 0).
    image_xy : array_like, shape (m, 2)
        Their image points, in the `pixels` convention.
    initial : Pose, optional
        Refine this pose only (no cold start).
    sigma_px : float or array_like, optional
        Image noise, px: one value, or one per point (shape (m,)) for the weighted fit.
    attitude : {"euler", "rotvec"}, optional
        The attitude chart of the covariance (the paper's Euler angles, or a small rotation
        vector in the camera frame).
    both : bool, optional
        Return a list with the planar target's two candidates of the two-fold ambiguity (best
        first; one item if the second does not exist).
    max_iterations : int, optional
        Iterations at most, 1 to 100 000.
    pixels : {"centered", "opencv"}, optional
        "centered": pixels from the principal point (as :func:`hullnav.project` returns them);
        "opencv": u, v from the top-left corner, distorted, as cv2 detectors return them (the
        camera's distortion is in the model, so do not undistort them by hand).
    warn : bool, optional
        Emit a :class:`PoorFitWarning` when the fit is poor.
    point_cov : array_like, shape (m, 2, 2) or (2, 2), optional
        Per-point image covariances, px^2, instead of a per-point `sigma_px` (which must stay at
        its default): the fit minimises sum r_i^T C_i^-1 r_i and the covariance is
        (H^T W H)^-1 with W = blockdiag(C_i^-1).  Of the image points as given: with
        ``pixels="opencv"`` the covariance of the raw (distorted) detections, which is also the
        covariance in centred pixels (a translation), and the fit's residuals are in that same
        distorted image, so no mapping applies (docs/model.md, "Per-point image covariances").
    calibration_std : array_like, optional
        The intrinsics' uncertainty: OpenCV's ``stdDeviationsIntrinsics`` (18 values, as
        ``cv2.calibrateCameraExtended`` returns them), a shorter vector (fx, fy, cx, cy, k1, ...)
        or a full covariance of those parameters. Its effect on the pose
        (:func:`hullnav.calibration_covariance`, common to every point, so it does
        not shrink with more points) is ``.covariance_calibration``, and ``.covariance`` is the
        sum of the two parts (docs/uncertainty.md).

    Returns
    -------
    PoseEstimate or list of PoseEstimate
        ``.pose``, ``.covariance`` (in ``.covariance_attitude``'s chart; the sum of
        ``.covariance_pixels``, the pixel-noise part, and ``.covariance_calibration``, zeros unless
        assigned), ``.reprojection_rms``,
        ``.rms_ratio``, ``.fit_ok`` (False when the RMS is above 3 sigma), ``.ok``,
        ``.iterations``, ``.converged``; a list with ``both=True``.

    Raises
    ------
    InvalidInputError
        Bad shapes, values that are not finite, a bad `initial`, `sigma_px`, `point_cov` or
        `max_iterations`.
    TooFewPointsError
        Fewer than 4 correspondences (3 with `initial`), or fewer than 6 for a non-coplanar
        target without `initial`.
    DegenerateGeometryError
        No pose with every point in front of the camera fits.
    NotConvergedError
        No convergence within `max_iterations`.

    Warns
    -----
    PoorFitWarning
        With ``warn=True``, when the best estimate's ``fit_ok`` is False.
    """
    pts, xy = check_correspondences(camera, points, image_xy, pixels)
    if initial is not None and not isinstance(initial, Pose):
        raise InvalidInputError(f"initial must be a hullnav.Pose or None, got {type(initial).__name__}")
    if (
        isinstance(max_iterations, (bool, np.bool_))
        or not isinstance(max_iterations, (int, np.integer))
        or not 1 <= max_iterations <= MAX_ITERATIONS
    ):
        raise InvalidInputError(f"max_iterations must be an integer in 1..{MAX_ITERATIONS}, got {max_iterations!r}")
    s, sa = _sigma(sigma_px, len(pts))
    cov = point_cov_rows(point_cov, len(pts), sigma_px)
    res = _core.estimate_pose(camera, pts, xy, initial, s, sa, _attitude(attitude), both, int(max_iterations), cov)
    if calibration_std is not None:
        from .calibration import calibration_covariance

        for est in res:
            est.covariance_calibration = calibration_covariance(
                camera,
                est.pose,
                pts,
                calibration_std,
                sigma_px=sigma_px,
                point_cov=point_cov,
                attitude=est.covariance_attitude,
            )
    if warn and not res[0].fit_ok:
        warnings.warn(PoorFitWarning(res[0].warning), stacklevel=2)
    return res if both else res[0]
