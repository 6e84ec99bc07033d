"""Pose estimation: exact recovery, the planar ambiguity, OpenCV agreement, covariance vs spread."""

from __future__ import annotations

import numpy as np
import pytest

import hullnav

CAM = hullnav.Camera.paper()
POSE = hullnav.Pose.from_euler([0.5, 1.0, 10.0], [30, 10, 25], degrees=True)


def plane(rng, n):
    return np.c_[rng.uniform(-0.5, 0.5, (n, 2)), np.zeros(n)]


def angle_between(R1, R2):
    """Rotation angle of R1^T R2, accurate for small angles."""
    D = R1.T @ R2
    s = 0.5 * np.linalg.norm([D[2, 1] - D[1, 2], D[0, 2] - D[2, 0], D[1, 0] - D[0, 1]])
    c = (np.trace(D) - 1) / 2
    return float(np.arctan2(s, c))


@pytest.mark.parametrize("kind", ["planar", "tilted-plane", "general"])
def test_noiseless_recovery(kind):
    rng = np.random.default_rng([1, len(kind)])
    for _trial in range(20):
        t = np.r_[rng.uniform(-1, 1, 2), rng.uniform(4, 25)]
        pose = hullnav.Pose.from_euler(t, rng.uniform(-40, 40, 3), degrees=True)
        n = int(rng.integers(6, 40))
        if kind == "planar":
            pts = plane(rng, n)
        elif kind == "tilted-plane":
            R = hullnav.Pose.from_euler([0, 0, 1], rng.uniform(-30, 30, 3), degrees=True).rotation
            pts = plane(rng, n) @ R.T + rng.uniform(-0.3, 0.3, 3)
        else:
            pts = rng.uniform(-0.5, 0.5, (n, 3))
        proj = hullnav.project(CAM, pose, pts)
        if not proj.visible.all():
            continue
        e = hullnav.estimate_pose(CAM, pts, proj.xy)
        assert e.converged and e.reprojection_rms < 1e-6
        np.testing.assert_allclose(e.pose.position, pose.position, atol=1e-7)
        assert angle_between(e.pose.rotation, pose.rotation) < 1e-8


def test_planar_two_candidates():
    rng = np.random.default_rng(2)
    pts = plane(rng, 12)
    xy = hullnav.project(CAM, POSE, pts).xy + rng.normal(0, 0.5, (12, 2))
    cands = hullnav.estimate_pose(CAM, pts, xy, both=True)
    assert 1 <= len(cands) <= 2
    assert np.linalg.norm(cands[0].pose.position - POSE.position) < 0.5
    if len(cands) == 2:
        assert cands[0].reprojection_rms <= cands[1].reprojection_rms
        assert angle_between(cands[0].pose.rotation, cands[1].pose.rotation) > 1e-3


def test_initial_pose_for_few_general_points():
    rng = np.random.default_rng(3)
    pts = rng.uniform(-0.5, 0.5, (5, 3))
    xy = hullnav.project(CAM, POSE, pts).xy
    with pytest.raises(hullnav.TooFewPointsError, match="initial"):
        hullnav.estimate_pose(CAM, pts, xy)
    guess = hullnav.Pose.from_euler([0.6, 0.9, 9.0], [27, 12, 22], degrees=True)
    e = hullnav.estimate_pose(CAM, pts, xy, initial=guess)
    np.testing.assert_allclose(e.pose.position, POSE.position, atol=1e-7)


def test_bad_inputs():
    rng = np.random.default_rng(4)
    pts = plane(rng, 8)
    xy = hullnav.project(CAM, POSE, pts).xy
    with pytest.raises(hullnav.TooFewPointsError):
        hullnav.estimate_pose(CAM, pts[:3], xy[:3])
    with pytest.raises(hullnav.InvalidInputError):
        hullnav.estimate_pose(CAM, pts, xy[:7])
    bad = xy.copy()
    bad[0, 0] = np.nan
    with pytest.raises(hullnav.InvalidInputError):
        hullnav.estimate_pose(CAM, pts, bad)
    line = np.c_[np.linspace(-0.5, 0.5, 8), np.zeros(8), np.zeros(8)]
    with pytest.raises(hullnav.HullnavError):
        hullnav.estimate_pose(CAM, line, hullnav.project(CAM, POSE, line).xy)
    with pytest.raises(hullnav.InvalidInputError):
        hullnav.estimate_pose(CAM, pts, xy, initial="guess")


def test_covariance_matches_empirical_spread():
    """sigma^2 (H^T H)^-1 at the solution predicts the spread of the estimates (here 400 trials of
    one geometry; the validation campaign measures it at scale). Started from the true pose, as a
    tracking filter would: from a cold start the planar two-fold ambiguity picks the wrong branch
    in some trials at this range (see docs/validation.md)."""
    rng = np.random.default_rng(5)
    pts = plane(rng, 20)
    xy0 = hullnav.project(CAM, POSE, pts).xy
    sigma = 0.5
    errs = []
    for _ in range(400):
        e = hullnav.estimate_pose(CAM, pts, xy0 + rng.normal(0, sigma, xy0.shape), initial=POSE, sigma_px=sigma)
        errs.append(np.r_[e.pose.position - POSE.position, e.pose.euler_rad - POSE.euler_rad])
    errs = np.array(errs)
    pred = hullnav.dop(CAM, POSE, pts, sigma_px=sigma).covariance
    emp_pos = np.sqrt(np.mean(np.sum(errs[:, :3] ** 2, axis=1)))
    assert emp_pos == pytest.approx(np.sqrt(np.trace(pred[:3, :3])), rel=0.12)
    emp_att = np.sqrt(np.mean(np.sum(errs[:, 3:] ** 2, axis=1)))
    assert emp_att == pytest.approx(np.sqrt(np.trace(pred[3:, 3:])), rel=0.12)


cv2 = pytest.importorskip("cv2")


@pytest.mark.parametrize("flag", ["SOLVEPNP_ITERATIVE", "SOLVEPNP_SQPNP", "SOLVEPNP_IPPE"])
def test_agrees_with_opencv(flag):
    rng = np.random.default_rng(6)
    K = np.array([[CAM.fx, 0, 0], [0, CAM.fy, 0], [0, 0, 1.0]])
    sigma = 0.5
    for n in (6, 20, 60):
        pts = plane(rng, n)
        xy = hullnav.project(CAM, POSE, pts).xy + rng.normal(0, sigma, (n, 2))
        e = hullnav.estimate_pose(CAM, pts, xy, sigma_px=sigma)
        ok, rvec, tvec = cv2.solvePnP(pts, xy, K, None, flags=getattr(cv2, flag))
        assert ok
        R_cv, _ = cv2.Rodrigues(rvec)
        dpos = e.pose.position - tvec.ravel()
        sig_pos = np.sqrt(np.trace(e.covariance[:3, :3]))
        if flag == "SOLVEPNP_ITERATIVE":
            # the same maximum-likelihood objective: the same minimum
            assert np.linalg.norm(dpos) < 1e-3 * sig_pos + 1e-9
            assert angle_between(R_cv, e.pose.rotation) < 1e-5
        else:
            # other (not maximum-likelihood) estimators: within the predicted noise
            assert np.linalg.norm(dpos) < 4.0 * sig_pos
