"""Outlier rejection for feature correspondences: the core's P3P LO-MSAC (``cpp/include/hullnav/ransac.hpp``).

Feature matchers produce mismatches, and the convex hull picks the extreme image points first, which
is exactly where mismatches tend to sit.  :func:`reject_outliers` finds the correspondences that
agree with one pose before anything is selected.  The work is one call of the C++ core
(``hullnav::reject_outliers``, the same function flight code calls; docs/pipeline.md):

1. **Hypotheses** from minimal samples of three points drawn by the core's own generator
   (splitmix64 from ``seed``, Lemire's unbiased integers: the same samples on every platform), each
   solved by P3P (Lambda Twist, ``cpp/include/hullnav/p3p.hpp``; planar and general targets alike).
2. **Scoring**: MSAC, the truncated quadratic cost sum(min(r^2, T^2)) over all correspondences, with
   r the reprojection residual in undistorted pixels and T = ``threshold_px``.  With per-point
   covariances (``point_cov``) r^2 is the Mahalanobis residual r^T C'^-1 r (so T is in standard
   deviations; T = 3 keeps 98.9 % of Gaussian inliers, the chi^2_2 quantile), C' = J C J^T the
   covariance mapped to undistorted pixels (:func:`hullnav.core.model.covariance_to_undistorted`).
   A partial sum above the best cost stops the scoring of a hypothesis (exact).
3. **Local optimisation** (LO-MSAC): every new best hypothesis is refined by the core's
   Levenberg-Marquardt on its inliers (``lo_iterations``) and kept when it scores better.  The
   number of iterations adapts to the inlier ratio (``confidence``), between ``min_iterations`` and
   ``max_iterations``; ``time_limit`` bounds the whole call.
4. **Consensus**: the pose is refined on the inliers (the real, distorted projection model), every
   correspondence is re-classified by its residual in the image, and this repeats until the inlier
   set stops changing (at most ``refine`` rounds).

``hullnav.image.robust.reject_outliers_reference`` is the earlier NumPy implementation (a 4-point homography or a
6-point DLT, vectorised MSAC): kept as a clearly named reference for tests and comparisons, reached
from :func:`reject_outliers` only with ``model="homography"`` or ``model="dlt"``.  Degenerate input
raises a :class:`HullnavError`; fewer consistent correspondences than a pose needs raises
:class:`TooFewPointsError`.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from .. import _core
from ..core.errors import DegenerateGeometryError, HullnavError, InvalidInputError, TooFewPointsError
from ..core.estimate import check_correspondences, estimate_pose
from ..core.model import Camera, Pose, covariance_to_undistorted, point_cov_rows, project

# Limits (docs/pipeline.md): hypotheses drawn, refinement rounds, and one batch's sample matrix.
MAX_HYPOTHESES = 10_000_000
MAX_BATCH = 65_536
MAX_REFINE = 1000
MAX_SAMPLE_CELLS = 1 << 25  # batch x correspondences (one float64 key each, plus the argsort)


def _real(v, name: str) -> float:
    if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, float, np.integer, np.floating)):
        raise InvalidInputError(f"{name} must be a real number, got {v!r}")
    return float(v)


_SEED_TAG = 0x52414E53  # "RANS": separates this generator's stream from other uses of the same seed


@dataclass(frozen=True)
class Consensus:
    """The result of :func:`reject_outliers`."""

    mask: np.ndarray  # (m,) bool: True for inliers
    pose: Pose | None  # pose estimated from the inliers (None if refine=0)
    model: str  # "p3p" (the core), or the reference's "homography" / "dlt"
    iterations: int  # hypotheses drawn
    threshold_px: float
    rms_px: float  # RMS reprojection residual of the inliers (per coordinate) under ``pose``, or
    # under the consensus hypothesis when no pose was refined (refine=0)
    seconds: float
    lo_runs: int = 0  # local optimisations run (the core)
    n_outside_domain: int = 0  # measured points outside the camera's invertible distortion domain
    status: str = "ok"  # "ok", or "time_limit" (the time limit stopped the search; the result is valid)

    @property
    def inliers(self) -> np.ndarray:
        return np.flatnonzero(self.mask).astype(np.int64)

    @property
    def outliers(self) -> np.ndarray:
        return np.flatnonzero(~self.mask).astype(np.int64)

    @property
    def n_inliers(self) -> int:
        return int(np.count_nonzero(self.mask))

    def as_dict(self) -> dict:
        return {
            "n_points": int(len(self.mask)),
            "n_inliers": self.n_inliers,
            "model": self.model,
            "iterations": self.iterations,
            "threshold_px": self.threshold_px,
            "rms_px": self.rms_px,
            "seconds": self.seconds,
            "lo_runs": self.lo_runs,
            "n_outside_domain": self.n_outside_domain,
            "status": self.status,
        }


_check_inputs = check_correspondences


def _domain_mask(camera: Camera, xy: np.ndarray, cov: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Which measured points lie inside the camera's invertible distortion domain.

    Returns ``(valid, u)``: ``valid`` (m,) bool, False for a pixel that ``camera.undistort_points``
    cannot invert (NaN/inf: beyond the fold of the radial map, or past the rational model's pole)
    and, with covariances, for one whose covariance does not map to a finite, invertible covariance
    of the undistorted pixels; ``u`` (m, 2) the normalised (undistorted) coordinates, rows of
    invalid points NaN.  A pinhole camera has no such points.  The image functions treat invalid
    points as outliers (docs/pipeline.md); :func:`hullnav.estimate_pose` still refuses them.
    """
    if camera.is_pinhole:
        return np.ones(len(xy), bool), xy / np.array([camera.fx, camera.fy])
    with np.errstate(all="ignore"):
        u = np.asarray(camera.undistort_points(xy), dtype=np.float64)
        valid = np.isfinite(u).all(axis=1)
        if cov is not None and valid.any():
            cu = np.full((len(xy), 2, 2), np.nan)
            cu[valid] = covariance_to_undistorted(camera, xy[valid], cov[valid])
            det = cu[:, 0, 0] * cu[:, 1, 1] - cu[:, 0, 1] * cu[:, 1, 0]
            valid &= np.isfinite(cu).all(axis=(1, 2)) & np.isfinite(det) & (det > 0)
    u = np.where(valid[:, None], u, np.nan)
    return valid, u


