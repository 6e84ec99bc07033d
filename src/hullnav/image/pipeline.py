"""From measured correspondences to a pose: outlier rejection, selection, estimation.

:func:`hullnav.select` projects the target points at a known pose, which is what a study of the
geometry needs.  A real system knows only the *measured* image coordinates of the matched features
and their target-frame coordinates.  This module selects from those:

* :func:`select_from_image` computes the convex hull (and every other geometric method) on the
  measured image points, and linearises the DOP-aware methods (``exchange``, ``greedy``,
  ``optimal``, ...) at an estimated pose (``pose=``, e.g. the consensus pose or a tracking filter's
  prediction; estimated from the candidate points when not given).
* :func:`pose_from_image` is the whole chain: :func:`hullnav.reject_outliers` (RANSAC/MSAC), then
  :func:`select_from_image` among the inliers, then :func:`hullnav.estimate_pose` from the
  selected points only.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from .. import _core
from ..core.errors import InvalidInputError, TooFewPointsError
from ..core.estimate import PoseEstimate, estimate_pose
from ..core.model import Camera, Pose, point_cov_rows
from ..core.select import Selection, _set, _settings, min_points, sigma_rows
from .robust import Consensus, _check_inputs, _domain_mask, _domain_note, reject_outliers

#: The keys ``pose_from_image(ransac=...)`` passes on to :func:`hullnav.reject_outliers`
#: (``threshold_px``, ``seed``, ``pixels`` and ``point_cov`` are pose_from_image's own arguments).
RANSAC_KEYS = (
    "model",
    "confidence",
    "min_iterations",
    "max_iterations",
    "refine",
    "min_inliers",
    "batch",
    "lo_iterations",
    "time_limit",
)

#: Default hull tolerance on *measured* image points (px): see docs/cameras.md.  Sub-pixel corner
#: detectors have sigma ~0.05-0.3 px, and lens distortion bows a straight target edge by pixels;
#: 1 px drops the nearly collinear edge points that noise turns into hull vertices while keeping
#: every corner of a target that spans more than a few pixels.
MEASURED_HULL_TOL_PX = 1.0


def _hull_coordinates(camera: Camera, xy: np.ndarray) -> np.ndarray:
    """Measured centred pixels -> the coordinates the hull is taken in: the same for a pinhole
    camera; for a camera with distortion the undistorted (pinhole-equivalent) centred pixels, where
    the target's straight edges are straight again (barrel distortion bows the edge of a chessboard
    by several pixels, which no small tolerance absorbs)."""
    if camera.is_pinhole:
        return xy
    n = camera.undistort_points(xy)
    if not np.isfinite(n).all():
        raise InvalidInputError("image_xy: some points lie outside the camera's invertible distortion domain")
    return np.ascontiguousarray(np.c_[camera.fx * n[:, 0] + camera.skew * n[:, 1], camera.fy * n[:, 1]])


def _hull_coordinates_valid(camera: Camera, xy: np.ndarray, u: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """:func:`_hull_coordinates` from precomputed normalised coordinates ``u``; rows of points
    outside the distortion domain (never candidates) are set to 0."""
    if camera.is_pinhole:
        return xy
    n = np.where(valid[:, None], u, 0.0)
    return np.ascontiguousarray(np.c_[camera.fx * n[:, 0] + camera.skew * n[:, 1], camera.fy * n[:, 1]])


def _check_ransac(ransac) -> dict:
    """``pose_from_image``'s ``ransac=``: None or a dict of ``RANSAC_KEYS`` (values are checked
    by :func:`reject_outliers`)."""
    if ransac is None:
        return {}
    if not isinstance(ransac, dict):
        raise InvalidInputError(
            f"ransac must be a dict of reject_outliers options or None, got {type(ransac).__name__}"
        )
    for key in ransac:
        if key in ("threshold_px", "seed", "pixels", "point_cov"):
            raise InvalidInputError(f"ransac: give {key!r} as pose_from_image's own argument, not in ransac")
        if key not in RANSAC_KEYS:
            raise InvalidInputError(f"ransac: unknown option {key!r} (known: {', '.join(RANSAC_KEYS)})")
    return dict(ransac)


def _candidates(inliers, m: int) -> np.ndarray:
    if inliers is None:
        return np.arange(m, dtype=np.int64)
    if isinstance(inliers, Consensus):
        inliers = inliers.mask
    a = np.asarray(inliers)
    if a.dtype == bool:
        if a.shape != (m,):
            raise InvalidInputError(f"inliers: a boolean mask must have shape ({m},), got {a.shape}")
        return np.flatnonzero(a).astype(np.int64)
    if a.dtype.kind not in "iu" or a.ndim != 1:
        raise InvalidInputError("inliers must be a boolean mask, an index array or a Consensus")
    if a.size and (a.min() < 0 or a.max() >= m):
        raise InvalidInputError(f"inliers: index out of range for {m} correspondences")
    if len(np.unique(a)) != len(a):
        raise InvalidInputError("inliers: duplicate index")
    return a.astype(np.int64)


def select_from_image(
    camera: Camera,
    points,
    image_xy,
    method="hull",
    k: int | None = None,
    criterion="pdop",
    *,
    pose: Pose | None = None,
    inliers=None,
    sigma_px=1.0,
    pixels: str = "centered",
    clamp_k: bool = True,
    hull_tol_px: float | None = MEASURED_HULL_TOL_PX,
    point_cov=None,
    **options,
) -> Selection:
    """Select k of the measured correspondences with ``method`` (one call into the C++ engine).

    The hull-based methods work on the measured image points; the Jacobian rows (for the DOP-aware
    methods and for the reported DOP) are evaluated at ``pose``, or, when it is None, at the pose
    estimated from the candidates.  Candidates that this pose puts behind the camera are dropped.

    Parameters
    ----------
    camera : Camera
    points : (m, 3) array_like
        Target-frame points, metres.
    image_xy : (m, 2) array_like
        Their *measured* image coordinates (``pixels``: "centered", px from the principal point, or
        "opencv", raw cv2 detections).
    method, k, criterion
        As for :func:`hullnav.select`.
    pose : Pose or None
        Where to linearise (e.g. the consensus pose or a tracking filter's prediction); None: the
        pose estimated from the candidates.
    inliers : bool mask, index array, Consensus or None
        Restricts the candidates; None means all of them.
    sigma_px : float or (m,) array_like
        Image noise (px).
    clamp_k : bool
        Default True, unlike :func:`hullnav.select`: a k above the candidates takes them all (the
        number of inliers is not known in advance); False makes it an error.
    hull_tol_px : float or None
        Default :data:`MEASURED_HULL_TOL_PX` (1 px), unlike :func:`hullnav.select`'s 0: the hull drops
        vertices within this distance of the line through their neighbours, so noisy detections of
        a straight edge do not all become hull vertices (docs/cameras.md); 0 gives the strict exact
        hull, None the 1 px default.  With a distorted camera the hull is taken in the undistorted
        image (straight edges stay straight); the DOP is the distorted image's.
    point_cov : (m, 2, 2) or (2, 2) array_like, optional
        Per-point covariances of ``image_xy`` as given, px^2 (the raw detections' for
        ``pixels="opencv"``; the core's residuals are in the distorted image, so they apply as
        they are), instead of a per-point ``sigma_px``: as :func:`hullnav.select`'s ``point_cov``.
    **options
        :func:`hullnav.select`'s options (the fields of :class:`hullnav.SelectSettings`).

    Candidates outside the camera's invertible distortion domain (pixels ``undistort_points``
    cannot invert) are dropped as outliers; only too few remaining candidates refuse the call.

    Returns
    -------
    Selection
        ``indices`` index the input rows, the DOP is evaluated at the linearisation pose, and
        ``extra["n_candidates"]`` counts the candidates (``extra["n_outside_domain"]`` the
        candidates dropped as outside the distortion domain, when any were).

    Raises
    ------
    InvalidInputError
        A bad argument (named).
    TooFewPointsError
        Fewer candidates (inside the distortion domain) than a pose needs.
    """
    if pose is not None and not isinstance(pose, Pose):
        raise InvalidInputError(f"pose must be a hullnav.Pose or None, got {type(pose).__name__}")
    pts, xy = _check_inputs(camera, points, image_xy, pixels)
    m = len(pts)
    cand = _candidates(inliers, m)
    s = _settings(method, k, criterion, options, "select_from_image")
    _set(s, "clamp_k", clamp_k)
    _set(s, "hull_tol_px", MEASURED_HULL_TOL_PX if hull_tol_px is None else hull_tol_px)
    s.check()
    cov = point_cov_rows(point_cov, m, sigma_px)
    sig = sigma_rows(sigma_px, m) if cov is None else None
    need = min_points(bool(np.all(pts[:, 2] == 0.0)))
    # Candidates outside the camera's invertible distortion domain are outliers, not errors.
    valid, u = _domain_mask(camera, xy, cov)
    n_out = int(np.count_nonzero(~valid[cand]))
    if n_out:
        cand = cand[valid[cand]]
    if len(cand) < need:
        raise TooFewPointsError(
            f"need at least {need} candidate correspondences, got {len(cand)} of {m}{_domain_note(n_out)}"
        )
    if pose is None:
        pc = None if cov is None else cov[cand]
        pose = estimate_pose(camera, pts[cand], xy[cand], sigma_px=1.0, warn=False, point_cov=pc).pose
    hxy = _hull_coordinates_valid(camera, xy, u, valid)
    if cov is None:
        sel = _core.select(camera, pose, pts, s, sig, image_xy=hxy, candidates=cand)
    else:
        sel = _core.select(camera, pose, pts, s, None, image_xy=hxy, candidates=cand, point_cov=cov)
    sel.extra["n_candidates"] = int(len(cand))
    if n_out:
        sel.extra["n_outside_domain"] = n_out
    return sel


@dataclass(frozen=True)
class ImagePose:
    """The result of :func:`pose_from_image`."""

    pose: Pose  # estimated from the selected correspondences
    estimate: PoseEstimate  # .covariance, .reprojection_rms, ...
    selection: Selection  # indices into the input correspondences
    consensus: Consensus | None  # None when robust=False
    linearised_at: Pose  # the pose the selection was linearised at
    seconds: dict = field(default_factory=dict)  # "reject", "select", "estimate", "total"

    @property
    def inlier_mask(self) -> np.ndarray:
        if self.consensus is None:
            return np.ones(self.selection.n_points, bool)
        return self.consensus.mask


def pose_from_image(
    camera: Camera,
    points,
    image_xy,
    method: str = "hull",
    k: int | None = None,
    criterion: str = "pdop",
    *,
    robust: bool = True,
    initial: Pose | None = None,
    sigma_px=1.0,
    threshold_px: float = 3.0,
    seed: int = 0,
    ransac: dict | None = None,
    pixels: str = "centered",
    point_cov=None,
    **options,
) -> ImagePose:
    """The whole chain from measured correspondences to a pose.

    1. ``robust=True``: :func:`reject_outliers` (``threshold_px``, ``seed`` and the keyword
       arguments in ``ransac``); the consensus pose is where the selection is linearised unless
       ``initial`` (a prior, e.g. a tracking filter's prediction) is given.
    2. :func:`select_from_image` among the inliers (all correspondences when ``robust=False``).
    3. :func:`estimate_pose` from the selected correspondences only, started from the pose the
       selection was linearised at (``initial``, else the consensus pose).  Starting there rather
       than cold matters on planar targets: a small, DOP-optimal subset can make the two branches of
       the planar two-fold ambiguity almost equally good, and a cold start then picks the wrong one
       (docs/pipeline.md).  ``robust=False`` without ``initial`` starts cold.

    ``pixels="opencv"`` takes raw cv2 detections (u, v from the top-left corner, distorted).
    The result's ``estimate.fit_ok`` is False (and ``.ok`` too) when the reprojection RMS is far
    above ``sigma_px``.

    Parameters
    ----------
    camera : Camera
        The camera the points were measured with.
    points : (m, 3) array_like
        Target-frame points of the correspondences, metres.
    image_xy : (m, 2) array_like
        Their measured image points, in the convention ``pixels`` names.
    method, k, criterion
        The selection among the inliers, as in :func:`select_from_image`.
    robust : bool
        Reject outliers first (:func:`reject_outliers`).
    initial : Pose, optional
        A prior pose: the selection is linearised there and the estimate starts there.
    sigma_px : float or (m,) array_like
        Image noise, pixels.
    threshold_px, seed, ransac
        Outlier rejection: its inlier threshold, seed and further keyword arguments (a dict with
        keys among ``hullnav.image.pipeline.RANSAC_KEYS``; an unknown key, or one of this function's own arguments,
        raises :class:`InvalidInputError` naming it, even with ``robust=False``).
    pixels : {"centered", "opencv"}
        The convention of ``image_xy``.
    point_cov : (m, 2, 2) or (2, 2) array_like, optional
        Per-point image covariances, px^2, of ``image_xy`` as given, instead of a per-point
        ``sigma_px``: the outlier test becomes ``r^T C^-1 r < threshold_px**2``
        (:func:`reject_outliers`), and the selection and the estimate use W = blockdiag(C_i^-1).
    **options
        Selection options, as in :func:`select_from_image`.

    Points outside the camera's invertible distortion domain are outliers, not errors: False in
    the consensus mask, never candidates, never in the estimate; only too few remaining points
    refuse the call (:class:`TooFewPointsError`, saying how many were outside).

    Returns
    -------
    ImagePose
        The consensus, the selection, the estimate and the time each step took.

    Raises
    ------
    InvalidInputError
        A bad argument (named), including an unknown ``ransac`` option.
    TooFewPointsError
        Too few correspondences, or too few inside the distortion domain.
    """
    t0 = time.perf_counter()
    pts, xy = _check_inputs(camera, points, image_xy, pixels)
    cov = point_cov_rows(point_cov, len(pts), sigma_px)
    ransac = _check_ransac(ransac)
    extra = {} if cov is None else {"point_cov": cov}
    cons = None
    if robust:
        cons = reject_outliers(camera, pts, xy, threshold_px=threshold_px, seed=seed, **extra, **ransac)
    t1 = time.perf_counter()
    lin = initial if initial is not None else (cons.pose if cons is not None else None)
    if lin is None:
        # Only points inside the distortion domain (the consensus mask already excludes the rest).
        mk = _domain_mask(camera, xy, cov)[0] if cons is None else cons.mask
        need = min_points(bool(np.all(pts[:, 2] == 0.0)))
        n_out = int(len(mk) - np.count_nonzero(mk)) if cons is None else 0
        if n_out and np.count_nonzero(mk) < need:
            raise TooFewPointsError(
                f"need at least {need} correspondences, got {int(np.count_nonzero(mk))} of {len(pts)}"
                f"{_domain_note(n_out)}"
            )
        lin_kw = {} if cov is None else {"point_cov": cov[mk]}
        lin = estimate_pose(camera, pts[mk], xy[mk], warn=False, **lin_kw).pose
    sel = select_from_image(
        camera, pts, xy, method, k, criterion, pose=lin, inliers=cons, sigma_px=sigma_px, **extra, **options
    )
    t2 = time.perf_counter()
    idx = sel.indices
    sig = sigma_px if np.ndim(sigma_px) == 0 else np.asarray(sigma_px)[idx]
    start = initial if initial is not None else (cons.pose if cons is not None else None)
    est_kw = {} if cov is None else {"point_cov": cov[idx]}
    est = estimate_pose(camera, pts[idx], xy[idx], initial=start, sigma_px=sig, **est_kw)
    if not est.fit_ok:
        import warnings

        from ..core.estimate import PoorFitWarning

        warnings.warn(PoorFitWarning(est.warning), stacklevel=2)
    t3 = time.perf_counter()
    return ImagePose(
        pose=est.pose,
        estimate=est,
        selection=sel,
        consensus=cons,
        linearised_at=lin,
        seconds={"reject": t1 - t0, "select": t2 - t1, "estimate": t3 - t2, "total": t3 - t0},
    )
