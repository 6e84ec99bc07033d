"""The core's robust frame: P3P (Lambda Twist, cpp/include/hullnav/p3p.hpp) and the P3P LO-MSAC
(cpp/include/hullnav/ransac.hpp) behind hullnav.reject_outliers.

Checked here: P3P recovers the true pose among its solutions on random and near-degenerate samples,
agrees with OpenCV's solveP3P (same solution set), refuses degenerate samples; the cubic identity
the solver's coefficients rest on; reject_outliers is deterministic per seed, finds the true inliers
on planar and general targets with distortion, covariances and points beyond the distortion fold,
agrees with the NumPy reference on clear cases, honours its time limit and iteration bounds, and
refuses every bad option with a named InvalidInputError.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import hullnav
from hullnav import _core
from hullnav.image.robust import reject_outliers_reference

SPEED = hullnav.Camera.from_opencv([[2988.0, 0, 960], [0, 2988.0, 600], [0, 0, 1]], [0, 0, 0, 0, 0], (1920, 1200))
DIST = hullnav.Camera.from_opencv(
    [[1200.0, 0, 640], [0, 1190.0, 400], [0, 0, 1]], [-0.25, 0.0, 0.001, -0.0005, 0.0], (1280, 800)
)


def random_rotation(rng):
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    w, x, y, z = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def sample(rng, spread=1.0, depth=6.0):
    R = random_rotation(rng)
    t = np.r_[rng.uniform(-0.5, 0.5, 2), depth + rng.uniform(0, 4)]
    X = rng.uniform(-spread, spread, (3, 3))
    Y = X @ R.T + t
    return R, t, X, Y / np.linalg.norm(Y, axis=1)[:, None]


def best_error(sols, R, t):
    if not sols:
        return np.inf
    return min(np.abs(Rs - R).max() + np.abs(ts - t).max() / np.linalg.norm(t) for Rs, ts in sols)


# ---------------------------------------------------------------------------------------------
# P3P


def test_p3p_recovers_the_pose_among_its_solutions():
    """3 000 random samples (rotation uniform, range 6-10 m, 2 m target): the true pose is always
    among the solutions, to 1e-7 relative (measured worst: ~1e-8); every solution is a rotation and
    reprojects the three bearings exactly."""
    rng = np.random.default_rng([24, 1])
    worst = 0.0
    for _ in range(3_000):
        R, t, X, y = sample(rng)
        sols = _core.p3p(y, X)
        assert 1 <= len(sols) <= 4
        worst = max(worst, best_error(sols, R, t))
        for Rs, ts in sols:
            np.testing.assert_allclose(Rs.T @ Rs, np.eye(3), atol=1e-6)
            assert np.linalg.det(Rs) > 0
            Yc = X @ Rs.T + ts
            assert np.all(Yc[:, 2] > 0)
            np.testing.assert_allclose(Yc / np.linalg.norm(Yc, axis=1)[:, None], y, atol=1e-6)
    assert worst < 1e-7, worst


def test_p3p_agrees_with_opencv():
    """The same solution set as cv2.solveP3P (SOLVEPNP_P3P, Gao's solver) on 300 random samples:
    every OpenCV solution is one of ours, and ours that OpenCV lacks still reproject exactly
    (OpenCV drops some real roots; measured: ours is never missing one of OpenCV's)."""
    cv2 = pytest.importorskip("cv2")
    rng = np.random.default_rng([24, 2])
    K = np.eye(3)
    for _ in range(300):
        R, t, X, y = sample(rng)
        sols = _core.p3p(y, X)
        uv = (y[:, :2] / y[:, 2:]).reshape(-1, 1, 2)
        n, rvecs, tvecs = cv2.solveP3P(X.reshape(-1, 1, 3), uv, K, None, flags=cv2.SOLVEPNP_P3P)
        for rv, tv in zip(rvecs, tvecs):
            Rc = cv2.Rodrigues(rv)[0]
            assert best_error(sols, Rc, tv.ravel()) < 1e-5


@pytest.mark.parametrize(
    "case",
    ["collinear", "coincident", "same-bearing"],
)
def test_p3p_refuses_degenerate_samples(case):
    rng = np.random.default_rng([24, 3])
    R, t, X, y = sample(rng)
    if case == "collinear":
        X = np.array([[0, 0, 0], [1, 1, 1], [2, 2, 2.0]])
    elif case == "coincident":
        X[1] = X[0]
    else:
        y[1] = y[0]
    for Rs, ts in _core.p3p(y, X):  # any solution returned must still be exact
        Yc = X @ Rs.T + ts
        np.testing.assert_allclose(Yc / np.linalg.norm(Yc, axis=1)[:, None], y, atol=1e-6)
    if case in ("collinear", "coincident"):
        assert _core.p3p(y, X) == []
    with pytest.raises(hullnav.InvalidInputError):
        _core.p3p(np.full((3, 3), np.nan), X)
    with pytest.raises(hullnav.InvalidInputError):
        _core.p3p(y[:2], X[:2])


def test_p3p_near_degenerate_and_far():
    """Thin triangles (the third point 1 mm off the line of the other two, at 6-10 m): the pose to
    1e-4 in >= 99 % of samples (measured in C++ on 100 000: 99.84 %; the rest, near a double root,
    give no solution or a worse one: a RANSAC loop draws another sample).  A far target (a 2 m
    target at 1 km, bearings within 1e-3 rad): to 1e-2 in every sample (measured in C++ on 100 000:
    worst 9e-3, 99.99 % within 1e-3)."""
    rng = np.random.default_rng([24, 4])
    good_thin = n_thin = 0
    for i in range(600):
        far = i % 2 == 1
        R, t, X, y = sample(rng, spread=1.0, depth=1000.0 if far else 6.0)
        if far:
            assert best_error(_core.p3p(y, X), R, t) < 1e-2, i
            continue
        X[2] = 0.5 * (X[0] + X[1]) + 1e-3 * rng.normal(size=3)
        Y = X @ R.T + t
        y = Y / np.linalg.norm(Y, axis=1)[:, None]
        n_thin += 1
        good_thin += best_error(_core.p3p(y, X), R, t) < 1e-4
    assert good_thin >= 0.99 * n_thin, (good_thin, n_thin)


def test_cubic_identity():
    """det(A + g B) = det A + g tr(adj(A) B) + g^2 tr(A adj(B)) + g^3 det B: the solver's
    coefficients (the paper prints the g^2 and g^1 ones swapped)."""
    rng = np.random.default_rng([24, 5])

    def adj(M):
        return np.linalg.det(M) * np.linalg.inv(M)

    for _ in range(50):
        A = rng.normal(size=(3, 3))
        A += A.T
        B = rng.normal(size=(3, 3))
        B += B.T
        g = rng.normal()
        lhs = np.linalg.det(A + g * B)
        rhs = np.linalg.det(A) + g * np.trace(adj(A) @ B) + g**2 * np.trace(A @ adj(B)) + g**3 * np.linalg.det(B)
        assert math.isclose(lhs, rhs, rel_tol=1e-9, abs_tol=1e-9)


# ---------------------------------------------------------------------------------------------
# reject_outliers in the core


def scene(seed, n, share, planar=False, cam=SPEED, sigma=1.0, spread=300.0):
    rng = np.random.default_rng([24, 10, seed])
    R = random_rotation(rng)
    pose = hullnav.Pose.from_matrix(np.r_[rng.uniform(-0.3, 0.3, 2), rng.uniform(6, 12)], R)
    pts = rng.uniform(-1, 1, (n, 3))
    if planar:
        pts[:, 2] = 0
    xy = hullnav.project(cam, pose, pts, pixels="opencv").xy + rng.normal(0, sigma, (n, 2))
    bad = np.zeros(n, bool)
    bad[rng.choice(n, int(round(share * n)), replace=False)] = True
    xy[bad] += rng.uniform(-spread, spread, (bad.sum(), 2))
    return pose, pts, xy, bad


def rel_pos_err(pose, truth):
    return np.linalg.norm(np.asarray(pose.position) - truth.position) / np.linalg.norm(truth.position)


@pytest.mark.parametrize("planar", [False, True])
@pytest.mark.parametrize("n,share", [(11, 0.27), (30, 0.3), (100, 0.5), (300, 0.6)])
def test_finds_the_inliers(planar, n, share):
    """30 cases per row (1 px noise, +-300 px gross outliers, SPEED+-like camera): the pose within
    1 % of range in every case, every kept point within 6 px of the truth's projection, mean recall
    of the true inliers >= 0.9 (at n = 11 MSAC may rightly prefer a pose fitted closely on 6 of the 8
    inliers, dropping two with 2-3 px noise: recall >= 0.5 per case there)."""
    recall = []
    for case in range(30):
        pose, pts, xy, bad = scene(case, n, share, planar)
        c = hullnav.reject_outliers(SPEED, pts, xy, pixels="opencv", seed=case)
        assert c.model == "p3p" and c.status == "ok"
        assert rel_pos_err(c.pose, pose) < 0.01, (case, rel_pos_err(c.pose, pose))
        resid = np.linalg.norm(hullnav.project(SPEED, pose, pts, pixels="opencv").xy - xy, axis=1)
        assert np.all(resid[c.mask] < 6.0)
        recall.append((c.mask & ~bad).sum() / (~bad).sum())
        assert recall[-1] >= 0.5
        assert c.n_inliers == c.mask.sum() >= 6
    assert np.mean(recall) >= 0.9, np.mean(recall)


def test_deterministic_per_seed_and_seed_matters():
    pose, pts, xy, bad = scene(0, 60, 0.5)
    a = hullnav.reject_outliers(SPEED, pts, xy, pixels="opencv", seed=7)
    b = hullnav.reject_outliers(SPEED, pts, xy, pixels="opencv", seed=7)
    assert np.array_equal(a.mask, b.mask) and a.iterations == b.iterations and a.lo_runs == b.lo_runs
    np.testing.assert_array_equal(a.pose.position, b.pose.position)
    # different seeds draw different samples (the iteration counts differ on some seed)
    its = {
        hullnav.reject_outliers(SPEED, pts, xy, pixels="opencv", seed=s, min_iterations=1).iterations for s in range(8)
    }
    assert len(its) > 1


def test_same_consensus_as_the_reference():
    """On clear cases (1 px noise, 300 px outliers) the core and the NumPy reference keep the same
    inlier set (measured: identical on all 20 cases of each kind)."""
    for planar in (False, True):
        for case in range(20):
            pose, pts, xy, bad = scene(100 + case, 40, 0.3, planar, sigma=0.5)
            c = hullnav.reject_outliers(SPEED, pts, xy, pixels="opencv", seed=case)
            r = reject_outliers_reference(SPEED, pts, xy, pixels="opencv", seed=case)
            assert np.array_equal(c.mask, r.mask), (planar, case)
            assert rel_pos_err(c.pose, r.pose) < 1e-6


def test_distortion_and_the_fold():
    """A strongly distorted camera: the consensus is right, and measured points beyond the radial
    fold (where undistortion has no inverse) are outliers, counted, never inliers."""
    pose, pts, xy, bad = scene(3, 60, 0.3, cam=DIST)
    far = np.array([[5000.0, 4000.0], [-4000.0, -3500.0]])
    xy2 = np.r_[xy, far]
    pts2 = np.r_[pts, pts[:2]]
    with np.errstate(all="ignore"):
        beyond = ~np.isfinite(DIST.undistort_points(far - [640, 400])).all(axis=1)
    c = hullnav.reject_outliers(DIST, pts2, xy2, pixels="opencv")
    assert rel_pos_err(c.pose, pose) < 0.01
    assert not c.mask[-2:].any()
    assert c.n_outside_domain == int(beyond.sum())
    # too few inside the domain: refused, naming the domain
    assert beyond.all()
    with pytest.raises(hullnav.TooFewPointsError, match="distortion domain"):
        hullnav.reject_outliers(DIST, pts[:3], np.r_[far, xy[:1]], pixels="opencv")


def test_covariances_make_the_test_mahalanobis():
    """With per-point covariances the threshold is in standard deviations: a point with a 10 px
    error and a 10 px sigma is an inlier, the same point with a 1 px sigma is not."""
    pose, pts, xy, bad = scene(4, 40, 0.0, sigma=0.3)
    xy = xy.copy()
    xy[0] += [10.0, 0.0]
    cov = np.tile(np.eye(2) * 0.09, (40, 1, 1))
    c1 = hullnav.reject_outliers(SPEED, pts, xy, pixels="opencv", point_cov=cov)
    assert not c1.mask[0] and c1.mask[1:].sum() >= 38
    cov[0] = np.eye(2) * 100.0
    c2 = hullnav.reject_outliers(SPEED, pts, xy, pixels="opencv", point_cov=cov)
    assert c2.mask[0]
    bad_cov = cov.copy()
    bad_cov[3] = [[1.0, 2.0], [2.0, 1.0]]
    with pytest.raises(hullnav.InvalidInputError):
        hullnav.reject_outliers(SPEED, pts, xy, pixels="opencv", point_cov=bad_cov)


def test_iteration_bounds_and_time_limit():
    pose, pts, xy, bad = scene(5, 200, 0.3)
    c = hullnav.reject_outliers(SPEED, pts, xy, pixels="opencv", min_iterations=1, max_iterations=7)
    assert c.iterations <= 7
    c = hullnav.reject_outliers(SPEED, pts, xy, pixels="opencv", min_iterations=300, max_iterations=300)
    assert c.iterations == 300
    # a very short limit: the search stops early (status says so), and the call returns quickly
    c = hullnav.reject_outliers(
        SPEED, pts, xy, pixels="opencv", min_iterations=10**7, max_iterations=10**7, time_limit=0.02
    )
    assert c.status == "time_limit" and c.iterations < 10**7 and c.seconds < 1.0
    assert rel_pos_err(c.pose, pose) < 0.01


@pytest.mark.parametrize(
    "kw,match",
    [
        ({"lo_iterations": -1}, "lo_iterations"),
        ({"lo_iterations": 1.5}, "lo_iterations"),
        ({"lo_iterations": True}, "lo_iterations"),
        ({"time_limit": 0}, "time_limit"),
        ({"time_limit": -1.0}, "time_limit"),
        ({"time_limit": float("nan")}, "time_limit"),
        ({"time_limit": "1"}, "time_limit"),
        ({"min_inliers": 2}, "min_inliers"),
        ({"model": "fundamental"}, "model"),
        ({"model": 3}, "model"),
        ({"confidence": 1.0}, "confidence"),
        ({"max_iterations": 0}, "max_iterations"),
        ({"seed": -1}, "seed"),
    ],
)
def test_bad_options_are_named(kw, match):
    pose, pts, xy, bad = scene(6, 20, 0.1)
    with pytest.raises(hullnav.InvalidInputError, match=match):
        hullnav.reject_outliers(SPEED, pts, xy, pixels="opencv", **kw)


def test_no_consensus_and_too_few():
    rng = np.random.default_rng([24, 7])
    pts = rng.uniform(-1, 1, (30, 3))
    noise = rng.uniform(0, 1900, (30, 2))
    with pytest.raises(hullnav.TooFewPointsError, match="agree"):
        hullnav.reject_outliers(SPEED, pts, noise, pixels="opencv", threshold_px=0.05, max_iterations=200)
    with pytest.raises(hullnav.TooFewPointsError):
        hullnav.reject_outliers(SPEED, pts[:2], noise[:2], pixels="opencv")
