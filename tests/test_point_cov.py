"""Per-point 2 x 2 image covariances (``point_cov=``, issue #23 item 4) in the DOP, every selection
method, the certificate, the pose estimate and its covariance, outlier rejection and the pipeline:
against NumPy references (whitened Jacobian rows), against per-point sigma for C = sigma^2 I, a
Monte-Carlo NEES check with anisotropic correlated noise, the undistortion mapping against finite
differences, and hostile input."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

import hullnav
from hullnav.core.model import covariance_to_undistorted

CAM = hullnav.Camera.paper()
POSE = hullnav.Pose.from_euler([0.3, -0.2, 8.0], [20, -15, 30], degrees=True)


def random_spd(rng, m, lo=0.2, hi=2.0):
    """m random SPD 2x2 covariances: principal sigmas in [lo, hi] px, random orientation."""
    s = rng.uniform(lo, hi, (m, 2))
    a = rng.uniform(0, np.pi, m)
    R = np.stack([np.c_[np.cos(a), -np.sin(a)], np.c_[np.sin(a), np.cos(a)]], axis=1)  # (m, 2, 2)
    return np.einsum("nij,nj,nkj->nik", R, s**2, R)


def general_points(rng, m):
    return rng.uniform(-0.5, 0.5, (m, 3)) * np.array([1.0, 1.0, 0.6])


def whitened_information(H, cov):
    """NumPy reference: A = sum_i H_i^T C_i^-1 H_i."""
    return np.einsum("nji,njk,nkl->il", H, np.linalg.inv(cov), H)


def phi(G, crit):
    if crit == "pdop":
        return np.trace(G[:3, :3])
    if crit == "adop":
        return np.trace(G[3:, 3:])
    if crit == "gdop":
        return np.trace(G)
    return np.linalg.slogdet(G)[1]


def value(G, crit):
    p = phi(G, crit)
    return p if crit == "logdet" else np.sqrt(p)


def exhaustive(H, cov, k, crit):
    """NumPy brute force over every k-subset: (best value, best subset)."""
    Ainv = [H[i].T @ np.linalg.inv(cov[i]) @ H[i] for i in range(len(H))]
    best, arg = np.inf, None
    for sub in itertools.combinations(range(len(H)), k):
        A = sum(Ainv[i] for i in sub)
        if np.linalg.cond(A) > 1e14:
            continue
        v = value(np.linalg.inv(A), crit)
        if v < best:
            best, arg = v, sub
    return best, list(arg)


# ---- DOP --------------------------------------------------------------------------------------


def test_dop_sigma_squared_identity_equals_sigma():
    """point_cov = sigma_i^2 I gives the DOP and covariance of sigma_px = sigma_i (per point) to 1e-12."""
    worst = 0.0
    for trial in range(40):
        rng = np.random.default_rng([23, 1, trial])
        m = int(rng.integers(6, 30))
        pts = general_points(rng, m) if trial % 2 else np.c_[rng.uniform(-0.5, 0.5, (m, 2)), np.zeros(m)]
        sig = rng.uniform(0.05, 5.0, m) if trial % 3 else np.full(m, rng.uniform(0.05, 5.0))
        cov = sig[:, None, None] ** 2 * np.eye(2)
        a = hullnav.dop(CAM, POSE, pts, sigma_px=sig, only_visible=True)
        b = hullnav.dop(CAM, POSE, pts, point_cov=cov, only_visible=True)
        assert b.weighted and a.indices.tolist() == b.indices.tolist()
        for name in ("pdop", "adop", "gdop"):
            x, y = getattr(a, name), getattr(b, name)
            worst = max(worst, abs(x - y) / abs(x))
        worst = max(worst, np.max(np.abs(a.covariance - b.covariance)) / np.max(np.abs(a.covariance)))
        if np.all(sig == sig[0]):  # one sigma: the scalar sigma_px's covariance too
            c = hullnav.dop(CAM, POSE, pts, sigma_px=float(sig[0]), only_visible=True)
            np.testing.assert_allclose(b.covariance, c.covariance, rtol=1e-12, atol=1e-12 * np.abs(c.covariance).max())
    print(f"dop: point_cov = sigma^2 I vs sigma_px = sigma, max relative difference {worst:.3g}")
    assert worst <= 1e-12


def test_dop_matches_numpy_whitened_reference():
    for trial in range(30):
        rng = np.random.default_rng([23, 2, trial])
        m = int(rng.integers(6, 25))
        pts = general_points(rng, m)
        cov = random_spd(rng, m, 0.05, 4.0)
        att = "rotvec" if trial % 2 else "euler"
        d = hullnav.dop(CAM, POSE, pts, point_cov=cov, attitude=att)
        H = hullnav.jacobian(CAM, POSE, pts, attitude=att)
        G = np.linalg.inv(whitened_information(H, cov))
        np.testing.assert_allclose(d.covariance, G, rtol=1e-9, atol=1e-12 * np.abs(G).max())
        np.testing.assert_allclose(d.G, G, rtol=1e-9, atol=1e-12 * np.abs(G).max())
        assert d.pdop == pytest.approx(np.sqrt(np.trace(G[:3, :3])), rel=1e-10)
        assert d.adop == pytest.approx(np.sqrt(np.trace(G[3:, 3:])), rel=1e-10)
        # one subset, and a batch of subsets
        sub = np.sort(rng.choice(m, 6, replace=False))
        ds = hullnav.dop(CAM, POSE, pts, sub, point_cov=cov, attitude=att)
        Gs = np.linalg.inv(whitened_information(H[sub], cov[sub]))
        np.testing.assert_allclose(ds.covariance, Gs, rtol=1e-8, atol=1e-12 * np.abs(Gs).max())
        subs = np.stack([np.sort(rng.choice(m, 6, replace=False)) for _ in range(5)])
        db = hullnav.dop(CAM, POSE, pts, subs, point_cov=cov, attitude=att)
        for r, s in enumerate(subs):
            Gr = np.linalg.inv(whitened_information(H[s], cov[s]))
            assert db.pdop[r] == pytest.approx(np.sqrt(np.trace(Gr[:3, :3])), rel=1e-8)
            np.testing.assert_allclose(db.covariance[r], Gr, rtol=1e-8, atol=1e-12 * np.abs(Gr).max())


def test_dop_one_covariance_broadcast():
    rng = np.random.default_rng([23, 3])
    pts = general_points(rng, 12)
    C = np.array([[2.0, 0.7], [0.7, 0.5]])
    a = hullnav.dop(CAM, POSE, pts, point_cov=C)
    b = hullnav.dop(CAM, POSE, pts, point_cov=np.broadcast_to(C, (12, 2, 2)))
    assert a.pdop == b.pdop and np.array_equal(a.covariance, b.covariance)


# ---- selection --------------------------------------------------------------------------------

METHODS = ["hull", "chan", "max-area", "greedy", "exchange", "relaxation", "optimal", "brute-force", "random", "all"]


@pytest.mark.parametrize("method", METHODS)
def test_every_method_sigma_squared_identity_equals_sigma(method):
    n_ok = 0
    for trial in range(6):
        rng = np.random.default_rng([23, 4, trial])
        m = int(rng.integers(8, 14))
        pts = general_points(rng, m)
        sig = rng.uniform(0.3, 3.0, m)
        k = None if method in ("hull", "chan", "all") else 7
        kw = dict(seed=5, certify=True) if method != "brute-force" else dict(certify=True)
        try:
            a = hullnav.select(CAM, POSE, pts, method, k, "gdop", sigma_px=sig, **kw)
        except hullnav.HullnavError as exc:  # e.g. a hull of 5 vertices: the same refusal with point_cov
            with pytest.raises(type(exc)):
                hullnav.select(CAM, POSE, pts, method, k, "gdop", point_cov=sig[:, None, None] ** 2 * np.eye(2), **kw)
            continue
        b = hullnav.select(CAM, POSE, pts, method, k, "gdop", point_cov=sig[:, None, None] ** 2 * np.eye(2), **kw)
        assert a.indices.tolist() == b.indices.tolist(), (method, trial)
        assert b.value == pytest.approx(a.value, rel=1e-12)
        assert b.lower_bound == pytest.approx(a.lower_bound, rel=1e-9)
        n_ok += 1
    assert n_ok >= 3


@pytest.mark.parametrize("crit", ["pdop", "adop", "gdop", "logdet"])
def test_brute_force_and_optimal_match_numpy_exhaustive(crit):
    for trial in range(4):
        rng = np.random.default_rng([23, 5, trial, len(crit)])
        m, k = 10, 6 + trial % 2
        pts = general_points(rng, m)
        cov = random_spd(rng, m, 0.1, 3.0)
        H = hullnav.jacobian(CAM, POSE, pts)
        best, arg = exhaustive(H, cov, k, crit)
        bf = hullnav.select(CAM, POSE, pts, "brute-force", k, crit, point_cov=cov)
        opt = hullnav.select(CAM, POSE, pts, "optimal", k, crit, point_cov=cov, gap_tol=0.0)
        for s in (bf, opt):
            assert s.indices.tolist() == arg, (s.method, crit, trial)
            assert s.value == pytest.approx(best, rel=1e-9, abs=1e-12)
            assert s.proven_optimal
        # every other DOP-aware method and the certificate: a value of its own subset, never below the optimum
        for method in ("greedy", "exchange", "relaxation"):
            s = hullnav.select(CAM, POSE, pts, method, k, crit, point_cov=cov, certify=True)
            G = np.linalg.inv(whitened_information(H[s.indices], cov[s.indices]))
            assert s.value == pytest.approx(value(G, crit), rel=1e-9, abs=1e-12)
            assert s.value >= best - 1e-9 * abs(best) - 1e-12
            assert s.lower_bound <= best + 1e-9 * abs(best) + 1e-12


def test_greedy_backward_matches_numpy_reference():
    """Greedy backward elimination with whitened rows: drop the point whose removal raises phi least."""
    for trial in range(5):
        rng = np.random.default_rng([23, 6, trial])
        m, k = 14, 7
        pts = general_points(rng, m)
        cov = random_spd(rng, m, 0.1, 3.0)
        H = hullnav.jacobian(CAM, POSE, pts)
        Ai = [H[i].T @ np.linalg.inv(cov[i]) @ H[i] for i in range(m)]
        keep = list(range(m))
        while len(keep) > k:
            costs = [phi(np.linalg.inv(sum(Ai[j] for j in keep if j != i)), "pdop") for i in keep]
            keep.remove(keep[int(np.argmin(costs))])
        s = hullnav.select(CAM, POSE, pts, "greedy", k, "pdop", point_cov=cov)
        assert s.indices.tolist() == keep


def ring_target():
    """Eight planar points: an outer square (0..3) and an inner square of half its size (4..7)."""
    outer = np.array([[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]])
    return np.c_[np.r_[outer, 0.5 * outer @ np.array([[0.8, -0.6], [0.6, 0.8]])], np.zeros(8)]


def test_anisotropic_covariances_change_the_selection_as_expected():
    """Isotropic noise: the outer square wins (the largest spread).  Make each outer corner's
    noise long along the direction from the centre (radial, 8 px) and short across it: they no
    longer measure the target's scale -- the range -- so the PDOP-optimal 4 of 8 drop them for the
    inner square, and that choice is better under the true model than the isotropic one."""
    pose = hullnav.Pose.from_euler([0.0, 0.0, 6.0], [0, 0, 0], degrees=True)
    pts = ring_target()
    iso = hullnav.select(CAM, pose, pts, "optimal", 4, "pdop", gap_tol=0.0)
    assert sorted(iso.indices.tolist()) == [0, 1, 2, 3]
    cov = np.tile(np.eye(2), (8, 1, 1))
    for i in range(4):
        u = pts[i, :2] / np.linalg.norm(pts[i, :2])  # radial in the image too (frontal pose, y down = y)
        cov[i] = 64.0 * np.outer(u, u) + 0.25 * np.outer([-u[1], u[0]], [-u[1], u[0]])
    ani = hullnav.select(CAM, pose, pts, "optimal", 4, "pdop", gap_tol=0.0, point_cov=cov)
    bf = hullnav.select(CAM, pose, pts, "brute-force", 4, "pdop", point_cov=cov)
    H = hullnav.jacobian(CAM, pose, pts)
    best, arg = exhaustive(H, cov, 4, "pdop")
    assert ani.indices.tolist() == bf.indices.tolist() == arg
    assert sorted(ani.indices.tolist()) != [0, 1, 2, 3]
    assert min(ani.indices) >= 4, ani.indices  # the inner square
    true_iso = hullnav.dop(CAM, pose, pts, iso.indices, point_cov=cov).pdop
    assert ani.pdop < 0.9 * true_iso  # the isotropic choice is worse than it claims under the true model


def test_engine_refuses_sigma_and_point_cov_together_and_bad_rows():
    """The core's own checks (the binding passes what it is given; Python checks first)."""
    rng = np.random.default_rng([23, 7])
    pts = general_points(rng, 10)
    s = hullnav.select_settings("exchange", 6)
    cov = random_spd(rng, 10)
    with pytest.raises(hullnav.InvalidInputError, match="sigma_px or point_cov"):
        hullnav._core.select(CAM, POSE, pts, s, np.ones(10), point_cov=cov)
    bad = cov.copy()
    bad[3] = [[1.0, 2.0], [2.0, 1.0]]  # indefinite
    with pytest.raises(hullnav.InvalidInputError, match=r"point_cov.*row 3"):
        hullnav._core.select(CAM, POSE, pts, s, None, point_cov=bad)


