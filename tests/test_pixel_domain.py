"""Points outside the camera's invertible distortion domain are outliers, not errors (issue #22).

A strongly distorted camera (k1 = -0.3, fx = fy = 500 px: the radial map folds back at a distorted
radius of about 351 px) and measured pixels past that radius.  ``reject_outliers``,
``pose_from_image`` and ``select_from_image`` drop such points (False in the consensus mask, never
candidates) and refuse only when too few valid points remain; ``estimate_pose`` itself still refuses
them.  Plus ``pose_from_image(ransac=...)``: unknown or misplaced keys are an ``InvalidInputError``
naming the key.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import hullnav
from hullnav import Pose
from hullnav.core.errors import InvalidInputError, TooFewPointsError

K = np.array([[500.0, 0.0, 320.0], [0.0, 500.0, 240.0], [0.0, 0.0, 1.0]])
M = 40
# Pixels (centred) beyond the fold radius, all inside the 640 x 480 image's corners or beyond.
FAR = np.array([[600.0, 0.0], [0.0, -500.0], [450.0, 400.0], [-380.0, 0.0], [300.0, 300.0], [-260.0, -260.0]])


@pytest.fixture(scope="module")
def cam():
    return hullnav.Camera.from_opencv(K, [-0.3, 0.0, 0.0, 0.0, 0.0], (640, 480))


@pytest.fixture(scope="module")
def scene(cam):
    rng = np.random.default_rng(7)
    pts = rng.uniform(-0.5, 0.5, (M, 3))
    pose = Pose.from_euler([0.05, -0.03, 5.0], [5.0, 10.0, 15.0], degrees=True)
    xy = hullnav.project(cam, pose, pts).xy
    assert np.isfinite(cam.undistort_points(xy)).all()
    for _, rows in CASES:
        u = cam.undistort_points(_corrupt(xy, rows))
        assert np.isnan(u[rows]).all() and np.isfinite(np.delete(u, rows, axis=0)).all()
    return pts, xy, pose


def _corrupt(xy, rows):
    bad = xy.copy()
    i = np.arange(len(rows))
    bad[rows] = FAR[i % len(FAR)] * (1.0 + 0.01 * i)[:, None]  # distinct, each farther out than FAR
    return bad


# (name, rows beyond the domain); "too_few" leaves 4 valid points (a pose needs 6 non-coplanar).
CASES = [
    ("one", [3]),
    ("several", [0, 5, 9, 17, 22, 31]),
    ("too_few", list(range(M - 4))),
]


def test_far_pixels_are_outside_the_domain(cam):
    assert not np.isfinite(cam.undistort_points(FAR)).any()


def test_estimate_pose_still_refuses(cam, scene):
    pts, xy, _ = scene
    with pytest.raises(hullnav.HullnavError):
        hullnav.estimate_pose(cam, pts, _corrupt(xy, [3]))


def _args(cam, xy, pixels):
    return xy if pixels == "centered" else xy + np.array([cam.cx, cam.cy])


@pytest.mark.parametrize("pixels", ["centered", "opencv"])
@pytest.mark.parametrize("with_cov", [False, True])
@pytest.mark.parametrize("name,rows", CASES, ids=[c[0] for c in CASES])
def test_reject_outliers(cam, scene, name, rows, with_cov, pixels):
    pts, xy, pose = scene
    bad = _args(cam, _corrupt(xy, rows), pixels)
    kw = {"point_cov": np.tile(np.diag([0.3, 0.5]), (M, 1, 1))} if with_cov else {}
    if name == "too_few":
        with pytest.raises(TooFewPointsError, match=f"{len(rows)} outside the camera's invertible distortion domain"):
            hullnav.reject_outliers(cam, pts, bad, pixels=pixels, **kw)
        return
    c = hullnav.reject_outliers(cam, pts, bad, pixels=pixels, **kw)
    assert c.mask.shape == (M,)
    assert not c.mask[rows].any()
    assert c.n_inliers == M - len(rows)
    assert np.allclose(c.pose.position, pose.position, atol=1e-6)


@pytest.mark.parametrize("pixels", ["centered", "opencv"])
@pytest.mark.parametrize("with_cov", [False, True])
@pytest.mark.parametrize("name,rows", CASES, ids=[c[0] for c in CASES])
def test_pose_from_image(cam, scene, name, rows, with_cov, pixels):
    pts, xy, pose = scene
    bad = _args(cam, _corrupt(xy, rows), pixels)
    kw = {"point_cov": np.diag([0.3, 0.5])} if with_cov else {}
    if name == "too_few":
        for robust in (True, False):
            with pytest.raises(TooFewPointsError, match=f"{len(rows)} outside"):
                hullnav.pose_from_image(cam, pts, bad, pixels=pixels, robust=robust, **kw)
        return
    for robust in (True, False):
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # an exact fit: no PoorFitWarning
            r = hullnav.pose_from_image(cam, pts, bad, k=8, pixels=pixels, robust=robust, **kw)
        assert not np.isin(r.selection.indices, rows).any()
        assert r.selection.extra["n_candidates"] == M - len(rows)
        assert np.allclose(r.pose.position, pose.position, atol=1e-6)
        assert np.allclose(r.pose.rotation, pose.rotation, atol=1e-6)
        if robust:
            assert not r.inlier_mask[rows].any() and r.inlier_mask.sum() == M - len(rows)


@pytest.mark.parametrize("pixels", ["centered", "opencv"])
@pytest.mark.parametrize("with_cov", [False, True])
@pytest.mark.parametrize("name,rows", CASES, ids=[c[0] for c in CASES])
@pytest.mark.parametrize("method", ["hull", "exchange"])
def test_select_from_image(cam, scene, name, rows, with_cov, pixels, method):
    pts, xy, pose = scene
    bad = _args(cam, _corrupt(xy, rows), pixels)
    kw = {"point_cov": np.tile(np.diag([0.3, 0.5]), (M, 1, 1))} if with_cov else {}
    if name == "too_few":
        with pytest.raises(TooFewPointsError, match=f"{len(rows)} outside"):
            hullnav.select_from_image(cam, pts, bad, method, k=8, pixels=pixels, **kw)
        return
    for lin in (None, pose):
        s = hullnav.select_from_image(cam, pts, bad, method, k=8, pixels=pixels, pose=lin, **kw)
        assert not np.isin(s.indices, rows).any()
        assert s.extra["n_candidates"] == M - len(rows)
        assert s.extra["n_outside_domain"] == len(rows)
        # The same selection as without the far points (their rows never were candidates).
        keep = np.setdiff1d(np.arange(M), rows)
        ref = hullnav.select_from_image(
            cam, pts, _args(cam, xy, pixels), method, k=8, pixels=pixels, pose=pose, inliers=keep, **kw
        )
        if lin is pose:
            assert np.array_equal(np.sort(s.indices), np.sort(ref.indices))


def test_select_inliers_mask_and_domain(cam, scene):
    """An explicit candidate set with a far point in it: that point is dropped, the rest stay."""
    pts, xy, pose = scene
    bad = _corrupt(xy, [3])
    s = hullnav.select_from_image(cam, pts, bad, "hull", k=6, pose=pose, inliers=np.arange(10))
    assert s.extra["n_candidates"] == 9 and s.extra["n_outside_domain"] == 1
    assert 3 not in s.indices


def test_pinhole_unchanged(scene):
    """A pinhole camera has no domain: far pixels are ordinary (gross) outliers, as before."""
    pts, xy, _ = scene
    cam = hullnav.Camera.from_opencv(K, None, (640, 480))
    c = hullnav.reject_outliers(cam, pts, _corrupt(xy, [3, 9]))
    assert c.mask.shape == (M,) and not c.mask[[3, 9]].any()


RANSAC_CASES = [
    ({"bogus": 1}, InvalidInputError, "'bogus'"),
    ({"threshold_px": 2.0}, InvalidInputError, "'threshold_px'"),
    ({"seed": 1}, InvalidInputError, "'seed'"),
    ({"pixels": "opencv"}, InvalidInputError, "'pixels'"),
    ({"point_cov": None}, InvalidInputError, "'point_cov'"),
    ({1: 2}, InvalidInputError, "unknown option 1"),
    ("model", InvalidInputError, "ransac must be a dict"),
    ([("model", "dlt")], InvalidInputError, "ransac must be a dict"),
    ({"model": "bogus"}, InvalidInputError, "model must be"),
    ({"max_iterations": 0}, InvalidInputError, "max_iterations"),
    ({"max_iterations": 2.5}, InvalidInputError, "max_iterations"),
    ({"confidence": 1.5}, InvalidInputError, "confidence"),
    ({"refine": -1}, InvalidInputError, "refine"),
    ({"min_inliers": "8"}, InvalidInputError, "min_inliers"),
    ({"batch": True}, InvalidInputError, "batch"),
]


@pytest.mark.parametrize("ransac,exc,match", RANSAC_CASES, ids=[str(c[0]) for c in RANSAC_CASES])
def test_ransac_options(cam, scene, ransac, exc, match):
    pts, xy, _ = scene
    with pytest.raises(exc, match=match):
        hullnav.pose_from_image(cam, pts, xy, ransac=ransac)


def test_ransac_checked_without_robust(cam, scene):
    pts, xy, _ = scene
    with pytest.raises(InvalidInputError, match="'bogus'"):
        hullnav.pose_from_image(cam, pts, xy, robust=False, ransac={"bogus": 1})


def test_ransac_good_options(cam, scene):
    pts, xy, pose = scene
    r = hullnav.pose_from_image(cam, pts, xy, k=8, ransac={"model": "dlt", "max_iterations": 200, "refine": 2})
    assert np.allclose(r.pose.position, pose.position, atol=1e-6)
    assert hullnav.pose_from_image(cam, pts, xy, k=8, ransac={}).consensus.n_inliers == M
