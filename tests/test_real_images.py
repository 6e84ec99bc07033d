"""Real photographs (issue #12): OpenCV's chessboard calibration images shipped in
examples/data/opencv-chessboard (Apache-2.0 AND BSD-3-Clause, see its README).  On three of them,
calibrated here with cv2.calibrateCamera like a user would: the all-corner pose agrees with
cv2.solvePnP + solvePnPRefineLM to the issue's target, the hull of the real detections with the
default tolerance is exactly the board's 4 corners, the calibration file round-trips, and
examples/real_images.py runs end to end on a subset.  A few seconds."""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys

import numpy as np
import pytest

import hullnav
from cpp_build import ROOT

cv2 = pytest.importorskip("cv2")

SCRIPT = ROOT / "examples" / "real_images.py"
DATA = ROOT / "examples" / "data" / "opencv-chessboard"
IMAGES = ("left01.jpg", "left02.jpg", "left03.jpg")
CORNERS = {0, 8, 45, 53}


def _script():
    spec = importlib.util.spec_from_file_location("real_images", SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def real(tmp_path_factory):
    ri = _script()
    board = ri.board_points()
    dets = []
    for name in IMAGES:
        gray, uv = ri.detect(cv2, DATA / name)
        assert uv is not None and uv.shape == (54, 2), f"no 9 x 6 board found in {name}"
        dets.append(uv)
    rms, K, dist, _, _ = ri.calibrate(cv2, board, dets, (640, 480))
    assert rms < 0.3, rms  # 0.15 px measured (window 7)
    yml = tmp_path_factory.mktemp("cal") / "camera.yml"
    hullnav.write_camera(hullnav.Camera.from_opencv(K, dist, (640, 480)), yml)
    return dict(board=board, dets=dets, K=K, dist=dist, cam=hullnav.read_camera(yml), yml=yml)


def test_calibration_round_trip_and_opencv_file(real):
    K2, d2, size = real["cam"].to_opencv()
    np.testing.assert_array_equal(K2, real["K"])
    np.testing.assert_array_equal(d2, real["dist"])
    assert tuple(size) == (640, 480)
    fs = cv2.FileStorage(str(real["yml"]), cv2.FILE_STORAGE_READ)
    np.testing.assert_array_equal(fs.getNode("distortion_coefficients").mat().ravel(), real["dist"])
    fs.release()
    # OpenCV's own calibration of these images (5 x 1 distortion, values wrapped over lines)
    ref = hullnav.read_camera(DATA / "left_intrinsics.yml")
    assert ref.fx == pytest.approx(535.91573396163199, rel=1e-15)
    assert ref.to_opencv()[1][4] == pytest.approx(0.23839153080878486, rel=1e-15)


@pytest.mark.parametrize("i", range(len(IMAGES)))
def test_pose_agrees_with_solvepnp_on_real_corners(real, i):
    board, uv = real["board"], real["dets"][i]
    ri = _script()
    R_cv, t_cv = ri.solvepnp(cv2, board, uv, real["K"], real["dist"])
    est = hullnav.estimate_pose(real["cam"], board, uv, sigma_px=0.2, pixels="opencv")
    assert est.converged and est.fit_ok
    dpos_mm = 1e3 * np.linalg.norm(np.asarray(est.pose.position) - t_cv)
    drot_deg = np.degrees(np.linalg.norm(ri.rotvec(np.asarray(est.pose.rotation) @ R_cv.T)))
    assert dpos_mm <= 0.05 and drot_deg <= 0.01, (IMAGES[i], dpos_mm, drot_deg)  # the target
    # and the centred convention with the same corners gives the same pose
    xy = uv - [real["cam"].cx, real["cam"].cy]
    est2 = hullnav.estimate_pose(real["cam"], board, xy, sigma_px=0.2)
    np.testing.assert_allclose(est2.pose.position, est.pose.position, atol=1e-12)


@pytest.mark.parametrize("i", range(len(IMAGES)))
def test_hull_of_real_detections_is_the_four_corners(real, i):
    board, uv, cam = real["board"], real["dets"][i], real["cam"]
    sel = hullnav.select_from_image(cam, board, uv, "hull", pixels="opencv")
    assert set(sel.indices.tolist()) == CORNERS, (IMAGES[i], sel.indices)
    strict = hullnav.select_from_image(cam, board, uv, "hull", pixels="opencv", hull_tol_px=0.0)
    assert len(strict.indices) > 4  # the tolerance is doing the work (10-17 measured)


def test_script_runs_end_to_end(tmp_path):
    out = tmp_path / "ri"
    res = subprocess.run(
        [sys.executable, str(SCRIPT), "--out", str(out), "--images", "3", "--draws", "8", "--k", "6"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert res.returncode == 0, res.stderr
    d = json.loads((out / "real_images.json").read_text())
    s = d["summary"]
    assert s["n_images"] == 3 and s["all_within_target"] and s["hull_is_4_corners"] == 3
    assert set(s["per_k"]["hull"]) >= {"hull", "exchange", "optimal", "greedy", "random"}
    assert set(s["per_k"]["k=6"]) >= {"exchange", "optimal", "greedy", "random"}
    for im in d["images"]:
        assert 0.05 < im["sigma_px"] < 0.5
        assert im["sets"]["hull"]["optimal"]["pdop"] <= im["sets"]["hull"]["hull"]["pdop"] * (1 + 1e-9)
        assert im["sets"]["hull"]["random"]["draws"] == 8
    assert d["calibration"]["read_back_max_abs_diff"] == 0.0 and d["calibration"]["opencv_reads_it"]
    for fig in ("real_images_corners.jpg", "real_images_solvepnp.png", "real_images_dop.png"):
        assert (out / fig).stat().st_size > 10_000
    bad = subprocess.run(
        [sys.executable, str(SCRIPT), "--out", str(out), "--images", "2"], capture_output=True, text=True, timeout=120
    )
    assert bad.returncode == 2 and "at least 3" in bad.stderr and "Traceback" not in bad.stderr
