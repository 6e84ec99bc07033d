"""Calibration uncertainty in the pose covariance (issue #23, item 5; docs/uncertainty.md):
``hullnav.core.calibration.calibration_covariance`` against Monte Carlo re-estimation over
perturbed intrinsics, its fully-correlated property, the input rules; and the chessboard study's
headline on OpenCV's real views (the DOP-optimal subsets' NEES with the flat board, and with the
board's geometry estimated from the other views)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import hullnav
from hullnav.core.calibration import (
    INTRINSICS,
    calibration_covariance,
    intrinsics_covariance,
    intrinsics_jacobian,
)

K = np.array([[536.0, 0.0, 342.0], [0.0, 537.0, 235.0], [0.0, 0.0, 1.0]])
DIST = np.array([-0.265, -0.04, 0.0018, -0.0003, 0.24])
SIZE = (640, 480)
# a calibration's uncertainty of the size cv2.calibrateCameraExtended reports on the shipped views
STD = np.r_[0.41, 0.43, 0.43, 0.48, 0.005, 0.039, 1.0e-4, 1.3e-4, 0.083, np.zeros(9)]


def _board(nx=9, ny=6, square=0.025):
    i, j = np.meshgrid(np.arange(nx), np.arange(ny))
    return np.c_[i.ravel() * square, j.ravel() * square, np.zeros(i.size)]


def _camera(p):
    Kp = np.array([[p[0], 0.0, p[2]], [0.0, p[1], p[3]], [0.0, 0.0, 1.0]])
    return hullnav.Camera.from_opencv(Kp, p[4:], SIZE)


def _rotvec(R):
    c = np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0)
    a = np.arccos(c)
    w = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    return 0.5 * w if a < 1e-7 else a / (2.0 * np.sin(a)) * w


CAM = hullnav.Camera.from_opencv(K, DIST, SIZE)
POSE = hullnav.Pose.from_euler([-0.1, -0.07, 0.35], [10.0, -15.0, 5.0], degrees=True)
BOARD = _board()


def test_intrinsics_jacobian_matches_central_differences():
    dist8 = np.r_[DIST, 0.01, -0.02, 0.03]  # the rational terms too
    cam = hullnav.Camera.from_opencv(K, dist8, SIZE)
    J = intrinsics_jacobian(cam, POSE, BOARD)
    assert J.shape == (54, 2, 12)
    p0 = np.r_[K[0, 0], K[1, 1], K[0, 2], K[1, 2], dist8]
    for k in range(12):
        h = 1e-6 * max(1.0, abs(p0[k]))
        a, b = p0.copy(), p0.copy()
        a[k] += h
        b[k] -= h
        num = (
            hullnav.project(_camera(a), POSE, BOARD, pixels="opencv").xy
            - hullnav.project(_camera(b), POSE, BOARD, pixels="opencv").xy
        ) / (2 * h)
        np.testing.assert_allclose(J[:, :, k], num, atol=1e-6 * max(1.0, np.abs(num).max()), err_msg=INTRINSICS[k])


@pytest.mark.parametrize("scale, draws", [(0.1, 1500), (1.0, 1500)])
def test_monte_carlo_over_perturbed_intrinsics(scale, draws):
    """Perturb the intrinsics by draws from Sigma_c, re-estimate the pose from the same fixed image
    points with hullnav.estimate_pose, and compare the empirical covariance with the prediction.
    Measured (seed 1, 2000 draws): per-coordinate std ratio empirical/predicted 0.983-1.014 at both
    scales; whitened eigenvalues 0.92-1.13 at scale 0.1 (NEES 5.99); at the real scale (1.0) the
    near-null direction of Sigma_cal (eigenvalue 3e-12 against 2e-5) carries a second-order spread
    (whitened eigenvalue 4.0, NEES 9.4), so there only the std ratios and correlations are tested."""
    std = scale * STD[:9]
    C = calibration_covariance(CAM, POSE, BOARD, scale * STD, attitude="rotvec")
    uv = hullnav.project(CAM, POSE, BOARD, pixels="opencv").xy  # noise-free: the calibration alone
    p0 = np.r_[K[0, 0], K[1, 1], K[0, 2], K[1, 2], DIST]
    rng = np.random.default_rng(1)
    R0 = np.asarray(POSE.rotation)
    d = []
    for _ in range(draws):
        e = hullnav.estimate_pose(
            _camera(p0 + rng.normal(size=9) * std), BOARD, uv, initial=POSE, pixels="opencv", warn=False
        )
        d.append(
            np.r_[np.asarray(e.pose.position) - np.asarray(POSE.position), _rotvec(np.asarray(e.pose.rotation) @ R0.T)]
        )
    d = np.array(d)
    E = np.cov(d.T)
    ratio = np.sqrt(np.diag(E) / np.diag(C))
    assert np.all((ratio > 0.92) & (ratio < 1.08)), ratio  # sampling: 1/sqrt(2 * 1500) = 1.8 % per std
    corr_e = E / np.sqrt(np.outer(np.diag(E), np.diag(E)))
    corr_p = C / np.sqrt(np.outer(np.diag(C), np.diag(C)))
    assert np.abs(corr_e - corr_p).max() < 0.08
    if scale < 1.0:
        Li = np.linalg.inv(np.linalg.cholesky(C))
        w = np.linalg.eigvalsh(Li @ E @ Li.T)
        assert w.min() > 0.8 and w.max() < 1.25, w


def test_fully_correlated_does_not_shrink_with_more_points():
    """The same board area sampled 4x more densely: the pixel-noise covariance shrinks ~4x, the
    calibration part (a common error) hardly at all."""
    sparse = _board(5, 4, 0.05)
    dense = _board(9, 7, 0.025)  # the same 0.2 x 0.15 m area
    dop_s = hullnav.dop(CAM, POSE, sparse).covariance
    dop_d = hullnav.dop(CAM, POSE, dense).covariance
    cal_s = calibration_covariance(CAM, POSE, sparse, STD)
    cal_d = calibration_covariance(CAM, POSE, dense, STD)
    r_px = np.trace(dop_d[:3, :3]) / np.trace(dop_s[:3, :3])
    r_cal = np.trace(cal_d[:3, :3]) / np.trace(cal_s[:3, :3])
    assert r_px < 0.4  # 63 vs 20 points: ~1/3
    assert 0.7 < r_cal < 1.3, r_cal
    # and more weight (smaller sigma) leaves it unchanged: only relative weights matter
    np.testing.assert_allclose(calibration_covariance(CAM, POSE, dense, STD, sigma_px=0.01), cal_d, rtol=1e-9)


def test_zero_std_gives_zeros_and_accepted_shapes():
    np.testing.assert_array_equal(calibration_covariance(CAM, POSE, BOARD, np.zeros(18)), np.zeros((6, 6)))
    full = calibration_covariance(CAM, POSE, BOARD, STD)
    # OpenCV's (18, 1) column, the 9 fitted values, the 4 of a pinhole calibration, a covariance
    np.testing.assert_allclose(calibration_covariance(CAM, POSE, BOARD, STD.reshape(-1, 1)), full, rtol=1e-12)
    np.testing.assert_allclose(calibration_covariance(CAM, POSE, BOARD, STD[:9]), full, rtol=1e-12)
    np.testing.assert_allclose(calibration_covariance(CAM, POSE, BOARD, np.diag(STD[:9] ** 2)), full, rtol=1e-12)
    pin = calibration_covariance(CAM, POSE, BOARD, STD[:4])
    assert pin.shape == (6, 6) and np.all(np.linalg.eigvalsh(pin) > -1e-18)
    assert intrinsics_covariance(STD).shape == (12, 12)
    # per-point sigma and 2 x 2 covariances: sigma_i^2 I is the same weighting
    s = np.linspace(0.1, 0.3, 54)
    np.testing.assert_allclose(
        calibration_covariance(CAM, POSE, BOARD, STD, point_cov=np.eye(2)[None] * (s * s)[:, None, None]),
        calibration_covariance(CAM, POSE, BOARD, STD, sigma_px=s),
        rtol=1e-9,
    )
    sub = calibration_covariance(CAM, POSE, BOARD, STD, subset=[0, 8, 45, 53])
    np.testing.assert_allclose(sub, calibration_covariance(CAM, POSE, BOARD[[0, 8, 45, 53]], STD), rtol=1e-12)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(std_intrinsics=np.r_[STD[:12], 0.1, np.zeros(5)]), "s1"),
        (dict(std_intrinsics=STD[:3]), "4 to 18"),
        (dict(std_intrinsics=np.r_[STD[:9], np.zeros(10)]), "4 to 18"),
        (dict(std_intrinsics=-STD), ">= 0"),
        (dict(std_intrinsics=np.r_[np.nan, STD[1:]]), "finite"),
        (dict(std_intrinsics="abc"), "std_intrinsics"),
        (dict(std_intrinsics=np.ones((9, 8))), "shape"),
        (dict(std_intrinsics=np.triu(np.ones((9, 9)))), "symmetric"),
        (dict(std_intrinsics=-np.eye(9)), "positive semi-definite"),
        (dict(std_intrinsics=STD + 0j), "complex"),
        (dict(sigma_px=0.0), "sigma_px"),
        (dict(sigma_px=np.ones(3)), "sigma_px"),
        (dict(sigma_px="1"), "sigma_px"),
        (dict(point_cov=np.ones((54, 2, 2))), "positive definite"),
        (dict(point_cov=np.ones((3, 2, 2))), "point_cov"),
        (dict(point_cov=np.tile(np.eye(2), (54, 1, 1)), sigma_px=0.5), "not both"),
        (dict(subset=[0, 0, 1, 2]), "distinct"),
        (dict(subset=[0, 1, 99]), "indices"),
        (dict(subset=[0.5, 1, 2]), "integer"),
        (dict(attitude="quat"), "attitude"),
    ],
)
def test_hostile_input(kwargs, match):
    kw = dict(std_intrinsics=STD)
    kw.update(kwargs)
    with pytest.raises(hullnav.InvalidInputError, match=match):
        calibration_covariance(CAM, POSE, BOARD, kw.pop("std_intrinsics"), **kw)


def test_hostile_camera_pose_geometry():
    with pytest.raises(hullnav.InvalidInputError):
        calibration_covariance("cam", POSE, BOARD, STD)
    with pytest.raises(hullnav.InvalidInputError):
        calibration_covariance(CAM, None, BOARD, STD)
    with pytest.raises(hullnav.InvalidInputError):
        calibration_covariance(CAM, POSE, np.full((5, 3), np.nan), STD)
    with pytest.raises(hullnav.TooFewPointsError):
        calibration_covariance(CAM, POSE, BOARD[:2], STD)
    behind = hullnav.Pose.from_euler([0.0, 0.0, -0.5], [0.0, 0.0, 0.0], degrees=True)
    with pytest.raises(hullnav.VisibilityError):
        calibration_covariance(CAM, behind, BOARD, STD)
    with pytest.raises(hullnav.DegenerateGeometryError):
        calibration_covariance(CAM, POSE, BOARD[[0, 1, 2, 3]], STD)  # 4 collinear corners


# ---------------------------------------------------------------------------------------------
# the chessboard study on the real photographs

CHESS = Path(__file__).resolve().parents[1] / "examples" / "data" / "opencv-chessboard"


def test_study_linear_difference_matches_refinement():
    """The study's first-order d = (A_S - A_all) r matches re-estimating the subset pose (measured: within
    0.9 % of the largest component on view 0, for the 4 corners and an 8-subset)."""
    pytest.importorskip("cv2")
    from hullnav.studies import chessboard as cb

    names, grays, dets = cb.load_views(CHESS)
    board = cb.board_points()
    cal = cb.calibrate(board, dets, (640, 480), range(1, len(dets)))
    f = cb.view_fit(cal["camera"], board, dets[0])
    W = np.tile(np.eye(2), (54, 1, 1))
    for idx in ([0, 8, 45, 53], [0, 4, 8, 27, 45, 49, 53, 22]):
        d_lin = (cb.gain_rows(f["H"], W, idx) - cb.gain_rows(f["H"], W, np.arange(54))) @ f["residuals"].ravel()
        d_ref = cb.pose_diff(cb.refine(cal["camera"], board, dets[0], f["pose"], W, idx), f["pose"])
        np.testing.assert_allclose(d_lin, d_ref, atol=0.02 * np.abs(d_ref).max())  # measured: 0.9 %
    # the study's full intrinsics covariance has OpenCV's stds on its diagonal
    np.testing.assert_allclose(np.sqrt(np.diag(cal["cov_intrinsics"])), cal["std_intrinsics"][:9], rtol=1e-5)


@pytest.mark.integration  # the whole chessboard study on the 13 real photographs (40-85 s of CPU)
def test_chessboard_headline():
    """Measured (docs/uncertainty.md): with the flat board, sigma.DOP's DOP-optimal 4-subsets have
    a mean position NEES of 6.9 (band of a mean of 13 chi2(3): 1.82-4.47) and random 4-subsets 3.3;
    with the board's geometry estimated from the other views (2-fold here) 3.7, inside the band;
    the held-out residual sigma falls from 0.12-0.18 px to 0.07-0.16 px.  The white-noise detection
    error predicted from the images is < 0.01 px, far below the residuals."""
    pytest.importorskip("cv2")
    from hullnav.studies import chessboard as cb

    r = cb.run(data=CHESS, ks=(4,), draws=10, models=("scalar", "board"), board_folds=2, detection=False)
    lo, hi = r["band_position_mean_of_n"]
    assert r["n_views"] == 13 and 1.7 < lo < 1.9 and 4.3 < hi < 4.6
    flat, board = r["nees"]["scalar"], r["nees"]["board"]
    assert flat["optimal4"]["position"] > hi  # over-confident with the flat board
    assert flat["hull"]["position"] > hi
    assert lo < board["optimal4"]["position"] < hi  # consistent with the board's real geometry
    assert lo < board["hull"]["position"] < hi
    assert np.mean(r["board"]["sigma_px"]) < 0.8 * np.mean(r["sigma_px"])
    res = r["residuals"]
    assert res["corner4_rms_normalised"] > 1.2 > res["interior_rms_normalised"]
    assert res["neighbour_correlation"]["1"] > 0.25


def test_estimate_pose_reports_the_calibration_part():
    """estimate_pose(calibration_std=) fills .covariance_calibration with calibration_covariance at
    the estimate, in the estimate's chart, and .covariance is the sum; without it the part is 0."""
    cam = hullnav.Camera.from_opencv([[800, 0, 320], [0, 810, 240], [0, 0, 1]], [-0.1, 0.01, 0, 0, 0], (640, 480))
    pose = hullnav.Pose.from_euler([0.1, 0.2, 5], [10, 20, 30], degrees=True)
    pts = np.random.default_rng(0).uniform(-0.5, 0.5, (12, 3))
    xy = hullnav.project(cam, pose, pts, pixels="opencv").xy
    std = [2.0, 2.0, 1.0, 1.0, 0.01, 0.001, 0, 0, 0]
    plain = hullnav.estimate_pose(cam, pts, xy, initial=pose, pixels="opencv")
    assert np.all(plain.covariance_calibration == 0) and np.array_equal(plain.covariance, plain.covariance_pixels)
    for chart in ("euler", "rotvec"):
        e = hullnav.estimate_pose(cam, pts, xy, initial=pose, pixels="opencv", calibration_std=std, attitude=chart)
        want = hullnav.calibration_covariance(cam, e.pose, pts, std, attitude=chart)
        np.testing.assert_allclose(e.covariance_calibration, want, rtol=1e-12, atol=0)
        np.testing.assert_allclose(e.covariance, e.covariance_pixels + want, rtol=1e-12)
        assert np.trace(want[:3, :3]) > 0.1 * np.trace(e.covariance_pixels[:3, :3])  # not negligible here
    with pytest.raises(hullnav.InvalidInputError):
        hullnav.estimate_pose(cam, pts, xy, initial=pose, pixels="opencv", calibration_std=[np.nan] * 4)
