"""Camera, pose, projection, analytic Jacobian and DOP against independent references."""

from __future__ import annotations

import numpy as np
import pytest

import hullnav
from hullnav.core import _reference as ref

CAM = hullnav.Camera.paper()
PAPER_T = [0.5, 1.0, 10.0]
PAPER_A = np.radians([30.0, 10.0, 25.0])


def plane_points(rng, n, size=1.0):
    return np.c_[rng.uniform(-size / 2, size / 2, (n, 2)), np.zeros(n)]


# ---------------------------------------------------------------- camera and pose
def test_paper_camera():
    assert CAM.fx == pytest.approx(3.8e-3 / 8.9e-6)
    assert CAM.fy == CAM.fx
    assert (CAM.cx, CAM.cy, CAM.width, CAM.height) == (640.0, 384.0, 1280.0, 768.0)
    c = hullnav.Camera.from_sensor(3.8, (8.9, 4.45), 1280, 768)
    assert c.fy == pytest.approx(2 * c.fx)
    c = hullnav.Camera(500.0, width=640, height=480)
    assert (c.fx, c.fy, c.cx, c.cy) == (500.0, 500.0, 320.0, 240.0)


def test_one_paper_sensor():
    """The Python copy of Table 1 (hullnav.core.sensor, read by every configuration) is the C++
    Camera::paper(), and the configurations' defaults are that copy."""
    from hullnav.campaign.config import normalise
    from hullnav.core.sensor import PAPER_SENSOR
    from hullnav.studies.approach import ApproachConfig
    from hullnav.studies.demo import DemoConfig
    from hullnav.studies.validate import Scenario

    c = hullnav.Camera.from_sensor(
        PAPER_SENSOR["focal_mm"], PAPER_SENSOR["pixel_um"], PAPER_SENSOR["width"], PAPER_SENSOR["height"]
    )
    assert (c.fx, c.fy, c.cx, c.cy, c.width, c.height) == (CAM.fx, CAM.fy, CAM.cx, CAM.cy, CAM.width, CAM.height)
    for cfg in (ApproachConfig(), DemoConfig()):
        k = cfg.camera()
        assert (k.fx, k.fy, k.cx, k.cy, k.width, k.height) == (CAM.fx, CAM.fy, CAM.cx, CAM.cy, CAM.width, CAM.height)
    sc = Scenario()
    assert {k: getattr(sc, k) for k in PAPER_SENSOR} == PAPER_SENSOR
    cam = normalise({"trials": 1, "methods": {"hull": {}}, "grid": [{"points": [5], "methods": ["hull"]}]})["camera"]
    assert {k: cam[k] for k in PAPER_SENSOR} == PAPER_SENSOR


@pytest.mark.parametrize(
    "args",
    [
        (0, 8.9, 1280, 768),
        (3.8, -1, 1280, 768),
        (3.8, 8.9, 0, 768),
        (float("nan"), 8.9, 1280, 768),
        (3.8, (1, 2, 3), 10, 10),
    ],
)
def test_bad_camera(args):
    with pytest.raises(hullnav.InvalidInputError):
        hullnav.Camera.from_sensor(*args)


def test_euler_matrix_as_printed():
    rng = np.random.default_rng(3)
    for _ in range(20):
        a = rng.uniform(-np.pi, np.pi, 3)
        a[1] /= 2.0
        pose = hullnav.Pose.from_euler([0, 0, 1], a, degrees=False)
        R = pose.rotation
        np.testing.assert_allclose(R, ref.euler_paper(*a), atol=1e-15)
        np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-14)
        assert np.linalg.det(R) == pytest.approx(1.0)
        # A 3-2-1 sequence of frame rotations: C = R1(phi) R2(theta) R3(psi).
        c, s = np.cos, np.sin
        R1 = np.array([[1, 0, 0], [0, c(a[0]), s(a[0])], [0, -s(a[0]), c(a[0])]])
        R2 = np.array([[c(a[1]), 0, -s(a[1])], [0, 1, 0], [s(a[1]), 0, c(a[1])]])
        R3 = np.array([[c(a[2]), s(a[2]), 0], [-s(a[2]), c(a[2]), 0], [0, 0, 1]])
        np.testing.assert_allclose(R, R1 @ R2 @ R3, atol=1e-14)
        np.testing.assert_allclose(pose.euler_rad, a, atol=1e-12)


