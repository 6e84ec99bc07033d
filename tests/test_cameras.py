"""Real cameras (issue #12): OpenCV intrinsics and distortion in projection, Jacobian and
visibility; the pixel convention; the hull tolerance; projection without a chart; estimator
robustness; calibration files.  Kept small: the 10 000-start study is benchmarks/cold_start_study.py."""

from __future__ import annotations

import json

import numpy as np
import pytest

import hullnav
from cpp_build import ROOT, have_compiler, program_fixture, run
from hullnav import Camera, Pose

cv2 = pytest.importorskip("cv2")

K = np.array([[536.07, 0.0, 342.37], [0.0, 536.02, 235.54], [0.0, 0.0, 1.0]])
DIST = np.array([-0.2651, -0.0467, 0.00183, -0.000315, 0.2523])
SIZE = (640, 480)
BOARD = np.array([[0.025 * (i % 9), 0.025 * (i // 9), 0.0] for i in range(54)])


def cv_pose(pose):
    rvec, _ = cv2.Rodrigues(np.asarray(pose.rotation))
    return rvec, np.asarray(pose.position).reshape(3, 1)


@pytest.fixture(scope="module")
def cam():
    return Camera.from_opencv(K, DIST, SIZE)


def test_from_opencv_round_trip(cam):
    K2, d2, size = cam.to_opencv()
    np.testing.assert_array_equal(K2, K)
    np.testing.assert_array_equal(d2, DIST)
    assert size == SIZE
    assert not cam.is_pinhole and Camera(500.0).is_pinhole
    # OpenCV returns dist as (1, 5); rational 8-term vectors are kept
    c8 = Camera.from_opencv(K, np.r_[DIST, 0.01, 0.02, 0.03][None, :], SIZE)
    assert len(c8.to_opencv()[1]) == 8
    with pytest.raises(hullnav.InvalidInputError, match="4, 5 or 8"):
        Camera.from_opencv(K, np.zeros(12), SIZE)
    with pytest.raises(hullnav.InvalidInputError, match="K must be"):
        Camera.from_opencv(np.eye(3) * 2, None, SIZE)


@pytest.mark.parametrize("rational", [False, True])
def test_projection_matches_cv2(rational):
    d = np.r_[DIST, 0.05, -0.02, 0.01] if rational else DIST
    cam = Camera.from_opencv(K, d, SIZE)
    pose = Pose.from_euler([-0.08, -0.05, 0.42], [28.0, -17.0, 68.0], degrees=True)
    ref, _ = cv2.projectPoints(BOARD, *cv_pose(pose), K, d)
    got = hullnav.project(cam, pose, BOARD, pixels="opencv")
    np.testing.assert_allclose(got.xy, ref.reshape(-1, 2), atol=1e-9)
    centred = hullnav.project(cam, pose, BOARD)
    np.testing.assert_allclose(centred.xy + [K[0, 2], K[1, 2]], got.xy, atol=1e-12)
    # skew: OpenCV's own functions ignore K[0][1]; hullnav applies u = fx x_d + s y_d + cx
    Ks = K.copy()
    Ks[0, 1] = 0.7
    sk = hullnav.project(Camera.from_opencv(Ks, d, SIZE), pose, BOARD, pixels="opencv").xy
    yd = (ref.reshape(-1, 2)[:, 1] - K[1, 2]) / K[1, 1]
    np.testing.assert_allclose(sk[:, 0] - ref.reshape(-1, 2)[:, 0], 0.7 * yd, atol=1e-9)


def test_distorted_jacobian_against_finite_differences(cam):
    ang = np.array([0.3, -0.4, 0.2])
    pos = np.array([-0.05, 0.03, 0.45])
    pose = Pose.from_euler(pos, ang, degrees=False)
    H = hullnav.jacobian(cam, pose, BOARD, only_visible=True)
    vis = hullnav.project(cam, pose, BOARD).visible
    h = 1e-6
    fd = np.empty_like(H)
    for k in range(6):
        dp, dm = pos.copy(), pos.copy()
        ap, am = ang.copy(), ang.copy()
        (dp if k < 3 else ap)[k % 3] += h
        (dm if k < 3 else am)[k % 3] -= h
        xp = hullnav.project(cam, Pose.from_euler(dp, ap, degrees=False), BOARD).xy[vis]
        xm = hullnav.project(cam, Pose.from_euler(dm, am, degrees=False), BOARD).xy[vis]
        fd[:, :, k] = (xp - xm) / (2 * h)
    np.testing.assert_allclose(H, fd, rtol=1e-6, atol=1e-4)
    # and the DOP is that of the distorted image: it differs from the pinhole camera's
    pin = Camera.from_opencv(K, None, SIZE)
    assert abs(hullnav.dop(cam, pose, BOARD[vis]).pdop / hullnav.dop(pin, pose, BOARD[vis]).pdop - 1) > 1e-3


def test_project_at_gimbal_lock_non_planar():
    cube = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
    for theta in (90.0, -90.0):
        pose = Pose.from_euler([0.0, 0.0, 10.0], [10.0, theta, 20.0], degrees=True)
        pr = hullnav.project(Camera.paper(), pose, cube)
        assert pr.n_visible == 8 and np.isfinite(pr.xy).all()


def test_raw_opencv_pixels_agree_with_solvepnp(cam):
    pose = Pose.from_euler([-0.08, -0.05, 0.42], [28.0, -17.0, 68.0], degrees=True)
    rng = np.random.default_rng([12, 1])
    uv = hullnav.project(cam, pose, BOARD, pixels="opencv").xy + rng.normal(0, 0.2, (54, 2))
    ok, rvec, tvec = cv2.solvePnP(BOARD, uv, K, DIST, flags=cv2.SOLVEPNP_ITERATIVE)
    rvec, tvec = cv2.solvePnPRefineLM(
        BOARD, uv, K, DIST, rvec, tvec, criteria=(cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_COUNT, 200, 1e-15)
    )
    est = hullnav.estimate_pose(cam, BOARD, uv, sigma_px=0.2, pixels="opencv")
    assert est.ok and est.fit_ok and 0.5 < est.rms_ratio < 1.5
    assert np.linalg.norm(np.asarray(est.pose.position) - tvec.ravel()) < 5e-8  # 0.05 um
    R = cv2.Rodrigues(rvec)[0]
    dR = cv2.Rodrigues(np.asarray(est.pose.rotation) @ R.T)[0]
    assert np.degrees(np.linalg.norm(dR)) < 1e-5


def test_wrong_pixel_convention_is_flagged(cam):
    pose = Pose.from_euler([-0.08, -0.05, 0.42], [28.0, -17.0, 68.0], degrees=True)
    uv = hullnav.project(cam, pose, BOARD, pixels="opencv").xy
    with pytest.warns(hullnav.PoorFitWarning, match="does not fit"):
        est = hullnav.estimate_pose(cam, BOARD, uv, sigma_px=0.3)  # raw pixels, default "centered"
    assert not est.fit_ok and not est.ok and est.rms_ratio > 3 and "POOR FIT" in repr(est)
    with pytest.raises(hullnav.InvalidInputError, match="pixels"):
        hullnav.estimate_pose(cam, BOARD, uv, pixels="cv2")


def test_three_points_with_initial(cam):
    truth = Pose.from_euler([-0.08, -0.05, 0.42], [28.0, -17.0, 68.0], degrees=True)
    pts = BOARD[[0, 8, 49]]
    uv = hullnav.project(cam, truth, pts, pixels="opencv").xy
    start = Pose.from_euler([-0.075, -0.052, 0.43], [27.0, -16.0, 69.0], degrees=True)
    est = hullnav.estimate_pose(cam, pts, uv, initial=start, pixels="opencv")
    np.testing.assert_allclose(est.pose.position, truth.position, atol=1e-9)
    with pytest.raises(hullnav.TooFewPointsError):
        hullnav.estimate_pose(cam, pts, uv, pixels="opencv")


def test_gimbal_lock_estimate_reports_rotvec_covariance():
    cam = Camera.paper()
    pts = np.random.default_rng([12, 2]).uniform(-1, 1, (12, 3))
    pose = Pose.from_euler([0.0, 0.0, 10.0], [20.0, 90.0, 5.0], degrees=True)
    xy = hullnav.project(cam, pose, pts).xy
    est = hullnav.estimate_pose(cam, pts, xy)
    assert est.covariance_attitude == "rotvec" and np.isfinite(est.covariance).all()
    np.testing.assert_allclose(est.pose.position, pose.position, atol=1e-8)


def test_hull_tolerance_on_exact_and_noisy_grid():
    cam = Camera.paper()
    pose = Pose.from_euler([0.1, -0.05, 1.3], [20.0, 11.0, 29.0], degrees=True)
    xy = hullnav.project(cam, pose, BOARD).xy
    # rounding makes the collinear edge points strictly convex: the strict primitive keeps them, the
    # selection engine's hull drops them at the rounding level (issue #21)
    exact = hullnav.convex_hull(xy)
    assert len(exact) > 4
    corners = {0, 8, 45, 53}
    assert set(hullnav.convex_hull(xy, tol_px=1e-6).tolist()) == corners
    np.testing.assert_array_equal(hullnav.convex_hull(xy, tol_px=0.0), exact)
    noisy = xy + np.random.default_rng([12, 3]).normal(0, 0.2, xy.shape)
    assert set(hullnav.convex_hull(noisy, tol_px=1.0).tolist()) == corners
    with pytest.raises(hullnav.InvalidInputError, match="tol_px"):
        hullnav.convex_hull(xy, tol_px=-1.0)
    # select(method="hull", hull_tol_px=...) goes through the engine's hull
    s = hullnav.select(cam, pose, BOARD, "hull", hull_tol_px=1e-6)
    assert set(s.indices.tolist()) == corners
    assert set(hullnav.select(cam, pose, BOARD, "hull").indices.tolist()) == corners
    with pytest.raises(hullnav.InvalidInputError, match="hull_tol_px"):
        hullnav.select(cam, pose, BOARD, "hull", hull_tol_px=float("nan"))


def test_select_from_image_and_pose_from_image_opencv_pixels(cam):
    pose = Pose.from_euler([-0.08, -0.05, 0.42], [28.0, -17.0, 68.0], degrees=True)
    rng = np.random.default_rng([12, 4])
    uv = hullnav.project(cam, pose, BOARD, pixels="opencv").xy + rng.normal(0, 0.1, (54, 2))
    sel = hullnav.select_from_image(cam, BOARD, uv, "hull", pixels="opencv")
    assert set(sel.indices.tolist()) == {0, 8, 45, 53}
    res = hullnav.pose_from_image(cam, BOARD, uv, "exchange", k=8, sigma_px=0.1, pixels="opencv")
    assert res.estimate.fit_ok
    assert np.linalg.norm(np.asarray(res.pose.position) - np.asarray(pose.position)) < 2e-3
    cons = hullnav.reject_outliers(cam, BOARD, uv, pixels="opencv")
    assert cons.n_inliers == 54


def test_calibration_files_round_trip(tmp_path, cam):
    yml = tmp_path / "cam.yml"
    fs = cv2.FileStorage(str(yml), cv2.FILE_STORAGE_WRITE)
    fs.write("image_width", SIZE[0])
    fs.write("image_height", SIZE[1])
    fs.write("camera_matrix", K)
    fs.write("distortion_coefficients", DIST.reshape(1, 5))
    fs.release()
    c = hullnav.read_camera(yml)  # written by OpenCV
    np.testing.assert_array_equal(c.K, K)
    np.testing.assert_array_equal(c.to_opencv()[1], DIST)
    ours = tmp_path / "ours.yaml"
    hullnav.write_camera(cam, ours)
    fs = cv2.FileStorage(str(ours), cv2.FILE_STORAGE_READ)  # read back by OpenCV
    np.testing.assert_array_equal(fs.getNode("camera_matrix").mat(), K)
    np.testing.assert_array_equal(fs.getNode("distortion_coefficients").mat().ravel(), DIST)
    assert fs.getNode("image_width").real() == 640
    fs.release()
    js = tmp_path / "cam.json"
    hullnav.write_camera(cam, js)
    assert json.loads(js.read_text())["image_size"] == [640.0, 480.0]
    np.testing.assert_array_equal(hullnav.read_camera(js).K, K)
    bad = tmp_path / "bad.yml"
    bad.write_text("%YAML:1.0\n---\nimage_width: 640\n")
    with pytest.raises(hullnav.InvalidInputError, match="camera_matrix"):
        hullnav.read_camera(bad)


pytestmark = []
if have_compiler():
    exe = program_fixture(ROOT / "tests" / "cpp" / "test_camera.cpp")

    def test_cpp_camera_program(exe):
        out = run(exe)
        assert "FAIL" not in out, out
