"""From images to pose: outlier rejection, selection from measured image points, the demo, the approach."""

from __future__ import annotations

import json

import numpy as np
import pytest

import hullnav
from hullnav import (
    Camera,
    InvalidInputError,
    Pose,
    TooFewPointsError,
    pose_from_image,
    project,
    reject_outliers,
    select_from_image,
)

CAM = Camera.from_sensor(3.8, 8.9, 1280, 768)
POSE = Pose.from_euler([0.3, -0.2, 5.0], [20.0, 15.0, 10.0], degrees=True)


def scene(trial, frac, n=40, depth=0.0, sigma=0.5):
    """n target points, noisy image points, a fraction replaced by mismatches near the target."""
    rng = np.random.default_rng([trial, int(round(frac * 100)), 11])
    pts = np.zeros((n, 3))
    pts[:, :2] = rng.uniform(-0.5, 0.5, (n, 2))
    if depth:
        pts[:, 2] = rng.uniform(-depth / 2, depth / 2, n)
    xy0 = project(CAM, POSE, pts).xy
    xy = xy0 + rng.normal(0, sigma, (n, 2))
    j = rng.choice(n, int(round(frac * n)), replace=False)
    lo, hi = xy.min(0), xy.max(0)
    c, h = (lo + hi) / 2, (hi - lo) * 0.75
    xy[j] = rng.uniform(c - h, c + h, (len(j), 2))
    bad = np.linalg.norm(xy - xy0, axis=1) > 3.0  # a mismatch that lands within 3 px is no outlier
    return pts, xy, bad


def errors(pose):
    return (
        float(np.linalg.norm(pose.position - POSE.position)),
        float(np.degrees(np.max(np.abs(pose.euler_rad - POSE.euler_rad)))),
    )


@pytest.mark.parametrize("frac", [0.1, 0.2, 0.3])
def test_mismatches_break_the_plain_hull_and_not_the_robust_one(frac):
    for trial in range(4):
        pts, xy, bad = scene(trial, frac)
        # Plain: the hull of all measured points, even linearised at and started from the true pose.
        plain = pose_from_image(CAM, pts, xy, "hull", robust=False, initial=POSE)
        assert np.any(bad[plain.selection.indices])  # the hull picks the mismatches first
        ep, ea = errors(plain.pose)
        assert ep > 0.15 or ea > 10.0, (trial, ep, ea)
        # Robust: RANSAC first, then the hull of the inliers; started from the consensus pose only.
        rob = pose_from_image(CAM, pts, xy, "hull", robust=True)
        assert not np.any(bad[rob.selection.indices])
        assert np.array_equal(rob.consensus.mask, ~bad) or np.sum(rob.consensus.mask & bad) == 0
        ep, ea = errors(rob.pose)
        pred = 0.5 * rob.selection.pdop
        assert ep < max(0.06, 5 * pred) and ea < 4.0, (trial, ep, ea, pred)


def test_reject_outliers_general_target_and_determinism():
    pts, xy, bad = scene(1, 0.3, n=50, depth=0.6)
    c = reject_outliers(CAM, pts, xy, seed=3)
    assert c.model == "p3p"
    assert np.sum(c.mask & bad) == 0 and np.sum(~c.mask & ~bad) <= 2
    assert errors(c.pose)[0] < 0.05
    c2 = reject_outliers(CAM, pts, xy, seed=3)
    assert np.array_equal(c.mask, c2.mask) and c.iterations == c2.iterations
    assert c.n_inliers == len(c.inliers) == len(pts) - len(c.outliers)
    # a planar target has no unique projection matrix
    pts, xy, bad = scene(2, 0.2)
    with pytest.raises(hullnav.DegenerateGeometryError, match="coplanar"):
        reject_outliers(CAM, pts, xy, model="dlt")


def test_reject_outliers_input_errors():
    pts, xy, _ = scene(0, 0.1)
    with pytest.raises(InvalidInputError, match="image_xy"):
        reject_outliers(CAM, pts, xy[:-1])
    with pytest.raises(InvalidInputError, match="model"):
        reject_outliers(CAM, pts, xy, model="fundamental")
    with pytest.raises(InvalidInputError, match="planar"):
        reject_outliers(CAM, pts + [0, 0, 0.1] * np.arange(len(pts))[:, None] / len(pts), xy, model="homography")
    with pytest.raises(InvalidInputError, match="threshold"):
        reject_outliers(CAM, pts, xy, threshold_px=0)
    with pytest.raises(TooFewPointsError):
        reject_outliers(CAM, pts[:3], xy[:3])
    bad = xy.copy()
    bad[0, 0] = np.nan
    with pytest.raises(InvalidInputError, match="finite"):
        reject_outliers(CAM, pts, bad)
    # pure noise: nothing agrees on a pose
    rng = np.random.default_rng([5])
    with pytest.raises(TooFewPointsError):
        reject_outliers(CAM, pts, rng.uniform(-300, 300, xy.shape), threshold_px=0.05, max_iterations=200)