def test_pose_constructors_agree():
    p = hullnav.Pose.from_euler(PAPER_T, [30, 10, 25], degrees=True)
    np.testing.assert_allclose(p.position, PAPER_T)
    np.testing.assert_allclose(np.degrees(p.euler_rad), [30, 10, 25], atol=1e-12)
    q = hullnav.Pose.from_quaternion(PAPER_T, p.quaternion)
    np.testing.assert_allclose(q.rotation, p.rotation, atol=1e-14)
    r = hullnav.Pose.from_matrix(PAPER_T, p.rotation)
    np.testing.assert_allclose(r.euler_rad, p.euler_rad, atol=1e-12)
    s = hullnav.Pose.from_matrix(np.array(PAPER_T), p.rotation.tolist())
    np.testing.assert_allclose(s.rotation, p.rotation)
    np.testing.assert_array_equal(
        hullnav.Pose.from_euler(PAPER_T, np.radians([30, 10, 25]), degrees=False).position, p.position
    )
    # quaternion convention: Hamilton (w, x, y, z), a 90 deg turn about z
    z90 = hullnav.Pose.from_quaternion([0, 0, 1], [np.sqrt(0.5), 0, 0, np.sqrt(0.5)])
    np.testing.assert_allclose(z90.rotation @ [1, 0, 0], [0, 1, 0], atol=1e-15)


@pytest.mark.parametrize(
    "bad",
    [
        lambda: hullnav.Pose.from_euler([0, 0], [0, 0, 0], degrees=True),
        lambda: hullnav.Pose.from_euler([0, 0, float("inf")], [0, 0, 0], degrees=True),
        lambda: hullnav.Pose.from_euler([0, 0, 1], "abc", degrees=True),
        lambda: hullnav.Pose.from_matrix([0, 0, 1], np.diag([1.0, 1.0, -1.0])),
        lambda: hullnav.Pose.from_matrix([0, 0, 1], 2 * np.eye(3)),
        lambda: hullnav.Pose.from_quaternion([0, 0, 1], [1, 1, 0, 0]),
        lambda: hullnav.Pose.from_matrix([0, 0, 1], np.eye(2)),
        lambda: hullnav.Pose.from_euler([0, 0, 1], [0, 0, float("nan")], degrees=False),
    ],
)
def test_bad_pose(bad):
    with pytest.raises(hullnav.InvalidInputError):
        bad()


# ---------------------------------------------------------------- projection
def test_projection_and_visibility():
    pose = hullnav.Pose.from_euler(PAPER_T, PAPER_A, degrees=False)
    rng = np.random.default_rng(4)
    pts = plane_points(rng, 50)
    proj = hullnav.project(CAM, pose, pts)
    np.testing.assert_allclose(proj.xy, ref.project(CAM.fx, pose.rotation, PAPER_T, pts), rtol=1e-12, atol=1e-12)
    assert proj.visible.all() and proj.n_visible == 50
    # one point far to the side (outside the image), one behind the camera
    extra = np.array([[30.0, 0.0, 0.0], [0.0, 0.0, -40.0]])
    proj = hullnav.project(CAM, hullnav.Pose.from_euler([0, 0, 10], [0, 0, 0], degrees=True), np.r_[pts, extra])
    assert proj.status[-2] == 1 and proj.status[-1] == 2
    assert np.isnan(proj.xy[-1]).all() and np.isfinite(proj.xy[-2]).all()
    assert proj.in_front[-2] and not proj.in_front[-1]
    assert 50 not in proj.visible_indices and 51 not in proj.visible_indices
    # planar (m, 2) input means z = 0
    np.testing.assert_array_equal(hullnav.project(CAM, pose, pts[:, :2]).xy, hullnav.project(CAM, pose, pts).xy)


def test_principal_point_offset():
    cam = hullnav.Camera(400.0, cx=100.0, cy=50.0, width=200, height=100)
    pose = hullnav.Pose.from_euler([0, 0, 4], [0, 0, 0], degrees=True)
    # x_p in [-cx, width - cx] is inside the image
    st = hullnav.project(cam, pose, [[0.99, 0.0, 0.0], [1.01, 0.0, 0.0], [-0.99, 0, 0], [-1.01, 0, 0]]).status
    assert st.tolist() == [0, 1, 0, 1]


# ---------------------------------------------------------------- Jacobian
def random_poses(rng, n):
    for _ in range(n):
        t = np.r_[rng.uniform(-2, 2, 2), rng.uniform(3, 30)]
        a = np.r_[rng.uniform(-np.pi, np.pi), rng.uniform(-1.3, 1.3), rng.uniform(-np.pi, np.pi)]
        yield t, a