# ---- estimation -------------------------------------------------------------------------------


def test_estimate_covariance_is_whitened_inverse_information_at_the_solution():
    for trial in range(10):
        rng = np.random.default_rng([23, 8, trial])
        m = int(rng.integers(8, 20))
        pts = general_points(rng, m)
        cov = random_spd(rng, m, 0.2, 2.0)
        L = np.linalg.cholesky(cov)
        xy = hullnav.project(CAM, POSE, pts).xy + np.einsum("nij,nj->ni", L, rng.standard_normal((m, 2)))
        att = "rotvec" if trial % 2 else "euler"
        e = hullnav.estimate_pose(CAM, pts, xy, point_cov=cov, attitude=att, warn=False)
        H = hullnav.jacobian(CAM, e.pose, pts, attitude=e.covariance_attitude)
        G = np.linalg.inv(whitened_information(H, cov))
        np.testing.assert_allclose(e.covariance, G, rtol=1e-7, atol=1e-10 * np.abs(G).max())
        assert np.array_equal(e.covariance_pixels, e.covariance)
        assert np.array_equal(e.covariance_calibration, np.zeros((6, 6)))
        # the fit minimises sum r^T C^-1 r: its gradient vanishes at the solution
        r = xy - hullnav.project(CAM, e.pose, pts).xy
        g = np.einsum("nji,njk,nk->i", H, np.linalg.inv(cov), r)
        assert np.abs(g).max() < 1e-6 * np.abs(np.einsum("nji,nj->i", np.abs(H), np.abs(r))).max() + 1e-9
        assert e.cost == pytest.approx(float(np.einsum("ni,nij,nj->", r, np.linalg.inv(cov), r)), rel=1e-6)