def _domain_note(n_out: int) -> str:
    return "" if n_out == 0 else f"; {n_out} outside the camera's invertible distortion domain (dropped as outliers)"


def _tri_area(a, b, c):
    return np.abs((b[..., 0] - a[..., 0]) * (c[..., 1] - a[..., 1]) - (b[..., 1] - a[..., 1]) * (c[..., 0] - a[..., 0]))


def _homographies(X, u):
    """Batch 4-point DLT. X, u: (B, 4, 2) plane and normalised image points -> (B, 3, 3)."""
    B = X.shape[0]
    A = np.zeros((B, 8, 9))
    x, y = X[..., 0], X[..., 1]
    up, vp = u[..., 0], u[..., 1]
    A[:, 0::2, 0], A[:, 0::2, 1], A[:, 0::2, 2] = x, y, 1.0
    A[:, 0::2, 6], A[:, 0::2, 7], A[:, 0::2, 8] = -up * x, -up * y, -up
    A[:, 1::2, 3], A[:, 1::2, 4], A[:, 1::2, 5] = x, y, 1.0
    A[:, 1::2, 6], A[:, 1::2, 7], A[:, 1::2, 8] = -vp * x, -vp * y, -vp
    _, s, vt = np.linalg.svd(A)
    ok = s[:, -1] > 1e-10 * s[:, 0]  # rank 8 (the 9th singular value is exactly zero for a 8x9 matrix)
    return vt[:, -1, :].reshape(B, 3, 3), ok


def _projections(X, u):
    """Batch 6-point DLT. X: (B, 6, 3), u: (B, 6, 2) -> (B, 3, 4) projection matrices."""
    B = X.shape[0]
    Xh = np.concatenate([X, np.ones(X.shape[:2] + (1,))], axis=2)
    A = np.zeros((B, 12, 12))
    A[:, 0::2, 0:4] = Xh
    A[:, 0::2, 8:12] = -u[..., 0:1] * Xh
    A[:, 1::2, 4:8] = Xh
    A[:, 1::2, 8:12] = -u[..., 1:2] * Xh
    _, s, vt = np.linalg.svd(A)
    ok = s[:, -2] > 1e-8 * s[:, 0]  # a unique null vector: the sample is not degenerate
    return vt[:, -1, :].reshape(B, 3, 4), ok


