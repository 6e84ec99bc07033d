"""Calibration uncertainty propagated into the pose covariance (issue #23; docs/uncertainty.md).

The pose estimate minimises the weighted reprojection error in the real (distorted) image,
``sum_i r_i^T W_i r_i`` with ``r_i = uv_i - pi(x; c)`` (x: the pose, c: the intrinsics).  With the
detections fixed, an error dc in the intrinsics moves the minimiser by, to first order,

    dx = -(H^T W H)^-1 H^T W J_c dc,

H the 2m x 6 pose Jacobian and J_c the 2m x p Jacobian of the OpenCV pixel coordinates with respect
to the intrinsics at the fixed pose.  So an intrinsics covariance Sigma_c gives

    Sigma_cal = A J_c Sigma_c J_c^T A^T,   A = (H^T W H)^-1 H^T W.

The error dc is common to every point (fully correlated), so Sigma_cal does not shrink as 1/m with
more points the way the pixel-noise part (H^T W H)^-1 does.  Only the relative weights W matter
(Sigma_cal is invariant to scaling W).

Intrinsics, in the order of OpenCV's ``stdDeviationsIntrinsics`` (``cv2.calibrateCameraExtended``):
``fx fy cx cy k1 k2 p1 p2 k3 k4 k5 k6 s1 s2 s3 s4 tau_x tau_y``.  hullnav's camera has the first 12
(the skew K[0][1] is not a calibrated intrinsic in OpenCV and is held fixed); the thin-prism and tilt
terms must have zero uncertainty (they are not modelled).
"""

from __future__ import annotations

import numpy as np

from .errors import DegenerateGeometryError, InvalidInputError, TooFewPointsError, VisibilityError
from .model import Camera, Pose, _check, as_points, jacobian, real_array

#: OpenCV's intrinsics order (``stdDeviationsIntrinsics``, 18 values).
INTRINSICS = (
    "fx",
    "fy",
    "cx",
    "cy",
    "k1",
    "k2",
    "p1",
    "p2",
    "k3",
    "k4",
    "k5",
    "k6",
    "s1",
    "s2",
    "s3",
    "s4",
    "tau_x",
    "tau_y",
)
#: The intrinsics hullnav's camera model has (fx .. k6).
N_MODELLED = 12


def intrinsics_jacobian(camera: Camera, pose: Pose, points) -> np.ndarray:
    """Jacobian of the OpenCV pixel coordinates (u, v) with respect to the 12 modelled intrinsics.

    Analytic, at a fixed pose: u = f_x x_d + s y_d + c_x, v = f_y y_d + c_y with OpenCV's distortion
    (docs/model.md "Real cameras"); the columns are ``INTRINSICS[:12]`` (fx fy cx cy k1 k2 p1 p2 k3
    k4 k5 k6).  The skew is held fixed.

    Parameters
    ----------
    camera : Camera
        The camera.
    pose : Pose
        The target's pose in the camera frame.
    points : array_like, shape (m, 3) or (m, 2)
        Target-frame points, metres ((m, 2) means z = 0).

    Returns
    -------
    numpy.ndarray, shape (m, 2, 12)
        d(u, v) / d(intrinsics), pixels per unit of each intrinsic.

    Raises
    ------
    InvalidInputError
        A bad camera, pose or point array, or points that are not finite.
    VisibilityError
        Points behind the camera.
    """
    _check(camera, pose)
    pts = as_points(points)
    if not np.isfinite(pts).all():
        raise InvalidInputError("points must be finite (no NaN or inf)")
    s = pts @ np.asarray(pose.rotation).T + np.asarray(pose.position)
    if np.any(~(s[:, 2] > 0.0)):
        raise VisibilityError(f"points are behind the camera: {np.flatnonzero(~(s[:, 2] > 0.0))[:8].tolist()}")
    xn, yn = s[:, 0] / s[:, 2], s[:, 1] / s[:, 2]
    k1, k2, p1, p2, k3, k4, k5, k6 = (float(d) for d in camera.distortion)
    r2 = xn * xn + yn * yn
    r4, r6 = r2 * r2, r2 * r2 * r2
    a = 1.0 + k1 * r2 + k2 * r4 + k3 * r6
    b = 1.0 + k4 * r2 + k5 * r4 + k6 * r6
    f = a / b
    xd = xn * f + 2.0 * p1 * xn * yn + p2 * (r2 + 2.0 * xn * xn)
    yd = yn * f + p1 * (r2 + 2.0 * yn * yn) + 2.0 * p2 * xn * yn
    m = len(pts)
    # d(x_d, y_d) / d(k1 k2 p1 p2 k3 k4 k5 k6): (m, 2, 8)
    D = np.zeros((m, 2, 8))
    for j, rp in ((0, r2), (1, r4), (4, r6)):  # k1, k2, k3: df = r^p / b
        D[:, 0, j], D[:, 1, j] = xn * rp / b, yn * rp / b
    for j, rp in ((5, r2), (6, r4), (7, r6)):  # k4, k5, k6: df = -a r^p / b^2
        D[:, 0, j], D[:, 1, j] = -xn * a * rp / (b * b), -yn * a * rp / (b * b)
    D[:, 0, 2], D[:, 1, 2] = 2.0 * xn * yn, r2 + 2.0 * yn * yn  # p1
    D[:, 0, 3], D[:, 1, 3] = r2 + 2.0 * xn * xn, 2.0 * xn * yn  # p2
    J = np.zeros((m, 2, N_MODELLED))
    J[:, 0, 0] = xd  # fx
    J[:, 1, 1] = yd  # fy
    J[:, 0, 2] = 1.0  # cx
    J[:, 1, 3] = 1.0  # cy
    J[:, 0, 4:] = camera.fx * D[:, 0] + camera.skew * D[:, 1]
    J[:, 1, 4:] = camera.fy * D[:, 1]
    return J