def test_estimate_sigma_squared_identity_equals_sigma():
    rng = np.random.default_rng([23, 9])
    pts = general_points(rng, 15)
    sig = rng.uniform(0.3, 2.0, 15)
    xy = hullnav.project(CAM, POSE, pts).xy + rng.normal(0, 1, (15, 2)) * sig[:, None]
    a = hullnav.estimate_pose(CAM, pts, xy, sigma_px=sig)
    b = hullnav.estimate_pose(CAM, pts, xy, point_cov=sig[:, None, None] ** 2 * np.eye(2))
    np.testing.assert_allclose(b.pose.position, a.pose.position, rtol=1e-8, atol=1e-8)  # LM's tolerance
    np.testing.assert_allclose(b.covariance, a.covariance, rtol=1e-7, atol=1e-9 * np.abs(a.covariance).max())
    assert b.rms_ratio == pytest.approx(a.rms_ratio, rel=1e-8)


def rotvec_error(R_est, R_true):
    """The camera-frame rotation vector da with R_est = exp([da]x) R_true (the rotvec chart)."""
    D = R_est @ R_true.T
    w = 0.5 * np.array([D[2, 1] - D[1, 2], D[0, 2] - D[2, 0], D[1, 0] - D[0, 1]])
    s = np.linalg.norm(w)
    ang = np.arctan2(s, (np.trace(D) - 1) / 2)
    return w if s < 1e-15 else w / s * ang