def _mahalanobis(ex, ey, cinv):
    """r^T C^-1 r for residual components ex, ey (..., m) and inverse covariances cinv (m, 2, 2)."""
    return ex * ex * cinv[:, 0, 0] + ex * ey * (cinv[:, 0, 1] + cinv[:, 1, 0]) + ey * ey * cinv[:, 1, 1]


def _check_settings(threshold_px, confidence, min_iterations, max_iterations, batch, refine, seed, min_inliers):
    """The options shared by :func:`reject_outliers` and its reference; returns (threshold, confidence)."""
    threshold_px = _real(threshold_px, "threshold_px")
    if not (math.isfinite(threshold_px) and threshold_px > 0):
        raise InvalidInputError(f"threshold_px must be finite and > 0, got {threshold_px}")
    confidence = _real(confidence, "confidence")
    if not (0.0 < confidence < 1.0):
        raise InvalidInputError(f"confidence must be in (0, 1), got {confidence}")
    for name, v, lo, hi in (
        ("min_iterations", min_iterations, 1, MAX_HYPOTHESES),
        ("max_iterations", max_iterations, 1, MAX_HYPOTHESES),
        ("batch", batch, 1, MAX_BATCH),
        ("refine", refine, 0, MAX_REFINE),
        ("seed", seed, 0, 2**63 - 1),
    ):
        if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, np.integer)) or not lo <= v <= hi:
            raise InvalidInputError(f"{name} must be an integer in {lo}..{hi}, got {v!r}")
    if min_inliers is not None and (
        isinstance(min_inliers, (bool, np.bool_)) or not isinstance(min_inliers, (int, np.integer))
    ):
        raise InvalidInputError(f"min_inliers must be None or an integer, got {min_inliers!r}")
    return threshold_px, confidence


