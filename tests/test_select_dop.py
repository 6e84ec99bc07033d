"""DOP-aware selection: optimal == brute force, certificates below the optimum, exchange vs hull,
time limits, bad inputs.  (No timings here: speed lives in benchmarks/bench_select.py.)"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

import hullnav
from hullnav import _core

CAM = hullnav.Camera.paper()
POSE = hullnav.Pose.from_euler([0.5, 1.0, 10.0], [30.0, 10.0, 25.0], degrees=True)
CRITERIA = ["pdop", "adop", "gdop", "logdet"]


def scene(seed, n, planar=True):
    rng = np.random.default_rng([seed, n, 4])
    z = np.zeros(n) if planar else rng.uniform(-0.3, 0.3, n)
    return np.c_[rng.uniform(-0.5, 0.5, (n, 2)), z]


def sigmas(seed, n):
    return np.random.default_rng([seed, n, 5]).uniform(0.5, 2.0, n)


def reference_optimum(pts, k, criterion, sigma=1.0):
    """Plain-numpy exhaustive reference (small n only)."""
    H = hullnav.jacobian(CAM, POSE, pts).reshape(len(pts), 2, 6)
    w = np.ones(len(pts)) if np.ndim(sigma) == 0 else 1.0 / np.asarray(sigma) ** 2
    best = math.inf
    for c in itertools.combinations(range(len(pts)), k):
        A = sum(w[i] * H[i].T @ H[i] for i in c)
        try:
            G = np.linalg.inv(A)
        except np.linalg.LinAlgError:
            continue
        if criterion == "logdet":
            v = np.linalg.slogdet(G)[1]
        else:
            sl = {"pdop": slice(0, 3), "adop": slice(3, 6), "gdop": slice(0, 6)}[criterion]
            v = math.sqrt(np.trace(G[sl, sl]))
        best = min(best, v)
    return best


def close(a, b, crit):
    return abs(a - b) <= (1e-7 * max(1.0, abs(b)) if crit == "logdet" else 1e-7 * b)


@pytest.mark.parametrize("crit", CRITERIA)
@pytest.mark.parametrize("planar", [True, False])
def test_optimal_equals_brute_force(crit, planar):
    for seed in range(12):
        n = 9 + seed % 6
        pts = scene(seed, n, planar)
        sig = sigmas(seed, n) if seed % 2 else 1.0
        k = (4 if planar else 6) + seed % 3
        o = hullnav.select(CAM, POSE, pts, "optimal", k, crit, sigma_px=sig, gap_tol=0)
        b = hullnav.select(CAM, POSE, pts, "brute-force", k, crit, sigma_px=sig)
        assert o.status == "ok" and b.status == "ok"
        assert close(o.value, b.value, crit), (seed, o.value, b.value)
        assert o.gap is not None and o.gap <= 1e-7 * (1 if crit != "logdet" else max(1, abs(o.value)))
        for s in (o, b):  # the whole selection is evaluated consistently
            assert s.k == k and len(set(s.indices.tolist())) == k


def test_brute_force_matches_numpy_reference():
    for seed, crit in zip(range(4), CRITERIA):
        pts = scene(100 + seed, 9)
        sig = sigmas(seed, 9)
        ref = reference_optimum(pts, 5, crit, sig)
        b = hullnav.select(CAM, POSE, pts, "brute-force", 5, crit, sigma_px=sig)
        assert close(b.value, ref, crit)


def test_optimal_equals_brute_force_larger_k_range():
    # harder instances: k around n/2 (many subsets), the Table 1 scenario
    for seed in range(6):
        pts = scene(200 + seed, 16)
        for k in (5, 8):
            o = hullnav.select(CAM, POSE, pts, "optimal", k)
            b = hullnav.select(CAM, POSE, pts, "brute-force", k)
            assert close(o.value, b.value, "pdop")


@pytest.mark.parametrize("crit", CRITERIA)
def test_certificates_below_optimum(crit):
    for seed in range(8):
        n = 10 + seed
        pts = scene(300 + seed, n, planar=seed % 2 == 0)
        k = 6 + seed % 2
        opt = hullnav.select(CAM, POSE, pts, "brute-force", k, crit).value
        for m in ("exchange", "greedy", "relaxation", "random", "optimal"):
            s = hullnav.select(CAM, POSE, pts, m, k, crit, certify=True, seed=seed)
            assert s.lower_bound is not None
            tol = 1e-9 * max(1.0, abs(opt))
            assert s.lower_bound <= opt + tol, (m, s.lower_bound, opt)
            assert s.value >= opt - tol
            assert s.gap is not None and s.gap >= -1e-9


def test_exchange_never_worse_than_hull_and_close_to_optimal():
    zs = []
    for seed in range(25):
        n = 10 + seed % 16
        pts = scene(400 + seed, n)
        h = hullnav.select(CAM, POSE, pts, "hull")
        e = hullnav.select(CAM, POSE, pts, "exchange")  # k = None: hull size
        o = hullnav.select(CAM, POSE, pts, "optimal")
        assert e.k == h.k == o.k
        assert e.pdop <= h.pdop * (1 + 1e-12)
        assert o.pdop <= e.pdop * (1 + 1e-9)
        zs.append(e.pdop / o.pdop)
    assert np.mean(zs) < 1.01


def test_greedy_and_maxarea():
    pts = scene(7, 30)
    for d in ("backward", "forward"):
        s = hullnav.select(CAM, POSE, pts, "greedy", 8, direction=d)
        assert s.k == 8 and s.extra["direction"] == d
    hull = hullnav.select(CAM, POSE, pts, "hull")
    m = hullnav.select(CAM, POSE, pts, "max-area")
    assert sorted(m.indices) == sorted(hull.indices)  # k = hull size: the hull itself
    if hull.k > 4:
        k = hull.k - 1
        m = hullnav.select(CAM, POSE, pts, "max-area", k)
        assert set(m.indices) <= set(hull.indices)
        # exact: compare with every k-subset of the hull vertices
        xy_all = hullnav.project(CAM, POSE, pts).xy
        hv = hullnav.convex_hull(xy_all)
        xy = xy_all[hv]
        best = 0.0
        for c in itertools.combinations(range(len(hv)), k):
            p = xy[list(c)]
            best = max(best, 0.5 * abs(np.dot(p[:, 0], np.roll(p[:, 1], -1)) - np.dot(p[:, 1], np.roll(p[:, 0], -1))))
        assert m.extra["area_px2"] == pytest.approx(best, rel=1e-12)
    # k larger than the hull: grown by greedy forward selection
    g = hullnav.select(CAM, POSE, pts, "max-area", hull.k + 3)
    assert g.k == hull.k + 3 and set(hull.indices) <= set(g.indices)


def test_time_limit_returns_certified_incumbent():
    pts = scene(11, 300)
    s = hullnav.select(CAM, POSE, pts, "optimal", 14, time_limit=1e-9)
    assert s.status == "time_limit"
    assert s.lower_bound is not None and s.lower_bound <= s.value and s.gap >= 0
    o = hullnav.select(CAM, POSE, pts, "optimal", 14, max_nodes=1)
    assert o.status in ("time_limit", "ok") and o.lower_bound <= o.value
    b = hullnav.select(CAM, POSE, pts, "brute-force", 6, time_limit=0.01)
    assert b.status == "time_limit" and b.k == 6


def test_revolving_door_order():
    for n, k in ((7, 3), (9, 4), (10, 6)):
        seen = [tuple(_core.revolving_door_unrank(n, k, r)) for r in range(math.comb(n, k))]
        assert len(set(seen)) == math.comb(n, k)
        for a, b in zip(seen, seen[1:]):
            assert len(set(a) ^ set(b)) == 2  # one swap


def test_bad_inputs():
    pts = scene(1, 12)
    with pytest.raises(hullnav.InvalidInputError):
        hullnav.select(CAM, POSE, pts, "optimal", 3)  # below 4 on a planar target
    with pytest.raises(hullnav.InvalidInputError):
        hullnav.select(CAM, POSE, scene(1, 12, False), "optimal", 5)  # below 6 off-plane
    with pytest.raises(hullnav.InvalidInputError):
        hullnav.select(CAM, POSE, pts, "exchange", 13)  # more than visible
    with pytest.raises(hullnav.InvalidInputError):
        hullnav.select(CAM, POSE, pts, "exchange", 6, "volume")
    with pytest.raises(hullnav.InvalidInputError):
        hullnav.select(CAM, POSE, pts, "greedy", 6, direction="sideways")
    with pytest.raises(hullnav.InvalidInputError):
        hullnav.select(CAM, POSE, pts, "exchange", 6, start="middle")
    with pytest.raises(hullnav.InvalidInputError):
        hullnav.select(CAM, POSE, scene(2, 200), "brute-force", 12)  # C(200, 12): refused
    with pytest.raises(hullnav.InvalidInputError):
        hullnav.select(CAM, POSE, pts, "optimal", 6, sigma_px=np.r_[np.ones(11), np.nan])
    bad = pts.copy()
    bad[3, 1] = np.nan
    with pytest.raises(hullnav.InvalidInputError, match="row 3"):
        hullnav.select(CAM, POSE, bad, "optimal", 4)
    with pytest.raises(hullnav.InvalidInputError, match="unknown option.*time_limt"):
        hullnav.select(CAM, POSE, pts, "optimal", 4, time_limt=0.001)  # a misspelt option is refused
    for tl in (0, -1, float("nan"), float("inf")):
        with pytest.raises(hullnav.InvalidInputError, match="time_limit"):
            hullnav.select(CAM, POSE, pts, "optimal", 4, time_limit=tl)
    for seed in (-1, 2**64, 1.5):
        with pytest.raises(hullnav.InvalidInputError, match="seed"):
            hullnav.select(CAM, POSE, pts, "random", 4, seed=seed)
    with pytest.raises(hullnav.InvalidInputError, match="k must be at least 4"):
        hullnav.select(CAM, POSE, pts, "exchange", 3)
    for k in (0, -2, 4.0, True, "4"):  # None is the one way to say "the hull size"
        with pytest.raises(hullnav.InvalidInputError, match=r"k must be None \(the hull size\) or an integer >= 1"):
            hullnav.select(CAM, POSE, pts, "exchange", k)
    with pytest.raises(hullnav.InvalidInputError, match="unknown method"):
        hullnav.select(CAM, POSE, pts, "hul")


def test_collinear_points_are_handled():
    # points on a line give singular subsets; every method must either find a regular subset or
    # say clearly that none exists
    x = np.linspace(-0.5, 0.5, 10)
    line = np.c_[x, 0.2 * x, np.zeros(10)]
    for m in ("optimal", "brute-force", "exchange", "greedy", "relaxation"):
        with pytest.raises(hullnav.HullnavError):
            hullnav.select(CAM, POSE, line, m, 5)
    # one point off the line: subsets containing it may be regular
    pts = np.r_[line, [[0.1, 0.4, 0.0], [-0.3, -0.4, 0.0]]]
    o = hullnav.select(CAM, POSE, pts, "optimal", 5)
    b = hullnav.select(CAM, POSE, pts, "brute-force", 5)
    assert close(o.value, b.value, "pdop")