def intrinsics_covariance(std_intrinsics) -> np.ndarray:
    """The 12 x 12 covariance of the modelled intrinsics from a std vector or a covariance matrix.

    Parameters
    ----------
    std_intrinsics : array_like, shape (p,), (p, 1) or (p, p), 4 <= p <= 18
        Standard deviations in OpenCV's order (``INTRINSICS``: fx fy cx cy k1 k2 p1 p2 k3 k4 k5 k6
        s1 s2 s3 s4 tau_x tau_y), e.g. the (18, 1) ``stdDeviationsIntrinsics`` of
        ``cv2.calibrateCameraExtended``, or a shorter vector (the missing trailing intrinsics are
        taken as exact); or a full symmetric positive semi-definite p x p covariance in that order.
        Entries of the unmodelled thin-prism and tilt terms (index 12 and up) must be zero.

    Returns
    -------
    numpy.ndarray, shape (12, 12)
        The covariance (diagonal for a std vector), in ``INTRINSICS[:12]`` order.

    Raises
    ------
    InvalidInputError
        A bad shape, values that are not finite, negative standard deviations, a covariance that is
        not symmetric positive semi-definite, or uncertainty on an unmodelled term.
    """
    a = real_array(std_intrinsics, "std_intrinsics")
    if a.ndim == 2 and a.shape[1] == 1 and a.shape[0] != 1:
        a = a[:, 0]
    if not np.isfinite(a).all():
        raise InvalidInputError("std_intrinsics must be finite (no NaN or inf)")
    n_all = len(INTRINSICS)
    if a.ndim == 1:
        p = a.shape[0]
        if not 4 <= p <= n_all:
            raise InvalidInputError(f"std_intrinsics: expected 4 to {n_all} standard deviations, got {p}")
        if np.any(a < 0.0):
            raise InvalidInputError(f"std_intrinsics: standard deviations must be >= 0, got {a.min()}")
        cov = np.diag(a * a)
    elif a.ndim == 2 and a.shape[0] == a.shape[1]:
        p = a.shape[0]
        if not 4 <= p <= n_all:
            raise InvalidInputError(f"std_intrinsics: a covariance must be p x p with 4 <= p <= {n_all}, got {a.shape}")
        scale = float(np.max(np.abs(a))) if a.size else 0.0
        if not np.allclose(a, a.T, rtol=1e-9, atol=1e-12 * scale):
            raise InvalidInputError("std_intrinsics: the covariance matrix is not symmetric")
        cov = 0.5 * (a + a.T)
        if scale > 0.0 and np.linalg.eigvalsh(cov).min() < -1e-9 * scale:
            raise InvalidInputError("std_intrinsics: the covariance matrix is not positive semi-definite")
    else:
        raise InvalidInputError(
            f"std_intrinsics: expected a vector of standard deviations (p,) or (p, 1), or a p x p covariance; got shape "
            f"{a.shape}"
        )
    if p > N_MODELLED and np.any(cov[N_MODELLED:, :] != 0.0):
        bad = [INTRINSICS[i] for i in range(N_MODELLED, p) if np.any(cov[i] != 0.0)]
        raise InvalidInputError(
            f"std_intrinsics: non-zero uncertainty on {', '.join(bad)}, which hullnav's camera does not model "
            "(thin-prism and tilt terms)"
        )
    out = np.zeros((N_MODELLED, N_MODELLED))
    q = min(p, N_MODELLED)
    out[:q, :q] = cov[:q, :q]
    return out