def rel_err(A, B):
    """Per-point relative error of 2x6 blocks (Frobenius), the worst over points."""
    num = np.linalg.norm((A - B).reshape(len(A), -1), axis=1)
    den = np.linalg.norm(B.reshape(len(B), -1), axis=1)
    return float(np.max(num / den))


def test_jacobian_matches_finite_differences_euler():
    rng = np.random.default_rng(5)
    for t, a in random_poses(rng, 60):
        pts = rng.uniform(-1, 1, (12, 3))
        pose = hullnav.Pose.from_euler(t, a, degrees=False)
        H = (
            hullnav.jacobian(CAM, pose, pts, only_visible=False)
            if hullnav.project(CAM, pose, pts).visible.all()
            else hullnav._core.linearise(CAM, pose, pts, 0)[0]
        )
        Hn = ref.jacobian_numeric(CAM.fx, a, t, pts, h=1e-5)
        assert rel_err(H, Hn) <= 1e-7
        # the paper's scalar partials (typos corrected) give the same matrix
        assert rel_err(H, ref.jacobian_paper_partials(CAM.fx, a, t, pts)) <= 1e-12


def test_jacobian_matches_finite_differences_rotvec():
    rng = np.random.default_rng(6)

    def expm(w):
        th = np.linalg.norm(w)
        K = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
        if th == 0:
            return np.eye(3)
        return np.eye(3) + np.sin(th) / th * K + (1 - np.cos(th)) / th**2 * K @ K

    for t, a in random_poses(rng, 30):
        pts = rng.uniform(-1, 1, (10, 3))
        R = ref.euler_paper(*a)
        pose = hullnav.Pose.from_matrix(t, R)
        H = hullnav._core.linearise(CAM, pose, pts, 1)[0]
        Hn = np.zeros_like(H)
        h = 1e-5
        for j in range(6):
            dx = np.zeros(6)
            dx[j] = h
            up = ref.project(CAM.fx, expm(dx[3:]) @ R, t + dx[:3], pts)
            um = ref.project(CAM.fx, expm(-dx[3:]) @ R, t - dx[:3], pts)
            Hn[:, :, j] = (up - um) / (2 * h)
        assert rel_err(H, Hn) <= 1e-7


def test_jacobian_visibility_rules():
    pose = hullnav.Pose.from_euler([0, 0, 10], [0, 0, 0], degrees=True)
    pts = np.array([[0, 0, 0], [0.1, 0, 0], [30, 0, 0], [0, 0.1, 0.0]])
    with pytest.raises(hullnav.VisibilityError, match="outside the image"):
        hullnav.jacobian(CAM, pose, pts)
    assert hullnav.jacobian(CAM, pose, pts, only_visible=True).shape == (3, 2, 6)
    with pytest.raises(hullnav.VisibilityError, match="behind"):
        hullnav.jacobian(CAM, pose, np.r_[pts[:2], [[0, 0, -20.0]]])
    with pytest.raises(hullnav.InvalidInputError):
        hullnav.jacobian(CAM, pose, [[0, 0, np.nan]])
    with pytest.raises(hullnav.InvalidInputError):
        hullnav.jacobian(CAM, pose, pts, attitude="quaternion")


# ---------------------------------------------------------------- DOP
def test_dop_matches_numpy_reference():
    rng = np.random.default_rng(7)
    pose = hullnav.Pose.from_euler(PAPER_T, PAPER_A, degrees=False)
    for n in (4, 5, 10, 60):
        pts = plane_points(rng, n)
        d = hullnav.dop(CAM, pose, pts)
        p, a, g, G = ref.dop_numpy(CAM.fx, PAPER_A, PAPER_T, pts)
        assert (d.pdop, d.adop, d.gdop) == pytest.approx((p, a, g), rel=1e-10)
        np.testing.assert_allclose(d.covariance, G, rtol=1e-8, atol=1e-14)
        assert d.n_used == n and d.n_points == n
        np.testing.assert_array_equal(d.indices, np.arange(n))


