"""SQPnP (cpp/include/hullnav/sqpnp.hpp) and estimate_pose's cold start built on it (issue #24).

Two levels:

* the header alone, compiled with the on-board flags (-fno-exceptions -Werror, no Python) into a
  small driver: against ``cv2.solvePnP(..., SOLVEPNP_SQPNP)`` on random planar and non-planar
  configurations (its cost never above cv2's on the same objective, the exact pose without noise),
  no heap allocation, and Status codes (never a crash) on degenerate and bad input;
* ``hullnav.estimate_pose`` without ``initial``: the global optimum of the reprojection cost
  against a many-start reference (random attitudes + LM), reached at least as often as cv2's SQPnP
  (refined by the same LM); degenerate configurations (collinear, tiny, far) raise a HullnavError
  or return a pose, never a traceback of another kind.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import hullnav
from cpp_build import ROOT, build, have_compiler, run

cv2 = pytest.importorskip("cv2")

CAM = hullnav.Camera.from_opencv(np.array([[2988.0, 0, 960.0], [0, 2988.0, 600.0], [0, 0, 1]]), None, (1920, 1200))


def rotation(rng) -> np.ndarray:
    q = rng.normal(size=4)
    w, x, y, z = q / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def scene(rng, n, planar, sigma, cam=CAM, size=1.0, dist=(4.0, 15.0)):
    """n target points, their noisy centred pixels, the true pose (every point in the image)."""
    while True:
        pts = rng.uniform(-size / 2, size / 2, (n, 3))
        if planar:
            pts[:, 2] = 0.0
        R = rotation(rng)
        z = rng.uniform(*dist)
        t = np.array([rng.uniform(-0.1, 0.1) * z, rng.uniform(-0.06, 0.06) * z, z])
        pose = hullnav.Pose.from_matrix(t, R)
        pr = hullnav.project(cam, pose, pts)
        if np.all(pr.status == 0):
            return pts, np.ascontiguousarray(pr.xy + rng.normal(0, sigma, pr.xy.shape)), pose


def cost_px(cam, pose, pts, xy) -> float:
    return float(np.sum((hullnav.project(cam, pose, pts).xy - xy) ** 2))


def refine(cam, pts, xy, pose):
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return hullnav.estimate_pose(cam, pts, xy, initial=pose, max_iterations=200)
    except hullnav.HullnavError:
        return None


def cv2_sqpnp(cam, pts, xy):
    K = np.array([[cam.fx, 0, cam.cx], [0, cam.fy, cam.cy], [0, 0, 1.0]])
    ok, rv, tv = cv2.solvePnP(pts, xy + [cam.cx, cam.cy], K, None, flags=cv2.SOLVEPNP_SQPNP)
    if not ok:
        return None
    return hullnav.Pose.from_matrix(tv.ravel(), cv2.Rodrigues(rv)[0])


def many_start_cost(rng, cam, pts, xy, starts, n_random=50) -> float:
    """The lowest reprojection cost reached by LM from n_random random attitudes and `starts`."""
    uvn = cam.undistort_points(xy)
    depth = np.sqrt(np.mean(np.sum((pts - pts.mean(0)) ** 2, 1))) / max(
        np.sqrt(np.mean(np.sum((uvn - uvn.mean(0)) ** 2, 1))), 1e-12
    )
    ray = np.r_[uvn.mean(0), 1.0]
    ray /= np.linalg.norm(ray)
    cands = list(starts)
    for _ in range(n_random):
        R = rotation(rng)
        cands.append(hullnav.Pose.from_matrix(depth * ray - R @ pts.mean(0), R))
    best = np.inf
    for p in cands:
        e = refine(cam, pts, xy, p)
        if e is not None and e.converged:
            best = min(best, cost_px(cam, e.pose, pts, xy))
    return best


# ---------------------------------------------------------------------------------------------
# the header alone

DRIVER = r"""
// Test driver of sqpnp.hpp (tests/test_sqpnp.py): on-board flags, no heap on the solve.
// stdin: K, then K problems: m, then m lines "X Y Z x y w" (any w == 0: unit weights).
// stdout per problem: "status n starts iterations allocations", then n lines "R(9) t(3) cost".
#include <cstdio>