def _weights(sigma_px, point_cov, m: int) -> np.ndarray:
    """The (m, 2, 2) pixel weights W_i (inverse pixel covariances, up to a common scale)."""
    if point_cov is not None:
        if not (isinstance(sigma_px, (int, float)) and not isinstance(sigma_px, bool) and sigma_px == 1.0):
            raise InvalidInputError("give sigma_px or point_cov, not both")
        c = real_array(point_cov, "point_cov")
        if c.shape != (m, 2, 2):
            raise InvalidInputError(f"point_cov: expected shape ({m}, 2, 2), got {c.shape}")
        if not np.isfinite(c).all():
            raise InvalidInputError("point_cov must be finite (no NaN or inf)")
        if np.any(np.abs(c[:, 0, 1] - c[:, 1, 0]) > 1e-9 * np.abs(c).max(axis=(1, 2))):
            raise InvalidInputError("point_cov: every 2 x 2 covariance must be symmetric")
        det = c[:, 0, 0] * c[:, 1, 1] - c[:, 0, 1] * c[:, 1, 0]
        if np.any(c[:, 0, 0] <= 0.0) or np.any(det <= 0.0):
            i = int(np.flatnonzero((c[:, 0, 0] <= 0.0) | (det <= 0.0))[0])
            raise InvalidInputError(f"point_cov: every 2 x 2 covariance must be positive definite (index {i})")
        return np.linalg.inv(c)
    if isinstance(sigma_px, (bool, np.bool_, str, bytes, complex)):
        raise InvalidInputError(f"sigma_px must be a real number or an array, got {sigma_px!r}")
    if np.ndim(sigma_px) == 0:
        try:
            s = np.full(m, float(sigma_px))
        except (TypeError, ValueError):
            raise InvalidInputError(f"sigma_px must be a real number or an array, got {sigma_px!r}") from None
    else:
        s = real_array(sigma_px, "sigma_px")
    if s.shape != (m,):
        raise InvalidInputError(f"sigma_px: expected a number or one value per point, shape ({m},), got {s.shape}")
    if not np.all(np.isfinite(s) & (s > 0.0)):
        raise InvalidInputError("sigma_px: every value must be finite and > 0")
    return np.eye(2)[None] / (s * s)[:, None, None]