def nees_trials(cam, pose, pts, cov, n, seed, pixels="centered"):
    L = np.linalg.cholesky(cov)
    proj = hullnav.project(cam, pose, pts, pixels=pixels).xy
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        xy = proj + np.einsum("nij,nj->ni", L, rng.standard_normal(proj.shape))
        e = hullnav.estimate_pose(
            cam, pts, xy, initial=pose, attitude="rotvec", pixels=pixels, warn=False, point_cov=cov
        )
        err = np.r_[e.pose.position - pose.position, rotvec_error(e.pose.rotation, pose.rotation)]
        out.append(float(err @ np.linalg.solve(e.covariance, err)))
    return np.array(out)


def chi2_mean_band(dof, n):
    """Two-sided 95 % band of the mean of n chi^2_dof values (the sum is chi^2_{n dof}; Wilson-Hilferty's
    quantiles, relative error below 1e-4 at n dof = 1800)."""
    N, z = n * dof, 1.959963984540054
    q = [N * (1 - 2 / (9 * N) + s * z * np.sqrt(2 / (9 * N))) ** 3 for s in (-1, 1)]
    return q[0] / n, q[1] / n


def test_monte_carlo_nees_with_anisotropic_correlated_noise():
    rng = np.random.default_rng([23, 10])
    pts = general_points(rng, 14)
    cov = random_spd(rng, 14, 0.2, 3.0)  # up to 15:1 axis ratios, random orientations
    pose = hullnav.Pose.from_euler([0.2, -0.1, 6.0], [25, -10, 40], degrees=True)
    nees = nees_trials(CAM, pose, pts, cov, 300, [23, 11])
    lo, hi = chi2_mean_band(6, 300)
    print(f"MC NEES (300 trials, point_cov): mean {nees.mean():.3f}, 95% band [{lo:.3f}, {hi:.3f}]")
    assert lo <= nees.mean() <= hi, (nees.mean(), lo, hi)


