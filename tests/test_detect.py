"""hullnav.image.detect.detect (issue #23): the keypoint front-end on rendered frames with exact truth.

Small SPEED+-like cameras (480 x 300, the SPEED+ field of view and distortion), the Tango target,
priors perturbed by a few cm and about 2 deg: landmarks within ~1 px of ``frame.keypoints_px`` with the
right index, generic features whose 3-D points lie on the model's surface and reproject with the true
pose, a grossly wrong prior giving fewer detections and not wrong ones, the landmark-only path (no
keyframe), hostile input.  Measured accuracy on full-size frames is in docs/detect.md.
"""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("trimesh", reason="hullnav.scene needs trimesh (pip install 'hullnav[render]')")
pytest.importorskip("moderngl", reason="rendering needs moderngl (pip install 'hullnav[render]')")
cv2 = pytest.importorskip("cv2", reason="the front-end needs opencv-python-headless (pip install 'hullnav[render]')")

import hullnav  # noqa: E402
from hullnav import InvalidInputError  # noqa: E402
from hullnav.image.detect import Detections, detect  # noqa: E402
from hullnav.scene import RenderUnavailableError, render, speedplus_camera, tango  # noqa: E402

CAM = speedplus_camera(scale=0.25)  # 480 x 300
SUN = np.array([0.4, -0.5, -0.75]) / np.linalg.norm([0.4, -0.5, -0.75])
# (range m, Euler angles deg): views where the Tango model shows several lit corners
VIEWS = [(3.5, (20, 30, 10)), (4.0, (-40, 10, 60)), (4.5, (70, 50, -20))]


def rotvec(v):
    v = np.asarray(v, float)
    th = np.linalg.norm(v)
    if th == 0:
        return np.eye(3)
    k = v / th
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(th) * K + (1 - np.cos(th)) * K @ K


def perturbed(pose, dt, dr_deg):
    return hullnav.Pose.from_matrix(
        np.asarray(pose.position) + dt, rotvec(np.radians(dr_deg)) @ np.asarray(pose.rotation)
    )


@pytest.fixture(scope="module")
def target():
    return tango()


@pytest.fixture(scope="module")
def frames(target):
    out = []
    try:
        for i, (r, ang) in enumerate(VIEWS):
            pose = hullnav.Pose.from_euler([0.05, -0.03, r], ang, degrees=True)
            fr = render(CAM, pose, target, SUN, noise_sigma=2.0, blur_sigma=0.6, seed=i)
            prior = perturbed(pose, [0.03, -0.02, 0.04], [1.5, -1.0, 2.0])
            out.append((fr, prior, detect(fr.image, CAM, target, prior, sun=SUN, seed=i)))
    except RenderUnavailableError as exc:
        pytest.skip(f"no headless OpenGL context (EGL/Mesa: apt-get install libegl1 libgl1-mesa-dri): {exc}")
    return out


def landmark_errors(fr, det):
    L = det.index >= 0
    return np.hypot(*(det.uv[L] - fr.keypoints_px[det.index[L]]).T)


def test_detections_are_consistent(frames):
    for _, _, det in frames:
        assert isinstance(det, Detections)
        n = len(det)
        assert det.points.shape == (n, 3) and det.uv.shape == (n, 2) and det.cov.shape == (n, 2, 2)
        assert det.index.shape == det.response.shape == det.scale.shape == det.window.shape == (n,)
        assert np.all(np.linalg.eigvalsh(det.cov) > 0)  # SPD, every detection
        np.testing.assert_allclose(det.cov, np.swapaxes(det.cov, 1, 2))
        L = det.landmarks
        np.testing.assert_array_equal(det.points[L], fr_target_points(det))
        assert len(set(det.index[L].tolist())) == L.sum()  # one detection per keypoint
        assert set(det.index[L].tolist()) <= set(det.searched.tolist())
        assert det.noise_sigma == pytest.approx(2.0, rel=0.25)
        assert "Detections(" in repr(det)


def fr_target_points(det):
    return tango().keypoints[det.index[det.landmarks]]