def calibration_covariance(
    camera: Camera,
    pose: Pose,
    points,
    std_intrinsics,
    *,
    sigma_px=1.0,
    point_cov=None,
    attitude: str = "euler",
    subset=None,
) -> np.ndarray:
    """The pose covariance caused by the intrinsic calibration's uncertainty (6 x 6).

    Sigma_cal = A J_c Sigma_c J_c^T A^T with A = (H^T W H)^-1 H^T W (H the pose Jacobian, W the
    pixel weights of the estimate, J_c the Jacobian of the OpenCV pixels with respect to the
    intrinsics, Sigma_c the intrinsics' covariance): the first-order spread of the least-squares
    pose over calibration errors, the detections held fixed.  The intrinsics error is common to all
    points, so this part does not shrink as 1/m.  Add it to the pixel-noise covariance
    (H^T W H)^-1 (``hullnav.dop(...).covariance``) for the total.  Derivation and Monte Carlo check:
    docs/uncertainty.md.

    Parameters
    ----------
    camera : Camera
        The calibrated camera (the intrinsics' mean).
    pose : Pose
        The pose to linearise at (the estimate).
    points : array_like, shape (m, 3) or (m, 2)
        Target-frame points, metres ((m, 2) means z = 0).
    std_intrinsics : array_like, shape (p,), (p, 1) or (p, p)
        The intrinsics' standard deviations in OpenCV's order (fx fy cx cy k1 k2 p1 p2 k3 k4 k5 k6
        s1 s2 s3 s4 tau_x tau_y; e.g. the (18, 1) ``stdDeviationsIntrinsics`` of
        ``cv2.calibrateCameraExtended``, or a shorter vector), or their full p x p covariance
        (see ``hullnav.core.calibration.intrinsics_covariance``).  Units: pixels for fx fy cx cy, none for the distortion.
    sigma_px : float or array_like, optional
        The estimate's pixel noise: a number, or one value per point (m,).  Only the relative
        weights matter.
    point_cov : array_like, shape (m, 2, 2), optional
        Per-point pixel covariances (px^2, SPD) instead of `sigma_px`: W_i = point_cov[i]^-1.
    attitude : {"euler", "rotvec"}, optional
        The attitude chart of the covariance (as :func:`hullnav.jacobian`).
    subset : array_like of int, shape (k,), optional
        The indices of the points the estimate uses (default: all).

    Returns
    -------
    numpy.ndarray, shape (6, 6)
        The covariance of (t_x, t_y, t_z, a1, a2, a3), m^2, m rad and rad^2.

    Raises
    ------
    InvalidInputError
        Bad shapes, values that are not finite, a bad `std_intrinsics`, `sigma_px`, `point_cov`,
        `subset` or `attitude`, both `sigma_px` and `point_cov`.
    TooFewPointsError
        Fewer than 3 points in the subset.
    VisibilityError
        Points behind the camera or outside the image.
    DegenerateGeometryError
        Geometry that cannot give a pose (singular information matrix); ``attitude="euler"`` at
        gimbal lock.
    """
    _check(camera, pose)
    pts = as_points(points)
    m = pts.shape[0]
    Sc = intrinsics_covariance(std_intrinsics)
    W = _weights(sigma_px, point_cov, m)
    if subset is not None:
        try:
            sub = np.asarray(subset)
            if sub.size == 0:
                sub = sub.astype(np.int64)
            if sub.dtype.kind not in "iu" or sub.ndim != 1:
                raise TypeError
        except (TypeError, ValueError):
            raise InvalidInputError("subset must be an integer array of shape (k,)") from None
        if np.any(sub < 0) or np.any(sub >= m):
            raise InvalidInputError(f"subset: indices must be in 0..{m - 1}")
        if len(np.unique(sub)) != len(sub):
            raise InvalidInputError("subset: indices must be distinct")
        pts, W = pts[sub], W[sub]
    if len(pts) < 3:
        raise TooFewPointsError(f"calibration_covariance needs at least 3 points, got {len(pts)}")
    H = jacobian(camera, pose, pts, attitude=attitude).reshape(-1, 6)  # (2k, 6)
    Jc = intrinsics_jacobian(camera, pose, pts).reshape(-1, N_MODELLED)  # (2k, 12)
    k = len(pts)
    Wb = np.zeros((2 * k, 2 * k))
    for i in range(k):
        Wb[2 * i : 2 * i + 2, 2 * i : 2 * i + 2] = W[i]
    scale = float(np.max(np.abs(W)))
    Wb /= scale  # only the relative weights matter
    info = H.T @ Wb @ H
    d = np.sqrt(np.diag(info))
    try:
        if not np.all(d > 0.0) or np.linalg.cond(info / np.outer(d, d)) > 1e14:
            raise np.linalg.LinAlgError
        A = np.linalg.solve(info, H.T @ Wb)  # (6, 2k)
    except np.linalg.LinAlgError:
        raise DegenerateGeometryError("the points' geometry cannot give a pose (H^T W H is singular)") from None
    B = A @ Jc
    out = B @ Sc @ B.T
    return 0.5 * (out + out.T)