def test_monte_carlo_nees_distorted_camera_opencv_pixels():
    """pixels="opencv" with a distorted camera: the covariance of the raw detections is used as it
    is (the fit's residuals are in the distorted image, a translation away from OpenCV pixels), and
    the NEES is consistent."""
    K = np.array([[800.0, 0.0, 640.0], [0.0, 790.0, 360.0], [0.0, 0.0, 1.0]])
    cam = hullnav.Camera.from_opencv(K, [-0.3, 0.12, 0.001, -0.002, -0.02], (1280, 720))
    rng = np.random.default_rng([23, 12])
    pts = general_points(rng, 14) * np.array([3.2, 2.0, 2.0])  # out to the distorted periphery
    pose = hullnav.Pose.from_euler([0.1, 0.0, 2.4], [15, -10, 20], degrees=True)
    assert hullnav.project(cam, pose, pts).visible.all()
    cov = random_spd(rng, 14, 0.2, 2.0)
    nees = nees_trials(cam, pose, pts, cov, 300, [23, 13], pixels="opencv")
    lo, hi = chi2_mean_band(6, 300)
    print(f"MC NEES (300 trials, distorted camera, pixels='opencv'): mean {nees.mean():.3f}, band [{lo:.3f}, {hi:.3f}]")
    assert lo <= nees.mean() <= hi


def test_calibration_covariance_can_be_set_and_adds_up():
    rng = np.random.default_rng([23, 14])
    pts = general_points(rng, 10)
    xy = hullnav.project(CAM, POSE, pts).xy + rng.normal(0, 0.5, (10, 2))
    e = hullnav.estimate_pose(CAM, pts, xy, sigma_px=0.5)
    pix = e.covariance.copy()
    A = rng.normal(size=(6, 6)) * 1e-4
    C = A @ A.T
    e.covariance_calibration = C
    np.testing.assert_allclose(e.covariance_calibration, C, rtol=1e-15)
    np.testing.assert_allclose(e.covariance, pix + C, rtol=1e-14)
    assert np.array_equal(e.covariance_pixels, pix)
    import copy

    f = copy.copy(e)
    f.covariance_calibration = np.zeros((6, 6))
    assert np.array_equal(f.covariance, pix) and np.allclose(e.covariance, pix + C)
    for bad, what in (
        (np.full((6, 6), np.nan), "finite"),
        (np.triu(np.ones((6, 6))), "symmetric"),
        (-np.eye(6), "semi-definite"),
    ):
        with pytest.raises(hullnav.InvalidInputError, match=what):
            e.covariance_calibration = bad
    with pytest.raises((TypeError, ValueError)):
        e.covariance_calibration = np.eye(5)


