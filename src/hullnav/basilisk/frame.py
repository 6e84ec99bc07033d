"""One camera frame of the pose sensor, without Basilisk: the truth pose in, a measured pose and
its DOP covariance out.  :class:`hullnav.basilisk.HullnavPoseSensor` calls :func:`measure` each frame.

Chain (as ``hullnav approach`` does it): seen features (face normals + image bounds) -> Gaussian pixel
noise -> a share of mismatches (random image points near the target) -> ``hullnav.reject_outliers``
-> ``hullnav.select_from_image`` among the inliers, linearised at the consensus pose -> ``hullnav.estimate_pose``
from the selected points, started at the consensus pose -> covariance = ``hullnav.dop`` of the selected
points at the *estimated* pose (what flight software can compute), chart ``attitude="rotvec"``.

When the seen points are coplanar (one face of a box, or the plate) but not in the target's z = 0
plane, the chain runs in a frame of that face (z = 0 there, so RANSAC uses its homography model)
and the pose is mapped back to the target frame; the DOP is then evaluated in the target frame.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

import hullnav

from ..image.synthetic import add_mismatches
from .features import FeatureModel


@dataclass
class FrameResult:
    valid: bool
    pose: hullnav.Pose | None = None  # estimated (S^c = R S^t + t)
    covariance: np.ndarray | None = None  # 6x6 of (dt_C, dtheta_C): R_true = exp([dtheta]x) R_est
    n_seen: int = 0
    n_inliers: int = 0
    k: int = 0
    missed_outliers: int = 0  # mismatches the consensus kept
    outliers_selected: int = 0
    seconds: dict = field(default_factory=dict)  # reject, select, estimate, select_estimate, total
    status: str = ""  # "ok" or why the frame gave no pose
    pdop: float = float("nan")
    adop: float = float("nan")


def _plane_frame(P: np.ndarray):
    """(Rf, c) with p' = Rf (p - c) having z' = 0 if P is coplanar, else None."""
    c = P.mean(0)
    _, s, vt = np.linalg.svd(P - c)
    if s[2] > 1e-9 * max(s[0], 1e-300):
        return None
    Rf = vt.copy()
    if np.linalg.det(Rf) < 0:
        Rf[2] = -Rf[2]
    return Rf, c


def _to_target(pose_l: hullnav.Pose, Rf, c) -> hullnav.Pose:
    R = np.asarray(pose_l.rotation) @ Rf
    t = np.asarray(pose_l.position) - R @ c
    return hullnav.Pose.from_matrix(t, R)


def _to_local(pose: hullnav.Pose, Rf, c) -> hullnav.Pose:
    R = np.asarray(pose.rotation)
    return hullnav.Pose.from_matrix(np.asarray(pose.position) + R @ c, R @ Rf.T)


def _fallback_pose(camera, P, xy, mask, normals, prior):
    """A start for the refinement when the consensus has no pose (its cold DLT fails, e.g. the weak
    perspective of a small target far away): the prior (e.g. the previous frame's pose), and a planar
    start from each face with >= 5 inliers (feature model normals), both branches of its two-fold
    ambiguity; each refined on all inliers, the lowest residual wins."""
    inl = np.flatnonzero(mask)
    cands = [] if prior is None else [prior]
    keys = np.round(normals[inl], 6)
    for nrm in np.unique(keys, axis=0):
        face = inl[np.all(keys == nrm, axis=1)]
        if len(face) < 5:
            continue
        plane = _plane_frame(P[face])
        if plane is None:
            continue
        Rf, c = plane
        loc = (P[face] - c) @ Rf.T
        loc[:, 2] = 0.0
        try:
            for e in hullnav.estimate_pose(camera, loc, xy[face], both=True):
                cands.append(_to_target(e.pose, Rf, c))
        except hullnav.HullnavError:
            continue
    best = None
    for cand in cands:
        try:
            e = hullnav.estimate_pose(camera, P[inl], xy[inl], initial=cand)
        except hullnav.HullnavError:
            continue
        if best is None or e.reprojection_rms < best.reprojection_rms:
            best = e
    if best is None:
        raise hullnav.DegenerateGeometryError("no start for the pose refinement (consensus, prior and faces failed)")
    return best.pose


def measure(
    camera: hullnav.Camera,
    features: FeatureModel,
    truth: hullnav.Pose,
    rng,
    *,
    method: str = "hull",
    criterion: str = "pdop",
    k: int | None = None,
    sigma_px: float = 0.5,
    outlier_fraction: float = 0.0,
    threshold_px: float = 3.0,
    time_budget: float | None = None,
    seed: int = 0,
    min_points: int = 8,
    prior: hullnav.Pose | None = None,
    select_on: str = "measured",
) -> FrameResult:
    """One frame; ``prior`` (e.g. the previous frame's pose) is used only when the consensus has no pose.

    ``select_on="measured"`` (default, as ``hullnav.pose_from_image``): the selection sees the measured
    image points; ``"predicted"``: it sees the inliers' model points projected at the consensus pose
    (``hullnav.select``), so the choice does not depend on this frame's noise.  The difference
    matters for the hull: choosing the extreme *measured* points picks the points whose noise pushed
    them outwards, which makes the target look larger and so closer (docs/basilisk.md)."""
    if select_on not in ("measured", "predicted"):
        raise hullnav.InvalidInputError(f"select_on must be 'measured' or 'predicted', got {select_on!r}")
    t_start = time.perf_counter()
    seen, proj = features.seen(camera, truth)
    vis = np.flatnonzero(seen)
    res = FrameResult(valid=False, n_seen=int(len(vis)))
    if len(vis) < min_points:
        res.status = f"only {len(vis)} features seen"
        return res
    xy = proj.xy[vis] + rng.normal(0.0, sigma_px, (len(vis), 2))
    bad = add_mismatches(xy, outlier_fraction, rng)
    P = features.points[vis]
    plane = _plane_frame(P)
    if plane is not None:
        Rf, c = plane
        PL = (P - c) @ Rf.T
        PL[:, 2] = 0.0
    else:
        PL = P
    try:
        t0 = time.perf_counter()
        cons = hullnav.reject_outliers(camera, PL, xy, threshold_px=threshold_px, seed=seed)
        t1 = time.perf_counter()
        lin = cons.pose
        if lin is None:
            pr = None if prior is None else (_to_local(prior, *plane) if plane is not None else prior)
            lin = _fallback_pose(camera, PL, xy, cons.mask, features.normals[vis], pr)
        if select_on == "measured":
            # hull_tol_px=0: the strict hull of the measured points (the measurements of docs/basilisk.md;
            # select_from_image's 1 px default can leave a 3-D target's hull with fewer than 6 vertices)
            sel = hullnav.select_from_image(
                camera,
                PL,
                xy,
                method,
                k,
                criterion,
                pose=lin,
                inliers=cons.mask,
                sigma_px=sigma_px,
                time_limit=time_budget,
                seed=seed,
                hull_tol_px=0.0,
            )
            idx = sel.indices
        else:  # "predicted": select on the inliers' model points projected at the consensus pose
            inl = cons.inliers
            sel = hullnav.select(
                camera, lin, PL[inl], method, k, criterion, sigma_px=sigma_px, time_limit=time_budget, seed=seed
            )
            idx = inl[sel.indices]
        t2 = time.perf_counter()
        est = hullnav.estimate_pose(camera, PL[idx], xy[idx], initial=lin, sigma_px=sigma_px)
        t3 = time.perf_counter()
        pose = _to_target(est.pose, *plane) if plane is not None else est.pose
        d = hullnav.dop(camera, pose, P[idx], sigma_px=sigma_px, attitude="rotvec")
    except hullnav.HullnavError as exc:
        res.status = f"{type(exc).__name__}: {exc}"
        return res
    res.valid, res.status = True, "ok"
    res.pose, res.covariance = pose, np.asarray(d.covariance)
    res.pdop, res.adop = float(d.pdop), float(d.adop)
    res.n_inliers, res.k = cons.n_inliers, int(len(idx))
    res.missed_outliers = int(np.sum(cons.mask & bad))
    res.outliers_selected = int(np.sum(bad[idx]))
    res.seconds = {
        "reject": t1 - t0,
        "select": t2 - t1,
        "estimate": t3 - t2,
        "select_estimate": t3 - t1,
        "total": time.perf_counter() - t_start,
    }
    return res