def test_sigma_scalar_and_weighted():
    rng = np.random.default_rng(8)
    pose = hullnav.Pose.from_euler(PAPER_T, PAPER_A, degrees=False)
    pts = plane_points(rng, 20)
    d1 = hullnav.dop(CAM, pose, pts)
    d2 = hullnav.dop(CAM, pose, pts, sigma_px=0.5)
    assert d2.pdop == d1.pdop and d2.adop == d1.adop  # DOP is per pixel of noise
    np.testing.assert_allclose(d2.covariance, 0.25 * d1.covariance, rtol=1e-14)
    assert d2.position_sigma == pytest.approx(0.5 * d1.pdop)
    ones = hullnav.dop(CAM, pose, pts, sigma_px=np.ones(20))
    assert ones.pdop == pytest.approx(d1.pdop, rel=1e-14) and ones.weighted
    sig = rng.uniform(0.3, 3.0, 20)
    dw = hullnav.dop(CAM, pose, pts, sigma_px=sig)
    p, a, g, G = ref.dop(ref.jacobian_paper_partials(CAM.fx, PAPER_A, PAPER_T, pts), weights=1 / sig**2)
    assert (dw.pdop, dw.adop, dw.gdop) == pytest.approx((p, a, g), rel=1e-10)
    np.testing.assert_allclose(dw.covariance, G, rtol=1e-8, atol=1e-14)
    for bad in (np.ones(19), -np.ones(20), np.full(20, np.nan), 0.0, -1.0, float("inf"), "x"):
        with pytest.raises(hullnav.InvalidInputError):
            hullnav.dop(CAM, pose, pts, sigma_px=bad)


def test_subset_and_batch():
    rng = np.random.default_rng(9)
    pose = hullnav.Pose.from_euler(PAPER_T, PAPER_A, degrees=False)
    pts = plane_points(rng, 30)
    subs = np.array([rng.choice(30, 6, replace=False) for _ in range(50)])
    b = hullnav.dop(CAM, pose, pts, subset=subs)
    assert len(b) == 50 and b.valid.all()
    for i in (0, 17, 49):
        d = hullnav.dop(CAM, pose, pts, subset=subs[i])
        assert b.pdop[i] == pytest.approx(d.pdop, rel=1e-13)
        assert b.adop[i] == pytest.approx(d.adop, rel=1e-13)
        np.testing.assert_allclose(b.covariance[i], d.covariance, rtol=1e-12, atol=1e-16)
    # a degenerate row raises, naming the row; or is masked on request
    bad = subs.copy()
    bad[3] = [0, 1, 2, 3, 4, 4]
    with pytest.raises(hullnav.InvalidInputError, match="row 3"):
        hullnav.dop(CAM, pose, pts, subset=bad)
    m = hullnav.dop(CAM, pose, pts, subset=bad, errors="mask")
    assert not m.valid[3] and m.valid.sum() == 49 and np.isnan(m.pdop[3])
    with pytest.raises(hullnav.InvalidInputError, match="out of range"):
        hullnav.dop(CAM, pose, pts, subset=[0, 1, 2, 30])
    with pytest.raises(hullnav.InvalidInputError, match="duplicate"):
        hullnav.dop(CAM, pose, pts, subset=[0, 1, 2, 2])
    with pytest.raises(hullnav.InvalidInputError):
        hullnav.dop(CAM, pose, pts, subset=[0.5, 1, 2, 3])


def test_degenerate_geometry_raises():
    pose = hullnav.Pose.from_euler(PAPER_T, PAPER_A, degrees=False)
    rng = np.random.default_rng(10)
    pts = plane_points(rng, 10)
    with pytest.raises(hullnav.TooFewPointsError):
        hullnav.dop(CAM, pose, pts[:3])
    line = np.c_[np.linspace(-0.5, 0.5, 8), np.linspace(-0.2, 0.3, 8), np.zeros(8)]
    with pytest.raises(hullnav.DegenerateGeometryError):
        hullnav.dop(CAM, pose, line)
    same = np.repeat(pts[:1], 6, axis=0)
    with pytest.raises(hullnav.DegenerateGeometryError):
        hullnav.dop(CAM, pose, same)
    with pytest.raises(hullnav.InvalidInputError, match="not finite"):
        hullnav.dop(CAM, pose, np.r_[pts, [[np.nan, 0, 0]]])
    with pytest.raises(hullnav.VisibilityError, match="behind"):
        hullnav.dop(CAM, pose, np.r_[pts, [[0, 0, -50.0]]])
    far = np.r_[pts, [[40.0, 0, 0]]]
    with pytest.raises(hullnav.VisibilityError, match="outside"):
        hullnav.dop(CAM, pose, far)
    d = hullnav.dop(CAM, pose, far, only_visible=True)
    assert d.n_used == 10 and d.n_points == 11
    with pytest.raises(hullnav.InvalidInputError):
        hullnav.dop(CAM, pose, np.zeros((5, 4)))
    with pytest.raises(hullnav.InvalidInputError):
        hullnav.dop("camera", pose, pts)
    for err in (
        hullnav.TooFewPointsError,
        hullnav.DegenerateGeometryError,
        hullnav.VisibilityError,
        hullnav.InvalidInputError,
    ):
        assert issubclass(err, ValueError) and issubclass(err, hullnav.HullnavError)