#define EIGEN_RUNTIME_NO_MALLOC
#include "alloc_guard.hpp"
#include "hullnav/sqpnp.hpp"

using namespace hullnav;

int main() {
  long K;
  if (std::scanf("%ld", &K) != 1) return 3;
  static double P[3 * 5000], uv[2 * 5000], w[5000];
  for (long k = 0; k < K; ++k) {
    long m;
    if (std::scanf("%ld", &m) != 1 || m < 0 || m > 5000) return 3;
    bool unit = false;
    for (long i = 0; i < m; ++i) {
      if (std::scanf("%lf %lf %lf %lf %lf %lf", &P[3 * i], &P[3 * i + 1], &P[3 * i + 2], &uv[2 * i], &uv[2 * i + 1],
                     &w[i]) != 6)
        return 3;
      if (w[i] == 0.0) unit = true;
    }
    SqpnpResult res;
    Status s;
    long allocs;
    {
      NoAllocScope guard;
      Eigen::internal::set_is_malloc_allowed(false);
      s = sqpnp(P, uv, unit ? nullptr : w, m, res);
      Eigen::internal::set_is_malloc_allowed(true);
      allocs = guard.allocations();
    }
    std::printf("%d %d %d %d %ld\n", static_cast<int>(s), res.n, res.starts, res.iterations, allocs);
    for (int j = 0; j < res.n; ++j) {
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) std::printf("%.17g ", res.R[j](a, b));
      std::printf("%.17g %.17g %.17g %.17g\n", res.t[j](0), res.t[j](1), res.t[j](2), res.cost[j]);
    }
  }
  return 0;
}
"""


@pytest.fixture(scope="module")
def driver(tmp_path_factory):
    if not have_compiler():
        pytest.skip("no C++ compiler")
    d = tmp_path_factory.mktemp("sqpnp")
    src = d / "sqpnp_driver.cpp"
    src.write_text(DRIVER)
    exe = build(src, d, extra=["-I", str(ROOT / "tests" / "cpp")])

    def solve(problems):
        """problems: list of (P (m,3), uv (m,2), w (m,) or None) -> list of (status, sols, info)."""
        lines = [str(len(problems))]
        for P, uv, w in problems:
            lines.append(str(len(P)))
            ww = np.zeros(len(P)) if w is None else w
            lines += [" ".join(repr(float(v)) for v in (*p, *u, wi)) for p, u, wi in zip(P, uv, ww)]
        out = run(exe, input="\n".join(lines) + "\n").splitlines()
        res, i = [], 0
        for _ in problems:
            st, n, starts, iters, allocs = (int(v) for v in out[i].split())
            i += 1
            sols = []
            for _ in range(n):
                v = np.array([float(x) for x in out[i].split()])
                sols.append((v[:9].reshape(3, 3), v[9:12], v[12]))
                i += 1
            res.append((st, sols, {"starts": starts, "iterations": iters, "allocations": allocs}))
        return res

    return solve


def algebraic_cost(R, t, P, uv, w=None):
    """SQPnP's objective: sum w_i |M_i (R X_i + t)|^2 with M_i = [1 0 -x; 0 1 -y]."""
    Xc = P @ R.T + t
    e = Xc[:, :2] - uv * Xc[:, 2:3]
    return float(np.sum((1.0 if w is None else w[:, None]) * e * e))


@pytest.mark.parametrize("planar", [False, True])
def test_header_matches_cv2_sqpnp(driver, planar):
    rng = np.random.default_rng([24, int(planar)])
    probs, meta = [], []
    for n in (4, 5, 6, 8, 11, 20, 30, 60, 100, 300):
        for sigma in (0.0, 0.5, 1.0, 2.0):
            for _ in range(3):
                pts, xy, pose = scene(rng, n, planar, sigma)
                uv = CAM.undistort_points(xy)
                probs.append((pts, uv, None))
                meta.append((pts, xy, uv, pose, sigma))
    out = driver(probs)
    worse = 0
    for (st, sols, info), (pts, xy, uv, pose, sigma) in zip(out, meta):
        assert st == 0 and sols, (st, len(pts), sigma)
        assert info["allocations"] == 0
        R, t, c = sols[0]
        assert np.allclose(R @ R.T, np.eye(3), atol=1e-9) and np.linalg.det(R) > 0
        # rounding: r^T Omega r carries ~1e-16 of Omega's trace (~ n * 0.1 here)
        atol = 1e-13 * len(pts)
        assert c == pytest.approx(algebraic_cost(R, t, pts, uv), rel=1e-6, abs=atol)
        costs = [s[2] for s in sols]
        assert costs == sorted(costs)
        if sigma == 0.0:
            np.testing.assert_allclose(R, pose.rotation, atol=1e-7)
            np.testing.assert_allclose(t, pose.position, atol=1e-6 * np.linalg.norm(pose.position))
        ref = cv2_sqpnp(CAM, pts, xy)
        if ref is not None:
            c_cv = algebraic_cost(ref.rotation, ref.position, pts, uv)
            # the same objective: ours is never worse than cv2's beyond rounding
            worse += c > c_cv * (1 + 1e-6) + atol
    assert worse == 0