# ---- opencv pixels: the undistortion mapping, and outlier rejection ------------------------------


def test_undistortion_jacobian_matches_finite_differences():
    K = np.array([[900.0, 1.5, 640.0], [0.0, 880.0, 360.0], [0.0, 0.0, 1.0]])
    cam = hullnav.Camera.from_opencv(K, [-0.28, 0.09, 0.0012, -0.0008, -0.015], (1280, 720))
    rng = np.random.default_rng([23, 15])
    xy = rng.uniform([-600, -330], [600, 330], (50, 2))
    J = cam.undistortion_jacobian(xy)
    h = 1e-3
    fd = np.empty_like(J)
    for c in range(2):
        e = np.zeros(2)
        e[c] = h
        fd[:, :, c] = (cam.undistort_points(xy + e) - cam.undistort_points(xy - e)) / (2 * h)
    np.testing.assert_allclose(J, fd, rtol=1e-6, atol=1e-12)
    cov = random_spd(rng, 50)
    Cu = covariance_to_undistorted(cam, xy, cov)
    Jp = fd * np.array([cam.fx, cam.fy])[None, :, None]
    np.testing.assert_allclose(Cu, Jp @ cov @ np.transpose(Jp, (0, 2, 1)), rtol=1e-5)
    assert covariance_to_undistorted(CAM, xy, cov) is cov  # pinhole: the identity


def _robust_scene(cam, pixels):
    rng = np.random.default_rng([23, 16])
    m = 30
    pts = np.c_[rng.uniform(-0.5, 0.5, (m, 2)), np.zeros(m)]
    pose = hullnav.Pose.from_euler([0.05, -0.05, 1.6], [10, -8, 5], degrees=True)
    xy = hullnav.project(cam, pose, pts, pixels=pixels).xy.copy()
    cov = np.tile(np.eye(2) * 0.01, (m, 1, 1))  # 0.1 px
    # point 0: 5 px off along the long axis of a 3 px x 0.1 px ellipse (an inlier: 5^2/9 < 9)
    # point 1: 1 px off along the short axis of the same ellipse (an outlier: 1/0.01 > 9)
    u = np.array([0.6, 0.8])
    v = np.array([-0.8, 0.6])
    for i, off in ((0, 5.0 * u), (1, 1.0 * v)):
        cov[i] = 9.0 * np.outer(u, u) + 0.01 * np.outer(v, v)
        xy[i] += off
    xy[2] += [40.0, -30.0]  # a gross outlier for both tests
    return pts, xy, cov


@pytest.mark.parametrize("distorted", [False, True])
def test_reject_outliers_mahalanobis_test(distorted):
    if distorted:
        K = np.array([[700.0, 0.0, 640.0], [0.0, 700.0, 360.0], [0.0, 0.0, 1.0]])
        cam = hullnav.Camera.from_opencv(K, [-0.25, 0.07, 0.0, 0.0, 0.0], (1280, 720))
        pixels = "opencv"
    else:
        cam, pixels = hullnav.Camera(700.0, width=1280, height=720), "centered"
    pts, xy, cov = _robust_scene(cam, pixels)
    plain = hullnav.reject_outliers(cam, pts, xy, threshold_px=3.0, pixels=pixels)
    maha = hullnav.reject_outliers(cam, pts, xy, threshold_px=3.0, pixels=pixels, point_cov=cov)
    assert plain.mask[1] and not plain.mask[0] and not plain.mask[2]
    assert maha.mask[0] and not maha.mask[1] and not maha.mask[2]
    assert maha.n_inliers == len(pts) - 2
    # the consensus pose of the Mahalanobis test is the covariance-weighted fit of its inliers
    e = hullnav.estimate_pose(cam, pts[maha.mask], xy[maha.mask], point_cov=cov[maha.mask], pixels=pixels, warn=False)
    np.testing.assert_allclose(maha.pose.position, e.pose.position, atol=1e-9)


