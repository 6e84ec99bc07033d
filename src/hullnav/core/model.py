"""The measurement model: camera, pose, projection, Jacobian and DOP (numpy in, numpy out).

All computation happens in the C++ core (``hullnav._core``); this module only normalises inputs.
Units: image coordinates in pixels from the principal point (``pixels="centered"``, the default) or
OpenCV pixels (``pixels="opencv"``), positions in metres, angles in
radians (``Pose.from_euler(..., degrees=True)`` takes degrees).  DOP is per pixel of image noise.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from .. import _core
from .errors import InvalidInputError, VisibilityError

Camera = _core.Camera
Pose = _core.Pose
Dop = _core.Dop
DopBatch = _core.DopBatch

ATTITUDES = {"euler": 0, "rotvec": 1}

#: Pixel conventions of image coordinates at every entry point (``pixels=``):
#: "centered": (x, y) = (u - cx, v - cy), pixels from the principal point (the paper's frame; for a
#: camera with distortion, of the real distorted image); "opencv": (u, v) from the image's top-left
#: corner as cv2 detectors return them (distorted, not undistorted by hand).
PIXELS = ("centered", "opencv")


def check_pixels(pixels) -> str:
    if pixels == "centered" or pixels == "opencv":
        return pixels
    raise InvalidInputError(f"pixels must be 'centered' or 'opencv', got {pixels!r}")


def to_centered(camera, xy: np.ndarray, pixels: str) -> np.ndarray:
    """Image points in ``pixels`` convention -> centred pixels (a new array for "opencv")."""
    if check_pixels(pixels) == "centered":
        return xy
    return np.ascontiguousarray(xy - np.array([camera.cx, camera.cy]))


def from_centered(camera, xy: np.ndarray, pixels: str) -> np.ndarray:
    """Centred pixels -> ``pixels`` convention."""
    if check_pixels(pixels) == "centered":
        return xy
    return xy + np.array([camera.cx, camera.cy])


#: Values of :attr:`Projection.status`.
VISIBLE, OUTSIDE_IMAGE, BEHIND_CAMERA, NOT_FINITE = 0, 1, 2, 3


#: The accepted image noise, px: sigma^2 and 1/sigma^2 stay far from overflow and underflow, so a
#: covariance is always finite and non-zero (docs/model.md).
SIGMA_MIN, SIGMA_MAX = 1e-6, 1e6


def real_array(values, name: str) -> np.ndarray:
    """The one conversion of numeric array input: a C-contiguous, native-byte-order float64 array.

    Any memory layout, byte order and real dtype (float, int) is converted; complex values (which
    NumPy would silently truncate to their real part), booleans, strings and objects are refused
    with an InvalidInputError naming ``name``."""
    if type(values) is np.ndarray:
        a = values
    else:
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("error")
                a = np.asarray(values)
        except (TypeError, ValueError, Warning) as exc:
            raise InvalidInputError(f"{name}: not a numeric array ({exc})") from None
    kind = a.dtype.kind
    if kind == "c":
        raise InvalidInputError(
            f"{name}: complex values are not accepted (dtype {a.dtype}); pass real coordinates (e.g. .real) explicitly"
        )
    if kind not in "fiu":
        raise InvalidInputError(f"{name}: expected real numbers, got an array of dtype {a.dtype}")
    if a.dtype.itemsize > 8:
        raise InvalidInputError(f"{name}: dtype {a.dtype} would lose precision as float64; convert it explicitly")
    return np.ascontiguousarray(a, dtype=np.float64)  # native byte order, C order


def as_points(points, name: str = "points") -> np.ndarray:
    """Target-frame points as a C-contiguous float64 (m, 3) array; (m, 2) means z = 0."""
    if (
        type(points) is np.ndarray
        and points.dtype == np.float64
        and points.ndim == 2
        and points.shape[1] == 3
        and points.flags.c_contiguous
    ):
        return points  # fast path (native float64 only: '>f8' != float64); finiteness is checked in the core
    a = real_array(points, name)
    if a.ndim != 2 or a.shape[1] not in (2, 3):
        raise InvalidInputError(f"{name}: expected shape (m, 3) or (m, 2), got {a.shape}")
    if a.shape[1] == 2:
        a = np.concatenate([a, np.zeros((a.shape[0], 1))], axis=1)
    return np.ascontiguousarray(a)


def _attitude(attitude: str) -> int:
    if attitude == "euler":
        return 0
    try:
        return ATTITUDES[attitude]
    except (KeyError, TypeError):
        raise InvalidInputError(f"attitude must be one of {sorted(ATTITUDES)}, got {attitude!r}") from None


def _check(camera, pose) -> None:
    if type(camera) is Camera and type(pose) is Pose:
        return
    if not isinstance(camera, Camera):
        raise InvalidInputError(f"camera must be a hullnav.Camera, got {type(camera).__name__}")
    if not isinstance(pose, Pose):
        raise InvalidInputError(f"pose must be a hullnav.Pose, got {type(pose).__name__}")


def _sigma(sigma_px, m: int):
    """(scalar, array-or-None) for the core; every value in [SIGMA_MIN, SIGMA_MAX] px."""
    if type(sigma_px) is float or np.ndim(sigma_px) == 0:
        if isinstance(sigma_px, (bool, np.bool_, complex, np.complexfloating, str, bytes)):
            raise InvalidInputError(f"sigma_px must be a real number or an array, got {sigma_px!r}")
        try:
            s = float(sigma_px)
        except (TypeError, ValueError):
            raise InvalidInputError(f"sigma_px must be a number or an array, got {sigma_px!r}") from None
        if not SIGMA_MIN <= s <= SIGMA_MAX:
            raise InvalidInputError(f"sigma_px must be finite and in [{SIGMA_MIN:g}, {SIGMA_MAX:g}] px, got {s}")
        return s, None
    a = real_array(sigma_px, "sigma_px")
    if a.shape != (m,):
        raise InvalidInputError(f"sigma_px: expected one value per point, shape ({m},), got {a.shape}")
    bad = ~((a >= SIGMA_MIN) & (a <= SIGMA_MAX))
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise InvalidInputError(
            f"sigma_px: every value must be finite and in [{SIGMA_MIN:g}, {SIGMA_MAX:g}] px, got {a[i]} at index {i}"
        )
    return 1.0, a


#: Accepted per-point covariances: both eigenvalues in [SIGMA_MIN^2, SIGMA_MAX^2] px^2, and the two
#: off-diagonal entries equal to this tolerance relative to sqrt(c00 c11) (the C++ point_cov_factor).
POINT_COV_SYM_TOL = 1e-9


def _sigma_is_default(sigma_px) -> bool:
    """True for the default scalar sigma_px (1 px): the only value point_cov may come with."""
    if isinstance(sigma_px, (bool, np.bool_)):
        return False
    return isinstance(sigma_px, (int, float, np.integer, np.floating)) and float(sigma_px) == 1.0


def point_cov_rows(point_cov, m: int, sigma_px=1.0):
    """Per-point 2x2 image covariances for the core, checked.

    Parameters
    ----------
    point_cov : array_like, shape (m, 2, 2) or (2, 2), or None
        px^2, in the image-point convention of the call (centred and OpenCV pixels differ by a
        translation only, so the same matrix serves both); one (2, 2) applies to every point.
    m : int
        The number of points.
    sigma_px : float or array_like, optional
        The call's ``sigma_px``: it must be the default 1.0 when ``point_cov`` is given (one noise
        model per call).

    Returns
    -------
    numpy.ndarray or None
        None for no covariances, else a C-contiguous float64 (m, 2, 2) array.

    Raises
    ------
    InvalidInputError
        Naming ``point_cov`` and the first bad point: a wrong shape or dtype (complex, bool,
        object, strings), values that are not finite, not symmetric (to :data:`POINT_COV_SYM_TOL`
        relative), not positive definite, an eigenvalue outside [SIGMA_MIN^2, SIGMA_MAX^2], or a
        non-default ``sigma_px`` beside it.
    """
    if point_cov is None:
        return None
    if not _sigma_is_default(sigma_px):
        raise InvalidInputError("point_cov: give sigma_px or point_cov, not both (leave sigma_px at its default 1.0)")
    c = real_array(point_cov, "point_cov")
    if c.shape == (2, 2):
        c = np.ascontiguousarray(np.broadcast_to(c, (m, 2, 2)))
    if c.shape != (m, 2, 2):
        raise InvalidInputError(f"point_cov: expected shape ({m}, 2, 2) or (2, 2), got {c.shape}")
    a, b, b2, d = c[:, 0, 0], c[:, 0, 1], c[:, 1, 0], c[:, 1, 1]
    with np.errstate(all="ignore"):
        finite = np.isfinite(c).all(axis=(1, 2))
        diag = finite & (a > 0) & (d > 0)
        sym = diag & (
            np.abs(b - b2) <= POINT_COV_SYM_TOL * np.sqrt(np.where(diag, a, 0)) * np.sqrt(np.where(diag, d, 0))
        )
        bs = 0.5 * (b + b2)
        det = a * d - bs * bs
        pd = sym & (det > 0) & np.isfinite(det)
        lmax = 0.5 * (a + d) + np.sqrt(0.25 * (a - d) ** 2 + bs * bs)
        lmin = det / lmax
        ok = pd & (lmin >= SIGMA_MIN**2) & (lmax <= SIGMA_MAX**2)
    if not ok.all():
        i = int(np.flatnonzero(~ok)[0])
        why = (
            "not finite"
            if not finite[i]
            else "not symmetric"
            if diag[i] and not sym[i]
            else "not positive definite"
            if not pd[i]
            else f"an eigenvalue outside [{SIGMA_MIN**2:g}, {SIGMA_MAX**2:g}] px^2"
        )
        raise InvalidInputError(f"point_cov: the covariance of point {i} is {why}: {c[i].tolist()}")
    return c


def covariance_to_undistorted(camera, xy: np.ndarray, point_cov: np.ndarray) -> np.ndarray:
    """Covariances of distorted image points as covariances of the undistorted pinhole pixels.

    C' = J C J^T with J = diag(f_x, f_y) d(x_n, y_n)/d(x, y) at each point
    (:meth:`Camera.undistortion_jacobian`, analytic): the covariance of (f_x x_n, f_y y_n).  Used
    where a computation runs on undistorted coordinates (the MSAC score of
    :func:`hullnav.reject_outliers`); the core's own residuals are in the distorted image and take
    the covariances as they are (docs/model.md).

    Parameters
    ----------
    camera : Camera
        The camera.
    xy : numpy.ndarray, shape (m, 2)
        The image points, centred pixels.
    point_cov : numpy.ndarray, shape (m, 2, 2)
        Their covariances, px^2.

    Returns
    -------
    numpy.ndarray, shape (m, 2, 2)
        The mapped covariances (``point_cov`` itself for a pinhole camera); NaN for a point outside
        the distortion model's invertible domain.
    """
    if camera.is_pinhole:
        return point_cov
    J = camera.undistortion_jacobian(np.ascontiguousarray(xy, dtype=np.float64))
    J = J * np.array([camera.fx, camera.fy])[None, :, None]
    return np.einsum("nij,njk,nlk->nil", J, point_cov, J)


@dataclass(frozen=True)
class Projection:
    """Image coordinates of target points and their visibility (returned by :func:`project`).

    Parameters
    ----------
    xy : numpy.ndarray, shape (m, 2)
        Image coordinates in the convention :func:`project` was asked for; rows of points behind
        the camera are NaN.
    status : numpy.ndarray of uint8, shape (m,)
        Per point: 0 visible, 1 outside the image, 2 behind the camera, 3 not finite.
    """

    xy: np.ndarray
    status: np.ndarray

    @property
    def visible(self) -> np.ndarray:
        """Boolean mask of points in front of the camera and inside the image."""
        return self.status == VISIBLE

    @property
    def in_front(self) -> np.ndarray:
        """Boolean mask of points in front of the camera (inside the image or not)."""
        return (self.status == VISIBLE) | (self.status == OUTSIDE_IMAGE)

    @property
    def visible_indices(self) -> np.ndarray:
        """Indices (int64) of the visible points."""
        return np.flatnonzero(self.visible).astype(np.int64)

    @property
    def n_visible(self) -> int:
        """Number of visible points."""
        return int(np.count_nonzero(self.visible))

    def __len__(self) -> int:
        return len(self.xy)


def project(camera: Camera, pose: Pose, points, *, pixels: str = "centered") -> Projection:
    """Project target-frame points to the image, through the camera's skew and distortion.

    Depends only on the rotation (no attitude chart: works at theta = +-90 deg).

    Parameters
    ----------
    camera : Camera
        The camera.
    pose : Pose
        The target's pose in the camera frame.
    points : array_like, shape (m, 3) or (m, 2)
        Target-frame points, metres ((m, 2) means z = 0).
    pixels : {"centered", "opencv"}, optional
        "centered": pixels from the principal point; "opencv": pixels from the image's top-left
        corner (as cv2 detectors return them).

    Returns
    -------
    Projection
        ``xy`` (m, 2) and the per-point visibility ``status``.

    Raises
    ------
    InvalidInputError
        A bad camera, pose, point array or `pixels`.
    """
    _check(camera, pose)
    check_pixels(pixels)
    pts = as_points(points)
    xy, status = _core.project(camera, pose, pts)
    return Projection(xy=from_centered(camera, xy, pixels), status=status)


def jacobian(camera: Camera, pose: Pose, points, *, attitude: str = "euler", only_visible: bool = False) -> np.ndarray:
    """Analytic Jacobian of the image coordinates with respect to (t_x, t_y, t_z, a1, a2, a3).

    Parameters
    ----------
    camera : Camera
        The camera.
    pose : Pose
        The target's pose in the camera frame.
    points : array_like, shape (m, 3) or (m, 2)
        Target-frame points, metres ((m, 2) means z = 0).
    attitude : {"euler", "rotvec"}, optional
        The attitude coordinates a: the paper's Euler angles (phi, theta, psi) in radians, or a
        small rotation vector in the camera frame.
    only_visible : bool, optional
        Return the rows of the visible points only, instead of raising for points outside the
        image.

    Returns
    -------
    numpy.ndarray, shape (m, 2, 6)
        The derivatives d(x, y) / d(t, a) per point, pixels per metre and per radian.

    Raises
    ------
    VisibilityError
        Points behind the camera; points outside the image unless `only_visible`.
    InvalidInputError
        Points that are not finite, or a bad camera, pose or `attitude`.
    DegenerateGeometryError
        ``attitude="euler"`` at gimbal lock (theta = +-90 deg).
    """
    _check(camera, pose)
    pts = as_points(points)
    H, _, status = _core.linearise(camera, pose, pts, _attitude(attitude))
    if np.any(status == NOT_FINITE):
        raise InvalidInputError(f"points are not finite at {np.flatnonzero(status == NOT_FINITE)[:8].tolist()}")
    if np.any(status == BEHIND_CAMERA):
        raise VisibilityError(f"points are behind the camera: {np.flatnonzero(status == BEHIND_CAMERA)[:8].tolist()}")
    if only_visible:
        return H[status == VISIBLE]
    if np.any(status == OUTSIDE_IMAGE):
        raise VisibilityError(
            f"points are outside the image: {np.flatnonzero(status == OUTSIDE_IMAGE)[:8].tolist()}"
            " (pass only_visible=True to leave them out)"
        )
    return H


def dop(
    camera: Camera,
    pose: Pose,
    points,
    subset=None,
    sigma_px=1.0,
    *,
    attitude: str = "euler",
    only_visible: bool = False,
    errors: str = "raise",
    point_cov=None,
):
    """Dilution of precision of a point set, or of a batch of subsets.

    Parameters
    ----------
    camera : Camera
        The camera.
    pose : Pose
        The target's pose in the camera frame.
    points : array_like, shape (m, 3) or (m, 2)
        Target-frame points, metres ((m, 2) means z = 0).
    subset : array_like of int, shape (k,) or (B, k), optional
        None (all points), the indices of one subset, or a batch of B subsets.
    sigma_px : float or array_like, optional
        Image noise, px: a scalar (the DOP does not depend on it; the covariance is sigma^2 G), or
        one value per point (shape (m,)), which gives the weighted DOP (G = (H^T W H)^-1,
        W = diag(1/sigma_i^2)).
    attitude : {"euler", "rotvec"}, optional
        The attitude chart of the covariance (as :func:`jacobian`).
    only_visible : bool, optional
        Leave points outside the image out instead of raising (one subset or all points).
    errors : {"raise", "mask"}, optional
        For a batch: raise for a row whose geometry cannot give a pose, or mark it invalid
        (``.valid``) and leave it NaN.
    point_cov : array_like, shape (m, 2, 2) or (2, 2), optional
        Per-point image covariances, px^2 (instead of a per-point `sigma_px`, which must then stay
        at its default): the weighted DOP with W = blockdiag(C_i^-1), G = (H^T W H)^-1 = the
        covariance; ``point_cov = sigma^2 I`` gives the DOP of ``sigma_px = sigma`` per point
        (docs/model.md, "Per-point image covariances").

    Returns
    -------
    Dop or DopBatch
        A :class:`Dop` (``pdop``, ``adop``, ``gdop``, ``covariance``, ...) for one point set; a
        :class:`DopBatch` with arrays ``pdop``, ``adop``, ``gdop`` (B,) and ``covariance``
        (B, 6, 6) for a (B, k) `subset`.

    Raises
    ------
    TooFewPointsError
        Fewer than 4 usable points.
    VisibilityError
        Points behind the camera, or outside the image unless `only_visible`.
    DegenerateGeometryError
        Geometry that cannot give a pose (singular information matrix).
    InvalidInputError
        Bad shapes, indices, `sigma_px`, `point_cov`, `attitude` or `errors`.
    """
    _check(camera, pose)
    pts = as_points(points)
    sigma, sigmas = _sigma(sigma_px, pts.shape[0])
    cov = point_cov_rows(point_cov, pts.shape[0], sigma_px)
    att = _attitude(attitude)
    if subset is None:
        return _core.dop(camera, pose, pts, None, sigma, sigmas, att, only_visible, cov)
    try:
        sub = np.asarray(subset)
        if sub.size == 0:
            sub = sub.astype(np.int64)
        if sub.dtype.kind not in "iu":
            raise TypeError
        sub = np.ascontiguousarray(sub, dtype=np.int64)
    except (TypeError, ValueError):
        raise InvalidInputError("subset must be an integer array of shape (k,) or (B, k)") from None
    if sub.ndim == 1:
        return _core.dop(camera, pose, pts, sub, sigma, sigmas, att, only_visible, cov)
    if sub.ndim == 2:
        if errors not in ("raise", "mask"):
            raise InvalidInputError(f"errors must be 'raise' or 'mask', got {errors!r}")
        return _core.dop_batch(camera, pose, pts, sub, sigma, sigmas, att, errors == "mask", cov)
    raise InvalidInputError(f"subset must have shape (k,) or (B, k), got {sub.shape}")