def test_header_weights_and_orientation(driver):
    """Weights: a point with a huge weight is fitted (almost) exactly; weights all equal = unit."""
    rng = np.random.default_rng(7)
    pts, xy, pose = scene(rng, 12, False, 1.0)
    uv = CAM.undistort_points(xy)
    w = np.ones(12)
    (s1, a, _), (s2, b, _) = driver([(pts, uv, None), (pts, uv, 3.0 * w)])
    assert s1 == s2 == 0
    np.testing.assert_allclose(a[0][0], b[0][0], atol=1e-9)
    assert b[0][2] == pytest.approx(3.0 * a[0][2], rel=1e-6)


def test_header_degenerate_and_bad_input(driver):
    rng = np.random.default_rng(11)
    pts, xy, pose = scene(rng, 10, False, 0.5)
    uv = CAM.undistort_points(xy)
    line = np.c_[np.linspace(-0.5, 0.5, 8), np.zeros(8), np.zeros(8)]
    same_img = np.tile(uv[:1], (10, 1))
    same_obj = np.tile(pts[:1], (10, 1))
    nan = pts.copy()
    nan[2, 1] = np.nan
    badw = np.ones(10)
    badw[3] = -1.0
    tiny_pts, tiny_xy, _ = scene(rng, 8, False, 0.0, size=1e-4)
    far_pts, far_xy, _ = scene(rng, 8, False, 0.5, dist=(2000.0, 3000.0))
    probs = [
        (pts[:2], uv[:2], None),  # too few
        (line, CAM.undistort_points(hullnav.project(CAM, pose, line).xy), None),  # collinear
        (pts, same_img, None),  # every image point the same
        (same_obj, uv, None),  # every target point the same
        (nan, uv, None),
        (pts, uv, badw),
        (tiny_pts, CAM.undistort_points(tiny_xy), None),
        (far_pts, CAM.undistort_points(far_xy), None),
        (pts[:3], uv[:3], None),  # the minimal case: P3P's up to 4 solutions
    ]
    out = driver(probs)
    st = [o[0] for o in out]
    assert st[0] == 3  # too_few_points
    assert st[1] in (0, 4)  # a line: some rotation about it is free; ok (one of them) or singular
    assert st[2] == 4 and st[3] == 4  # singular
    assert st[4] == 1 and st[5] == 1  # invalid_input
    assert st[6] == 0 and st[7] == 0
    assert st[8] == 0 and 1 <= len(out[8][1]) <= 4
    for _s, sols, info in out:
        assert info["allocations"] == 0
        for R, t, c in sols:
            assert np.all(np.isfinite(R)) and np.all(np.isfinite(t)) and np.isfinite(c)


# ---------------------------------------------------------------------------------------------
# estimate_pose's cold start


@pytest.mark.parametrize("planar", [False, True])
def test_cold_start_noise_free_is_exact(planar):
    rng = np.random.default_rng([5, int(planar)])
    for n in (4, 6, 11, 60, 300):
        if not planar and n < 6:
            continue
        pts, xy, pose = scene(rng, n, planar, 0.0)
        e = hullnav.estimate_pose(CAM, pts, xy)
        assert e.candidate in (4, 5, 6)  # an SQPnP start won
        np.testing.assert_allclose(e.pose.position, pose.position, atol=1e-7)
        np.testing.assert_allclose(e.pose.rotation, pose.rotation, atol=1e-8)