def test_select_from_image_uses_the_measured_points():
    pts, xy, bad = scene(3, 0.0)
    sel = select_from_image(CAM, pts, xy, "hull")
    assert set(sel.indices.tolist()) == set(hullnav.convex_hull(xy).tolist())
    ref = hullnav.select(CAM, POSE, pts, "hull")
    assert sel.pdop == pytest.approx(ref.pdop, rel=0.1)  # DOP at the estimated pose vs at the truth
    ex = select_from_image(CAM, pts, xy, "exchange", k=8, pose=POSE)
    assert ex.k == 8 and ex.pdop <= hullnav.dop(CAM, POSE, pts, subset=sel.indices).pdop * 1.5
    # candidates restricted by a mask or indices; returned indices index the input rows
    mask = np.zeros(len(pts), bool)
    mask[::2] = True
    s2 = select_from_image(CAM, pts, xy, "hull", inliers=mask, pose=POSE)
    assert np.all(mask[s2.indices]) and s2.extra["n_candidates"] == mask.sum()
    s3 = select_from_image(CAM, pts, xy, "hull", inliers=np.flatnonzero(mask), pose=POSE)
    assert np.array_equal(np.sort(s2.indices), np.sort(s3.indices))
    with pytest.raises(InvalidInputError, match="unknown method"):
        select_from_image(CAM, pts, xy, "nope")
    with pytest.raises(InvalidInputError, match="mask"):
        select_from_image(CAM, pts, xy, inliers=mask[:-1])
    with pytest.raises(TooFewPointsError):
        select_from_image(CAM, pts, xy, inliers=[0, 1, 2])


def test_render_matches_the_camera_model():
    pytest.importorskip("cv2")
    from hullnav.image import vision as V

    tex = np.zeros((64, 96), np.uint8)
    uv = np.array([[0.0, 0.0], [95.0, 63.0], [40.3, 12.7]])
    pose = Pose.from_euler([0.1, -0.05, 1.5], [10.0, -20.0, 30.0], degrees=True)
    M = V.plate_homography(CAM, pose, tex.shape, 0.8)
    q = (M @ np.c_[uv, np.ones(3)].T).T
    got = V.image_to_hullnav(CAM, q[:, :2] / q[:, 2:])
    want = project(CAM, pose, V.texture_to_target(uv, tex.shape, 0.8)).xy
    np.testing.assert_allclose(got, want, atol=1e-9)
    # a bright texel lands where the camera model puts it (to within the render's resolution)
    tex[30:34, 46:50] = 255
    img = V.render_plate(CAM, pose, tex, 0.8, noise_dn=0).astype(float)
    vv, uu = np.mgrid[: img.shape[0], : img.shape[1]]
    u, v = (img * uu).sum() / img.sum(), (img * vv).sum() / img.sum()  # centroid of the bright patch
    c = V.hullnav_to_image(CAM, project(CAM, pose, V.texture_to_target([[47.5, 31.5]], tex.shape, 0.8)).xy)[0]
    assert abs(u - c[0]) <= 0.25 and abs(v - c[1]) <= 0.25
    with pytest.raises(InvalidInputError, match="behind"):
        V.render_plate(CAM, Pose.from_euler([0, 0, -2.0], [0, 0, 0], degrees=True), tex)
    with pytest.raises(InvalidInputError, match="texture"):
        V.texture("nope")


def test_demo_cli(run_cli, tmp_path):
    pytest.importorskip("cv2")
    pytest.importorskip("skimage")
    code, out, err = run_cli("demo", "--scene", "plate", "--out", tmp_path)
    assert code == 0, err
    d = json.loads((tmp_path / "demo.json").read_text())
    assert (tmp_path / "demo.png").stat().st_size > 20000
    for key in ("true", "estimated"):
        assert len(d[key]["position"]) == 3 and len(d[key]["attitude_deg"]) == 3
    assert d["n_features"] > d["n_inliers"] > d["n_selected"] >= 4
    assert d["n_features"] - d["n_inliers"] > 20  # the matcher does produce mismatches
    assert d["n_true_outliers_kept"] <= 0.05 * d["n_inliers"]
    assert d["position_error_m"] < 0.06 and d["attitude_error_deg"] < 3.0
    assert d["dop"]["pdop"] > d["dop_all_inliers"]["pdop"] > 0
    np.testing.assert_allclose(d["true"]["position"], [0.2, -0.1, 2.5])
    # the σ·DOP prediction is printed beside the measured error, and agrees with it in scale
    assert "predicted" in out and "σ·PDOP" in out
    np.testing.assert_allclose(d["predicted_position_sigma_m"], d["sigma_px"] * d["dop"]["pdop"])
    assert d["predicted_position_sigma_all_inliers_m"] < d["predicted_position_sigma_m"]
    assert 0.05 < d["position_error_m"] / d["predicted_position_sigma_m"] < 5