def test_pipeline_with_point_cov():
    cam = hullnav.Camera(700.0, width=1280, height=720)
    pts, xy, cov = _robust_scene(cam, "centered")
    r = hullnav.pose_from_image(cam, pts, xy, "exchange", 8, point_cov=cov, seed=1)
    assert r.consensus.mask[0] and not r.consensus.mask[1]
    idx = r.selection.indices
    assert all(r.consensus.mask[idx])
    e = hullnav.estimate_pose(cam, pts[idx], xy[idx], initial=r.consensus.pose, point_cov=cov[idx], warn=False)
    np.testing.assert_allclose(r.estimate.covariance, e.covariance, rtol=1e-9)
    s = hullnav.select_from_image(cam, pts, xy, "optimal", 6, pose=r.consensus.pose, inliers=r.consensus, point_cov=cov)
    d = hullnav.dop(cam, r.consensus.pose, pts, s.indices, point_cov=cov)
    assert s.pdop == pytest.approx(d.pdop, rel=1e-10)


# ---- hostile input ----------------------------------------------------------------------------

_RNG = np.random.default_rng([23, 17])
_PTS = general_points(_RNG, 10)
_XY = hullnav.project(CAM, POSE, _PTS).xy
_GOOD = random_spd(_RNG, 10)


def _with(i, C):
    c = _GOOD.astype(object if isinstance(C, str) else np.result_type(_GOOD, np.asarray(C))).copy()
    c[i] = C
    return c


HOSTILE = {
    "nan": _with(4, [[np.nan, 0], [0, 1]]),
    "inf": _with(4, [[np.inf, 0], [0, 1]]),
    "non-symmetric": _with(4, [[1.0, 0.5], [0.2, 1.0]]),
    "indefinite": _with(4, [[1.0, 2.0], [2.0, 1.0]]),
    "negative": _with(4, [[-1.0, 0.0], [0.0, 1.0]]),
    "singular": _with(4, [[1.0, 1.0], [1.0, 1.0]]),
    "too small": _with(4, [[1e-13, 0.0], [0.0, 1.0]]),
    "too large": _with(4, [[1e13, 0.0], [0.0, 1.0]]),
    "wrong shape": np.ones((10, 2)),
    "wrong count": _GOOD[:9],
    "3x3": np.tile(np.eye(3), (10, 1, 1)),
    "complex": _GOOD.astype(complex),
    "bool": np.tile(np.eye(2, dtype=bool), (10, 1, 1)),
    "object": np.array([None] * 40, dtype=object).reshape(10, 2, 2),
    "string": "identity",
}

CALLS = {
    "dop": lambda c, **kw: hullnav.dop(CAM, POSE, _PTS, point_cov=c, **kw),
    "dop-batch": lambda c, **kw: hullnav.dop(CAM, POSE, _PTS, [[0, 1, 2, 3, 4, 5]], point_cov=c, **kw),
    "select": lambda c, **kw: hullnav.select(CAM, POSE, _PTS, "exchange", 6, point_cov=c, **kw),
    "select-optimal-certify": lambda c, **kw: hullnav.select(
        CAM, POSE, _PTS, "optimal", 6, point_cov=c, certify=True, **kw
    ),
    "select_from_image": lambda c, **kw: hullnav.select_from_image(CAM, _PTS, _XY, "exchange", 6, point_cov=c, **kw),
    "estimate_pose": lambda c, **kw: hullnav.estimate_pose(CAM, _PTS, _XY, point_cov=c, **kw),
    "reject_outliers": lambda c, **kw: hullnav.reject_outliers(CAM, _PTS, _XY, point_cov=c, **kw),
    "pose_from_image": lambda c, **kw: hullnav.pose_from_image(CAM, _PTS, _XY, point_cov=c, **kw),
}


@pytest.mark.parametrize("call", list(CALLS))
@pytest.mark.parametrize("case", list(HOSTILE))
def test_hostile_point_cov_is_invalid_input_naming_it(call, case):
    with pytest.raises(hullnav.InvalidInputError, match="point_cov"):
        CALLS[call](HOSTILE[case])


@pytest.mark.parametrize("call", [c for c in CALLS if c != "reject_outliers"])
@pytest.mark.parametrize("sigma", [2.0, np.ones(10)], ids=["scalar", "array"])
def test_sigma_and_point_cov_together_is_invalid_input(call, sigma):
    with pytest.raises(hullnav.InvalidInputError, match="point_cov"):
        CALLS[call](_GOOD, sigma_px=sigma)


@pytest.mark.parametrize("call", list(CALLS))
def test_good_point_cov_is_accepted(call):
    CALLS[call](_GOOD)
    CALLS[call](_GOOD[0])  # one (2, 2) for every point