def test_landmarks_within_a_pixel_with_the_right_index(frames):
    errs = np.concatenate([landmark_errors(fr, det) for fr, _, det in frames])
    assert len(errs) >= 12, len(errs)  # 19 of 26 visible and lit keypoints found (measured)
    assert np.median(errs) < 0.4, errs  # measured median 0.15 px
    assert np.mean(errs < 1.0) >= 0.85 and errs.max() < 3.0, errs
    for fr, _, det in frames:  # only keypoints the truth says are visible
        assert np.all(fr.visible[det.index[det.landmarks]])


def test_generic_points_lie_on_the_surface_and_reproject(frames, target):
    d_all, m2_all, dist_all = [], [], []
    for fr, _, det in frames:
        G = ~det.landmarks
        if not G.any():
            continue
        # back-projected through the keyframe's depth: on the model's surface
        dist_all.append(target.mesh.nearest.on_surface(det.points[G])[1])
        # and where the true pose puts them, within their covariance ((sigma_0 s^gamma)^2 I)
        d = det.uv[G] - hullnav.project(CAM, fr.pose, det.points[G], pixels="opencv").xy
        d_all.append(d)
        m2_all.append(np.einsum("ni,nij,nj->n", d, np.linalg.inv(det.cov[G]), d))
        np.testing.assert_array_equal(det.window[G], 0)
        assert np.all(det.scale[G] >= 1.0)
    dist, d, m2 = np.concatenate(dist_all), np.vstack(d_all), np.concatenate(m2_all)
    assert len(d) >= 20, len(d)
    assert np.percentile(dist, 90) < 0.01, np.sort(dist)[-5:]  # metres
    e = np.hypot(*d.T)
    assert np.median(e) < 2.0 and e.max() < 9.0, np.sort(e)  # measured median 1.0-1.3 px
    assert np.mean(m2 < 13.8) >= 0.85, np.sort(m2)  # chi2_2's 99.9 % point; measured 0.87-0.99 per frame


def test_wrong_prior_gives_fewer_detections_not_wrong_ones(frames, target):
    fr, _, good = frames[0]
    for dt, dr in (
        ([0.0, 0.0, 0.0], [0.0, 0.0, 35.0]),
        ([0.4, -0.3, 0.0], [0.0, 0.0, 0.0]),
        ([0.0, 0.0, 0.0], [30, -25, 0]),
    ):
        bad = perturbed(fr.pose, dt, dr)
        det = detect(fr.image, CAM, target, bad, sun=SUN)
        e = landmark_errors(fr, det)
        assert np.all(e < 3.0), (dt, dr, e)  # no wrong landmark
        assert det.landmarks.sum() <= good.landmarks.sum()
        G = ~det.landmarks
        if G.any():
            eg = np.hypot(*(det.uv[G] - hullnav.project(CAM, fr.pose, det.points[G], pixels="opencv").xy).T)
            assert np.mean(eg < 5.0) >= 0.9, np.sort(eg)


def test_landmarks_with_and_without_a_keyframe(frames, target):
    fr, prior, full = frames[1]
    # no generic features, the keyframe still corrects the landmarks
    det = detect(fr.image, CAM, target, prior, sun=SUN, generic=False)
    assert det.keyframe is not None and np.all(det.landmarks)  # refined_prior: the landmarks' own consensus
    e = landmark_errors(fr, det)
    assert len(e) >= 3 and np.all(e < 3.0), e
    # nothing rendered: the corners the detector sees, not the keypoints; a thin antenna's tip is
    # found where it becomes visible (measured up to ~7 px short of the keypoint), the body's corners
    # within a few pixels
    bare = detect(fr.image, CAM, target, prior, sun=SUN, generic=False, correct_bias=False, min_ncc=-1.0)
    assert bare.keyframe is None
    np.testing.assert_array_equal(bare.bias, 0.0)
    e = landmark_errors(fr, bare)
    body = bare.index < 8
    assert body.sum() >= 3 and np.all(e[body] < 3.0), e
    assert len(bare) >= len(det)