def reject_outliers_reference(
    camera: Camera,
    points,
    image_xy,
    *,
    model: str = "auto",
    threshold_px: float = 3.0,
    confidence: float = 0.999,
    min_iterations: int = 50,
    max_iterations: int = 5000,
    refine: int = 5,
    min_inliers: int | None = None,
    seed: int = 0,
    batch: int = 128,
    pixels: str = "centered",
    point_cov=None,
) -> Consensus:
    """The NumPy reference of :func:`reject_outliers` (homography / DLT hypotheses; tests, comparisons).

    The same arguments and result as :func:`reject_outliers` (without ``lo_iterations`` and
    ``time_limit``), with these differences: ``model`` "auto" picks "homography" (a 4-point DLT
    homography, planar targets: every z = 0) or "dlt" (a 6-point DLT of the projection matrix,
    non-coplanar targets: :class:`DegenerateGeometryError` otherwise); hypotheses are scored in
    vectorised NumPy batches of ``batch`` (``batch`` x correspondences <= 2^25); ``min_inliers``
    defaults to the minimal sample + 2 (6 or 8); the sampler is ``numpy.random.default_rng([seed,
    0x52414E53])``, so its inliers are not the core's draw for draw.
    """
    t_start = time.perf_counter()
    pts, xy = _check_inputs(camera, points, image_xy, pixels)
    m = len(pts)
    m_all = m
    cov = point_cov_rows(point_cov, m)
    planar_pts = bool(np.all(pts[:, 2] == 0.0))
    if model == "auto":
        model = "homography" if planar_pts else "dlt"
    if model not in ("homography", "dlt"):
        raise InvalidInputError(f"model must be 'auto', 'homography' or 'dlt', got {model!r}")
    if model == "homography" and not planar_pts:
        raise InvalidInputError("model='homography' needs a planar target (every point with z = 0)")
    threshold_px, confidence = _check_settings(
        threshold_px, confidence, min_iterations, max_iterations, batch, refine, seed, min_inliers
    )
    if batch * m > MAX_SAMPLE_CELLS:
        raise InvalidInputError(
            f"batch x correspondences = {batch} x {m} exceeds {MAX_SAMPLE_CELLS} (the memory "
            "limit of one batch of hypotheses); lower batch"
        )
    s_min = 4 if model == "homography" else 6
    if m < s_min:
        raise TooFewPointsError(f"need at least {s_min} correspondences for model {model!r}, got {m}")
    # Points outside the invertible distortion domain cannot be measured by this camera: they are
    # outliers (False in the mask), not errors; only too few remaining points refuse the call.
    valid, u = _domain_mask(camera, xy, cov)
    n_out = int(m - np.count_nonzero(valid))
    if n_out:
        pts, xy, u = pts[valid], xy[valid], u[valid]
        cov = None if cov is None else cov[valid]
        m = len(pts)
        if m < s_min:
            raise TooFewPointsError(
                f"need at least {s_min} correspondences for model {model!r}, got {m} of {m_all}{_domain_note(n_out)}"
            )
    if model == "dlt":
        sv = np.linalg.svd(pts - pts.mean(0), compute_uv=False)
        if sv[2] <= 1e-9 * sv[0]:
            raise DegenerateGeometryError(
                "model='dlt' needs target points that are not coplanar "
                "(a planar target in its z = 0 plane takes model='homography')"
            )
    need_in = s_min + 2 if min_inliers is None else int(min_inliers)
    if need_in < s_min:
        raise InvalidInputError(f"min_inliers must be at least {s_min} for model {model!r}, got {need_in}")

    fx, fy = camera.fx, camera.fy  # u: normalised image coordinates (through skew and distortion)
    T2 = threshold_px**2
    # Mahalanobis weights: the inverse covariances of the hypotheses' residuals (undistorted pixels)
    # and of the refined poses' residuals (the distorted image), (m, 2, 2) each.
    cinv_u = None if cov is None else np.linalg.inv(covariance_to_undistorted(camera, xy, cov))
    cinv = None if cov is None else np.linalg.inv(cov)

    # Scale for the degeneracy tests: a sample triangle must have at least this fraction of the
    # bounding-box area (about 1e-4 of it).
    def bbox_area(a):
        ext = a.max(0) - a.min(0)
        return max(float(ext[0] * ext[1]), float(max(ext) ** 2) * 1e-6, 1e-300)

    area_X, area_u = bbox_area(pts[:, :2]), bbox_area(u)
    rng = np.random.default_rng([int(seed), _SEED_TAG])
    best_cost, best_mask, best_r2 = np.inf, None, None
    drawn, needed = 0, max_iterations
    Xh = np.concatenate([pts, np.ones((m, 1))], axis=1)  # (m, 4)
    while drawn < min(needed, max_iterations) or drawn < min_iterations:
        B = int(min(batch, max(max_iterations - drawn, 1)))
        # Minimal samples without replacement: argsort of uniform keys, first s columns.
        samp = np.argsort(rng.random((B, m)), axis=1)[:, :s_min]
        drawn += B
        if model == "homography":
            Xs, us = pts[samp, :2], u[samp]
            good = np.ones(B, bool)
            for a, b, c in ((0, 1, 2), (0, 1, 3), (0, 2, 3), (1, 2, 3)):
                good &= _tri_area(Xs[:, a], Xs[:, b], Xs[:, c]) > 1e-4 * area_X
                good &= _tri_area(us[:, a], us[:, b], us[:, c]) > 1e-4 * area_u
            Hm, ok = _homographies(Xs, us)
            good &= ok
            P = np.concatenate([Hm[:, :, :2], np.zeros((B, 3, 1)), Hm[:, :, 2:]], axis=2)  # as 3x4 on (x, y, 0, 1)
        else:
            Xs, us = pts[samp], u[samp]
            P, good = _projections(Xs, us)
        # Chirality: every sample point in front of the camera (fix the sign by the first point).
        ws = np.einsum("bij,bsj->bsi", P, Xh[samp])[..., 2]
        sign = np.sign(ws[:, :1])
        sign[sign == 0] = 1.0
        P = P * sign[:, :, None]
        good &= np.all(ws * sign > 0, axis=1)
        if not good.any():
            continue
        P = P[good]
        proj = np.einsum("bij,mj->bmi", P, Xh)  # (b, m, 3)
        w = proj[..., 2]
        front = w > 0
        wsafe = np.where(front, w, 1.0)
        ex = (proj[..., 0] / wsafe - u[:, 0]) * fx
        ey = (proj[..., 1] / wsafe - u[:, 1]) * fy
        r2px = ex**2 + ey**2
        r2 = r2px if cinv_u is None else _mahalanobis(ex, ey, cinv_u)
        r2 = np.where(front, r2, np.inf)
        cost = np.minimum(r2, T2).sum(axis=1)
        j = int(np.argmin(cost))
        if cost[j] < best_cost:
            best_cost, best_mask, best_r2 = float(cost[j]), r2[j] < T2, np.where(front[j], r2px[j], np.inf)
            w_in = best_mask.mean()
            if w_in >= 1.0:
                needed = 0
            elif w_in > 0:
                denom = math.log1p(-(w_in**s_min)) if w_in**s_min < 1 else -np.inf
                needed = int(math.ceil(math.log(1 - confidence) / denom)) if denom < 0 else max_iterations
    if best_mask is None or best_mask.sum() < need_in:
        raise TooFewPointsError(
            f"no {s_min} correspondences agree on a pose within {threshold_px:g} px "
            f"({drawn} hypotheses drawn, {m} correspondences{_domain_note(n_out)})"
        )

    mask, pose, rms = best_mask, None, float("nan")
    need = max(need_in, 4 if planar_pts else 6)
    for _ in range(int(refine)):
        if mask.sum() < need:
            break
        try:
            est = estimate_pose(
                camera, pts[mask], xy[mask], initial=pose, warn=False, point_cov=None if cov is None else cov[mask]
            )
        except HullnavError:
            break
        pr = project(camera, est.pose, pts)
        d = pr.xy - xy
        r2 = np.sum(d**2, axis=1) if cinv is None else _mahalanobis(d[:, 0], d[:, 1], cinv)
        new = np.isfinite(r2) & (r2 < T2)
        pose, rms = est.pose, float(est.reprojection_rms)
        if np.array_equal(new, mask) or new.sum() < need:
            break
        mask = new
    if pose is not None:
        r2 = np.sum((project(camera, pose, pts[mask]).xy - xy[mask]) ** 2, axis=1)
        rms = float(np.sqrt(np.mean(r2) / 2))
    else:  # refine=0 (or no refinement succeeded): the residuals under the consensus hypothesis
        rms = float(np.sqrt(np.mean(best_r2[mask]) / 2))
    mask = np.asarray(mask, bool)
    if n_out:
        full = np.zeros(m_all, bool)
        full[np.flatnonzero(valid)] = mask
        mask = full
    return Consensus(
        mask=mask,
        pose=pose,
        model=model,
        iterations=int(drawn),
        threshold_px=float(threshold_px),
        rms_px=rms,
        seconds=time.perf_counter() - t_start,
    )