def test_demo_spacecraft_cli(run_cli, tmp_path):
    """The default demo: a rendered Tango frame with exact truth through detect, outlier rejection,
    selection and the estimate with per-point covariances."""
    pytest.importorskip("moderngl", reason="the render extra (moderngl) is not installed")
    code, out, err = run_cli("demo", "--out", tmp_path)
    assert code == 0, err
    d = json.loads((tmp_path / "demo.json").read_text())
    assert d["scene"] == "spacecraft" and d["config"]["target"] == "tango"
    assert (tmp_path / "demo.png").stat().st_size > 20000
    assert d["n_detections"] >= d["n_inliers"] >= 8 and d["n_landmarks"] >= 3
    sel, al = d["selected"], d["all_inliers"]
    assert len(sel["indices"]) == 8 and len(al["indices"]) == d["n_inliers"]
    for r in (sel, al):  # a pose from the rendered image: within 2 cm and 0.5 degrees at 8 m
        assert r["position_error_m"] < 0.02 and r["attitude_error_deg"] < 0.5
        assert r["predicted_position_sigma_m"] > 0 and np.isfinite(r["nees"])
    np.testing.assert_allclose(d["true"]["position"], [0.3, -0.2, 8.0])
    assert "NEES" in out and "predicted" in out
    for args, msg in ((("--plate-m", "1"), "--plate-m"), (("--target", "nosuch"), "--target")):
        code, out, err = run_cli("demo", "--out", tmp_path / "x", *args)
        assert code == 2 and msg in err and len(err.strip().splitlines()) == 1


def test_approach_runs_and_is_deterministic():
    from hullnav.studies.approach import ApproachConfig, run_approach

    cfg = ApproachConfig(frames=4, trials=2, repeats=1)
    a = run_approach(cfg, ("hull", "exchange", "all"))
    b = run_approach(cfg, ("hull", "exchange", "all"))
    for r in (a, b):
        for m in r["per_method"].values():
            m.pop("estimate_seconds"), m.pop("select_seconds"), m.pop("method_seconds")
        r.pop("summary"), r.pop("seconds_total"), r["ransac"].pop("seconds")
    assert json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)
    pm = a["per_method"]
    assert pm["all"]["k"][0] > pm["hull"]["k"][0] >= 4
    assert sum(pm["hull"]["failures"]) == 0 and sum(pm["hull"]["outliers_selected"]) == 0
    # the error shrinks as the chaser closes in, and stays near sigma * DOP
    assert pm["hull"]["rms_position_m"][-1] < pm["hull"]["rms_position_m"][0]
    ratio = np.array(pm["all"]["rms_position_m"]) / np.array(pm["all"]["predicted_position_m"])
    assert np.all(ratio < 4)


def test_approach_cli(run_cli, tmp_path):
    code, out, err = run_cli(
        "approach", "--frames", "3", "--trials", "1", "--methods", "hull,all", "--out", tmp_path, "--quiet"
    )
    assert code == 0, err
    res = json.loads((tmp_path / "summary.json").read_text())
    assert res["methods"] == ["hull", "all"] and len(res["range_m"]) == 3
    assert res["summary"]["all"]["estimate_time_vs_all"] == 1.0
    for f in res["figures"]:
        assert (tmp_path / f).stat().st_size > 10000


@pytest.mark.parametrize(
    "args, needle",
    [
        (("approach", "--outliers", "0.9"), "--outliers"),
        (("approach", "--methods", "nope"), "nope"),
        (("approach", "--points", "3"), "--points"),
        (("approach", "--frames", "0"), "--frames"),
        (("approach", "--init", "psychic"), "--init"),
        (("demo", "--method", "nope"), "nope"),
        (("demo", "--position", "0,0,-1"), "in front"),
        (("demo", "--texture", "nope"), "--texture"),
        (("demo", "--position", "1,2"), "--position"),
    ],
)
def test_cli_errors_exit_2(run_cli, tmp_path, args, needle):
    code, out, err = run_cli(*args, "--out", tmp_path)
    assert code == 2, (out, err)
    assert needle in err and len(err.strip().splitlines()) == 1