def test_second_pass_renders_its_keyframe_at_the_refined_prior(frames, target):
    fr, prior, det = frames[0]
    assert det.prior is prior and det.refined_prior is not None
    one = detect(fr.image, CAM, target, prior, sun=SUN, seed=0, passes=1)
    np.testing.assert_array_equal(one.keyframe.pose.position, prior.position)
    # two passes: the keyframe is the first pass's refined prior, nearer the truth than the prior
    two = detect(fr.image, CAM, target, prior, sun=SUN, seed=0, passes=2, max_passes=2)
    kf = np.asarray(two.keyframe.pose.position)
    np.testing.assert_array_equal(kf, one.refined_prior.position)
    assert np.linalg.norm(kf - fr.pose.position) < np.linalg.norm(np.asarray(prior.position) - fr.pose.position)
    assert "passes: 2" in two.notes
    # the default runs more passes only while a pass moved the matches: a huge converge_px stops at two
    np.testing.assert_array_equal(detect(fr.image, CAM, target, prior, sun=SUN, seed=0, converge_px=1e4).uv, two.uv)
    done = [int(n.split()[-1]) for n in det.notes if n.startswith("passes: ")]
    assert len(done) == 1 and 2 <= done[0] <= 4


def test_deterministic(frames, target):
    fr, prior, det = frames[2]
    again = detect(fr.image, CAM, target, prior, sun=SUN, seed=2)
    np.testing.assert_array_equal(again.uv, det.uv)
    np.testing.assert_array_equal(again.index, det.index)


@pytest.mark.parametrize(
    ("image", "kw", "match"),
    [
        (np.zeros((0, 0), np.uint8), {}, "camera's image"),
        (np.zeros((300, 480), np.float32), {}, "uint8"),
        (np.zeros((300, 480, 3), np.uint8), {}, "2-D"),
        (np.zeros((200, 320), np.uint8), {}, "camera's image"),
        ("image", {}, "numpy array"),
        (np.zeros((300, 480), np.uint8), {"search_px": -1.0}, "search_px"),
        (np.zeros((300, 480), np.uint8), {"search_px": np.nan}, "search_px"),
        (np.zeros((300, 480), np.uint8), {"features": "surf"}, "features"),
        (np.zeros((300, 480), np.uint8), {"max_features": 0}, "max_features"),
        (np.zeros((300, 480), np.uint8), {"window": 1}, "window"),
        (np.zeros((300, 480), np.uint8), {"generic": "yes"}, "generic"),
        (np.zeros((300, 480), np.uint8), {"min_ncc": 2.0}, "min_ncc"),
        (np.zeros((300, 480), np.uint8), {"ratio": 1.5}, "ratio"),
        (np.zeros((300, 480), np.uint8), {"seed": -1}, "seed"),
        (np.zeros((300, 480), np.uint8), {"passes": 0}, "passes"),
        (np.zeros((300, 480), np.uint8), {"max_passes": 0}, "max_passes"),
        (np.zeros((300, 480), np.uint8), {"converge_px": -1.0}, "converge_px"),
        (np.zeros((300, 480), np.uint8), {"generic_sigma": 1.0}, "generic_sigma"),
        (np.zeros((300, 480), np.uint8), {"generic_sigma": (-1.0, 0.3)}, "generic_sigma"),
        (np.zeros((300, 480), np.uint8), {"sun": [0.0, 0.0, 0.0]}, "[Ss]un"),
    ],
)
def test_hostile_input(target, image, kw, match):
    prior = hullnav.Pose.from_euler([0.0, 0.0, 4.0], [20, 30, 10], degrees=True)
    with pytest.raises(InvalidInputError, match=match):
        detect(image, CAM, target, prior, **kw)


def test_hostile_camera_pose_target(target):
    img = np.zeros((300, 480), np.uint8)
    prior = hullnav.Pose.from_euler([0.0, 0.0, 4.0], [20, 30, 10], degrees=True)
    with pytest.raises(InvalidInputError, match="camera"):
        detect(img, "cam", target, prior)
    with pytest.raises(InvalidInputError, match="prior_pose"):
        detect(img, CAM, target, np.eye(4))
    with pytest.raises(InvalidInputError, match="target"):
        detect(img, CAM, "tango", prior)


def test_blank_image_gives_no_detections(target):
    prior = hullnav.Pose.from_euler([0.0, 0.0, 4.0], [20, 30, 10], degrees=True)
    rng = np.random.default_rng(0)
    img = np.clip(rng.normal(20, 2, (300, 480)), 0, 255).astype(np.uint8)
    try:
        det = detect(img, CAM, target, prior, sun=SUN)
    except RenderUnavailableError as exc:
        pytest.skip(f"no headless OpenGL context: {exc}")
    assert len(det) <= 2  # pure noise: no corner survives the tests (a chance ORB match at most)