def reject_outliers(
    camera: Camera,
    points,
    image_xy,
    *,
    model: str = "auto",
    threshold_px: float = 3.0,
    confidence: float = 0.999,
    min_iterations: int = 50,
    max_iterations: int = 5000,
    refine: int = 5,
    min_inliers: int | None = None,
    seed: int = 0,
    batch: int = 128,
    pixels: str = "centered",
    point_cov=None,
    lo_iterations: int = 10,
    time_limit: float | None = None,
) -> Consensus:
    """Find the correspondences consistent with one pose (P3P LO-MSAC in the core; the module docstring).

    ``points`` (m, 3) target-frame metres (or (m, 2): z = 0), ``image_xy`` (m, 2) measured pixels
    from the principal point (``pixels="centered"``) or OpenCV pixels (``pixels="opencv"``).
    Hypotheses are P3P poses from three correspondences, scored on undistorted coordinates (the
    camera's distortion model); the consensus pose's residuals are in the real, distorted image.
    ``min_inliers`` (default 6: a P3P sample and three more, planar and general targets alike) is
    the least support a consensus must have.

    A measured point outside the camera's invertible distortion domain (a pixel
    ``camera.undistort_points`` cannot invert: beyond the fold of the radial map or past the
    rational model's pole; with ``point_cov`` also one whose covariance does not map to a finite one)
    is an outlier: False in the mask, never part of a hypothesis or of the consensus pose.  Only when
    fewer than three remain is the call refused (:class:`TooFewPointsError`, saying how many points
    were outside the domain).

    Parameters
    ----------
    camera : Camera
        The camera the points were measured with.
    points : (m, 3) or (m, 2) array_like
        Target-frame points, metres ((m, 2): z = 0).
    image_xy : (m, 2) array_like
        Measured image points, in the convention ``pixels`` names.
    model : {"auto", "p3p", "homography", "dlt"}
        "auto" and "p3p": the core's P3P.  "homography" (planar targets) and "dlt" (non-coplanar
        targets) run ``hullnav.image.robust.reject_outliers_reference``, the NumPy reference, instead.
    threshold_px : float
        Inlier threshold on the reprojection error, pixels (standard deviations with ``point_cov``).
    confidence, min_iterations, max_iterations
        Adaptive termination: stop once a sample of three inliers has been drawn with this
        confidence, within these iteration bounds.
    refine : int
        Rounds of refinement and re-classification of the consensus (0: no pose).
    min_inliers : int, optional
        The least support a consensus must have (default above; at least 3).
    seed : int
        The sampler's seed (same seed, same inliers, on every platform).
    batch : int
        The reference's NumPy batch size (checked; the core draws one sample at a time).
    pixels : {"centered", "opencv"}
        The convention of ``image_xy``.
    point_cov : (m, 2, 2) or (2, 2) array_like, optional
        Per-point image covariances, px^2, of ``image_xy`` as given (for ``pixels="opencv"`` the
        distorted detections').  The inlier test becomes the Mahalanobis residual
        r^T C^-1 r < ``threshold_px``^2, the consensus pose is the covariance-weighted fit, and
        ``rms_px`` stays the plain pixel RMS.
    lo_iterations : int
        Levenberg-Marquardt iterations of each local optimisation (0: plain MSAC), 0..1000.
    time_limit : float, optional
        Seconds the whole call may take (None: no limit).  When it stops the search the result is
        the best consensus so far and ``status`` is "time_limit".

    Returns
    -------
    Consensus
        The inlier mask, the consensus pose and the iterations run.

    Raises
    ------
    InvalidInputError
        A bad argument (named).
    TooFewPointsError
        Fewer than three correspondences inside the distortion domain, or no consensus with
        ``min_inliers`` support.
    """
    if model in ("homography", "dlt"):
        return reject_outliers_reference(
            camera,
            points,
            image_xy,
            model=model,
            threshold_px=threshold_px,
            confidence=confidence,
            min_iterations=min_iterations,
            max_iterations=max_iterations,
            refine=refine,
            min_inliers=min_inliers,
            seed=seed,
            batch=batch,
            pixels=pixels,
            point_cov=point_cov,
        )
    if not isinstance(model, str) or model not in ("auto", "p3p"):
        raise InvalidInputError(f"model must be 'auto', 'p3p', 'homography' or 'dlt', got {model!r}")
    pts, xy = _check_inputs(camera, points, image_xy, pixels)
    m = len(pts)
    cov = point_cov_rows(point_cov, m)
    threshold_px, confidence = _check_settings(
        threshold_px, confidence, min_iterations, max_iterations, batch, refine, seed, min_inliers
    )
    if min_inliers is not None and int(min_inliers) < 3:
        raise InvalidInputError(f"min_inliers must be at least 3 (a P3P sample), got {min_inliers}")
    if isinstance(lo_iterations, (bool, np.bool_)) or not isinstance(lo_iterations, (int, np.integer)):
        raise InvalidInputError(f"lo_iterations must be an integer in 0..1000, got {lo_iterations!r}")
    if not 0 <= lo_iterations <= 1000:
        raise InvalidInputError(f"lo_iterations must be an integer in 0..1000, got {lo_iterations!r}")
    if time_limit is None:
        limit = math.inf
    else:
        limit = _real(time_limit, "time_limit")
        if not limit > 0:
            raise InvalidInputError(f"time_limit must be > 0 seconds (or None), got {time_limit!r}")
    if m < 3:
        raise TooFewPointsError(f"need at least 3 correspondences for P3P, got {m}")
    r = _core.reject_outliers(
        camera,
        pts,
        xy,
        None if cov is None else np.ascontiguousarray(cov, dtype=np.float64),
        threshold=threshold_px,
        confidence=confidence,
        min_iterations=int(min_iterations),
        max_iterations=int(max_iterations),
        refine=int(refine),
        lo_iterations=int(lo_iterations),
        min_inliers=0 if min_inliers is None else int(min_inliers),
        seed=int(seed),
        time_limit=limit,
    )
    return Consensus(
        mask=np.frombuffer(r.mask, dtype=np.uint8).astype(bool),
        pose=r.pose,
        model="p3p",
        iterations=int(r.iterations),
        threshold_px=float(threshold_px),
        rms_px=float(r.rms_px),
        seconds=float(r.seconds),
        lo_runs=int(r.lo_runs),
        n_outside_domain=int(r.n_outside_domain),
        status=str(r.status),
    )