def test_gimbal_lock_euler_vs_rotvec():
    pose = hullnav.Pose.from_euler([0.1, 0.2, 8], [20, 90, 10], degrees=True)
    pts = plane_points(np.random.default_rng(11), 10)
    with pytest.raises(hullnav.DegenerateGeometryError, match="gimbal"):
        hullnav.dop(CAM, pose, pts)
    d = hullnav.dop(CAM, pose, pts, attitude="rotvec")
    assert np.isfinite(d.pdop) and np.isfinite(d.adop)
    # position DOP does not depend on the attitude parameterisation
    pose2 = hullnav.Pose.from_euler(PAPER_T, PAPER_A, degrees=False)
    assert hullnav.dop(CAM, pose2, pts, attitude="rotvec").pdop == pytest.approx(
        hullnav.dop(CAM, pose2, pts).pdop, rel=1e-9
    )


def test_dop_decreases_with_more_points_and_scales_with_range():
    pose = hullnav.Pose.from_euler(PAPER_T, PAPER_A, degrees=False)
    pts = plane_points(np.random.default_rng(12), 40)
    assert hullnav.dop(CAM, pose, pts).pdop < hullnav.dop(CAM, pose, pts[:20]).pdop
    # information only grows: adding points never increases any DOP
    near = hullnav.dop(CAM, hullnav.Pose.from_euler([0, 0, 5], [0, 0, 0], degrees=True), pts).pdop
    far = hullnav.dop(CAM, hullnav.Pose.from_euler([0, 0, 10], [0, 0, 0], degrees=True), pts).pdop
    assert far > 2 * near


def test_printed_equations_fail_finite_differences():
    """The typos listed in docs/model.md are real errors, not notation: the Jacobian built exactly as
    printed disagrees with finite differences by O(1), while the corrected one agrees."""
    rng = np.random.default_rng(13)
    t, a = np.array([0.5, 1.0, 10.0]), PAPER_A
    pts = rng.uniform(-0.5, 0.5, (10, 3))
    f = CAM.fx
    Hn = ref.jacobian_numeric(f, a, t, pts, h=1e-5)
    good = ref.jacobian_paper_partials(f, a, t, pts)
    assert rel_err(good, Hn) < 1e-7
    s = ref.camera_points(ref.euler_paper(*a), t, pts)
    xc, yc, zc = s.T
    # printed dh/dt = (f/z_c) [[z_c, 0, -x_c], [z_c, -y_c, 0]]
    printed_t = (f / zc)[:, None, None] * np.stack([np.c_[zc, 0 * zc, -xc], np.c_[zc, -yc, 0 * zc]], axis=1)
    assert rel_err(printed_t, Hn[:, :, :3]) > 0.5
    # printed attitude factor f/z_c instead of f/z_c^2
    assert rel_err(good[:, :, 3:] * zc[:, None, None], Hn[:, :, 3:]) > 0.5
    # printed d y_c/d theta = s(phi)(c(theta)c(psi) x + s(psi) y) - s(theta) z
    _cf, sf, ct, st, cp, sp = np.cos(a[0]), np.sin(a[0]), np.cos(a[1]), np.sin(a[1]), np.cos(a[2]), np.sin(a[2])
    x, y, z = pts.T
    printed = sf * (ct * cp * x + sp * y) - st * z
    correct = sf * (ct * (cp * x + sp * y) - st * z)
    dR = (ref.euler_paper(a[0], a[1] + 1e-6, a[2]) - ref.euler_paper(a[0], a[1] - 1e-6, a[2])) / 2e-6
    numeric = (pts @ dR.T)[:, 1]
    np.testing.assert_allclose(correct, numeric, atol=1e-8)
    assert np.max(np.abs(printed - numeric)) > 1e-2