# ---- the pose's noise model beyond the per-point covariances (docs/detect.md, "Coverage") ----


def _synthetic_set(n=30, seed=4, r=8.0):
    from hullnav.image.detect import frame_variance_factor  # noqa: F401 - the import is the test's first check

    rng = np.random.default_rng(seed)
    cam = speedplus_camera()
    pose = hullnav.Pose.from_matrix([0.1, -0.05, r], rotvec([0.3, -0.2, 0.5]))
    pts = rng.uniform(-0.8, 0.8, (n, 3))
    uv = np.asarray(hullnav.project(cam, pose, pts, pixels="opencv").xy, float)
    cov = np.array([np.diag(rng.uniform(0.2, 0.8, 2) ** 2) for _ in range(n)])
    return cam, pose, pts, uv, cov, rng


def test_common_mode_covariance_is_the_estimate_response_to_a_common_shift():
    from hullnav.image.detect import common_mode_covariance
    from hullnav.studies.speedplus import pose_error

    cam, pose, pts, uv, cov, rng = _synthetic_set()
    common = np.arange(len(pts)) % 3 != 0
    base = hullnav.estimate_pose(cam, pts, uv, initial=pose, point_cov=cov, pixels="opencv", attitude="rotvec")
    G = []
    for axis in range(2):  # the estimate's response to every common point moved by h along one axis
        h = 1e-3
        moved = uv.copy()
        moved[common, axis] += h
        e = hullnav.estimate_pose(cam, pts, moved, initial=pose, point_cov=cov, pixels="opencv", attitude="rotvec")
        G.append(pose_error(e.pose, base.pose) / h)
    G = np.array(G).T
    got = common_mode_covariance(cam, base.pose, pts, cov, common, sigma_px=0.3)
    want = 0.09 * G @ G.T
    assert np.allclose(got, want, rtol=2e-3, atol=1e-6 * np.abs(want).max())
    assert np.allclose(common_mode_covariance(cam, base.pose, pts, cov, common, sigma_px=0.6), 4 * got, rtol=1e-9)
    assert np.array_equal(common_mode_covariance(cam, base.pose, pts, cov, np.zeros(len(pts), bool)), np.zeros((6, 6)))
    assert np.linalg.matrix_rank(got, tol=1e-9 * np.abs(got).max()) == 2  # two shift modes


def test_frame_variance_factor_measures_the_scatter():
    from hullnav.image.detect import frame_variance_factor

    cam, pose, pts, uv, cov, rng = _synthetic_set(n=200)
    noise = np.array([rng.multivariate_normal(np.zeros(2), 9.0 * c) for c in cov])  # 3 sigma
    e = hullnav.estimate_pose(cam, pts, uv + noise, initial=pose, point_cov=cov, pixels="opencv", warn=False)
    f = frame_variance_factor(cam, pts, uv + noise, cov, e.pose)
    assert 7.5 < f < 10.5
    assert frame_variance_factor(cam, pts, uv, cov, pose) == 1.0  # never below 1
    with pytest.raises(InvalidInputError):
        frame_variance_factor(cam, pts, uv[:-1], cov, pose)
    with pytest.raises(InvalidInputError):
        frame_variance_factor(cam, pts, uv, -cov, pose)


def test_common_mode_covariance_hostile_input():
    from hullnav.image.detect import common_mode_covariance

    cam, pose, pts, uv, cov, _ = _synthetic_set(n=8)
    common = np.ones(8, bool)
    for bad in (
        dict(common=np.ones(7, bool)),
        dict(common=np.ones(8)),
        dict(sigma_px=-1.0),
        dict(sigma_px=float("nan")),
        dict(points=pts[:2], point_cov=cov[:2], common=common[:2]),
        dict(point_cov=np.full((8, 2, 2), np.nan)),
        dict(pose="pose"),
    ):
        kw = dict(camera=cam, pose=pose, points=pts, point_cov=cov, common=common) | bad
        sigma = kw.pop("sigma_px", 0.2)
        with pytest.raises(InvalidInputError):
            common_mode_covariance(
                kw["camera"], kw["pose"], kw["points"], kw["point_cov"], kw["common"], sigma_px=sigma
            )