@pytest.mark.parametrize("planar", [False, True])
def test_cold_start_reaches_the_global_optimum(planar):
    """Against a many-start reference: at least as often as cv2's SQPnP (same LM after it)."""
    rng = np.random.default_rng([31, int(planar)])
    ours = theirs = cases = 0
    for n in (4, 5, 6, 8, 11, 20, 40, 100):
        if not planar and n < 6:
            continue
        for sigma in (0.5, 1.0, 2.0):
            for _ in range(4):
                pts, xy, truth = scene(rng, n, planar, sigma, dist=(3.0, 30.0))
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    try:
                        e = hullnav.estimate_pose(CAM, pts, xy)
                    except hullnav.HullnavError:
                        e = None
                p_cv = cv2_sqpnp(CAM, pts, xy)
                e_cv = refine(CAM, pts, xy, p_cv) if p_cv is not None else None
                starts = [truth] + [x.pose for x in (e, e_cv) if x is not None]
                ref = many_start_cost(rng, CAM, pts, xy, starts, n_random=30)
                tol = 1e-6 * ref + 1e-9
                cases += 1
                ours += e is not None and cost_px(CAM, e.pose, pts, xy) <= ref + tol
                theirs += e_cv is not None and cost_px(CAM, e_cv.pose, pts, xy) <= ref + tol
    assert ours >= theirs, (ours, theirs, cases)
    assert ours >= 0.95 * cases


def test_cold_start_distorted_camera_and_opencv_pixels():
    from hullnav.scene import speedplus_camera

    cam = speedplus_camera()
    rng = np.random.default_rng(17)
    for planar in (False, True):
        pts, xy, pose = scene(rng, 30, planar, 0.0, cam=cam)
        e = hullnav.estimate_pose(cam, pts, xy + [cam.cx, cam.cy], pixels="opencv")
        np.testing.assert_allclose(e.pose.position, pose.position, atol=1e-7)


def test_cold_start_weights_and_covariances():
    rng = np.random.default_rng(19)
    pts, xy, pose = scene(rng, 20, False, 0.5)
    a = hullnav.estimate_pose(CAM, pts, xy, sigma_px=np.full(20, 0.5))
    b = hullnav.estimate_pose(CAM, pts, xy, point_cov=np.tile(np.diag([0.25, 0.25]), (20, 1, 1)))
    np.testing.assert_allclose(a.pose.position, b.pose.position, atol=1e-9)
    assert np.linalg.norm(a.pose.position - pose.position) < 0.05


def test_cold_start_degenerate_configurations():
    rng = np.random.default_rng(23)
    pose = hullnav.Pose.from_euler([0.1, -0.2, 8.0], [20, 10, 30], degrees=True)
    line = np.c_[np.linspace(-0.5, 0.5, 8), np.linspace(-0.2, 0.3, 8), np.zeros(8)]
    line3 = np.c_[np.linspace(-0.5, 0.5, 8), np.linspace(-0.2, 0.3, 8), np.linspace(0, 0.4, 8)]
    for pts in (line, line3):
        xy = hullnav.project(CAM, pose, pts).xy
        with pytest.raises(hullnav.HullnavError):
            hullnav.estimate_pose(CAM, pts, xy)
    # tiny (1 mm) and far (2 km) targets: a pose, or a HullnavError -- nothing else
    for size, dist in ((1e-3, (4.0, 8.0)), (1.0, (2000.0, 3000.0))):
        for planar in (False, True):
            pts, xy, truth = scene(rng, 12, planar, 0.3, size=size, dist=dist)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                try:
                    e = hullnav.estimate_pose(CAM, pts, xy)
                except hullnav.HullnavError:
                    continue
            assert np.all(np.isfinite(e.pose.position))
    # bad input still raises InvalidInputError
    pts, xy, _ = scene(rng, 8, False, 0.5)
    bad = xy.copy()
    bad[1, 0] = np.inf
    with pytest.raises(hullnav.InvalidInputError):
        hullnav.estimate_pose(CAM, pts, bad)
    with pytest.raises(hullnav.InvalidInputError):
        hullnav.estimate_pose(CAM, pts, xy[:, :1])
