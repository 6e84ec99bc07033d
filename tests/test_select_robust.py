"""Issue #11 reproducers: exact brute force on clusters, relaxation/certify that never raise on
input that gives a pose, time limits that are validated and bound wall time, gap_tol."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest
from hullnav.errors import InvalidInputError

import hullnav
from hullnav import _core

CAM = hullnav.Camera.paper()
POSE = hullnav.Pose.from_euler([0.5, 1.0, 10.0], [30.0, 10.0, 25.0], degrees=True)


def clusters_issue():
    rng = np.random.default_rng(1)
    c = rng.uniform(-0.45, 0.45, (4, 2))
    pts = c[np.arange(60) % 4] + rng.normal(0, 0.002, (60, 2))
    return np.c_[pts, np.zeros(60)]


@pytest.mark.parametrize("threads", [1, 2])
def test_brute_force_exact_on_tight_clusters(threads):
    # the issue's reproducer: with refactorisation every 128 steps the drift of the rank-2 updates
    # returned PDOP 0.549641 and certified it
    b = hullnav.select(CAM, POSE, clusters_issue(), "brute-force", 4, threads=threads)
    assert sorted(b.indices.tolist()) == [7, 12, 14, 34]
    assert b.pdop == pytest.approx(0.546517, abs=5e-7)
    assert b.status == "ok" and b.gap == 0.0


def test_optimal_exact_and_within_gap_on_tight_clusters():
    pts = clusters_issue()
    o0 = hullnav.select(CAM, POSE, pts, "optimal", 4, gap_tol=0)
    assert sorted(o0.indices.tolist()) == [7, 12, 14, 34] and o0.proven_optimal
    o = hullnav.select(CAM, POSE, pts, "optimal", 4)  # default gap_tol = 1e-4
    assert o.status == "ok" and o.value <= o0.value * (1 + 1e-4)
    assert o.lower_bound <= o0.value * (1 + 1e-12)  # the bound is certified
    assert o.gap <= 1e-4 + 1e-12


@pytest.mark.parametrize("seed", [0, 2, 3])
def test_optimal_branches_on_clusters(seed):
    # 2 mm clusters, k = hull size: before the cluster branching the continuous relaxation split the
    # clusters' counts and the search took 46 000-100 000 nodes without closing the gap in 5 s; with
    # it, a few hundred nodes prove the optimum (gap_tol = 0) and the result matches brute force on k = 4
    rng = np.random.default_rng([seed, 60, 11])
    c = rng.uniform(-0.45, 0.45, (4, 2))
    pts = np.c_[c[np.arange(60) % 4] + rng.normal(0, 0.002, (60, 2)), np.zeros(60)]
    o = hullnav.select(CAM, POSE, pts, "optimal", gap_tol=0, max_nodes=5000)
    assert o.status == "ok" and o.proven_optimal and o.nodes <= 2000, (o.status, o.nodes)
    o4 = hullnav.select(CAM, POSE, pts, "optimal", 4, gap_tol=0)
    b4 = hullnav.select(CAM, POSE, pts, "brute-force", 4, threads=1)
    assert o4.value == pytest.approx(b4.value, rel=1e-12) and o4.proven_optimal


def test_optimal_regions_exact_where_used():
    # the partition into regions of the root relaxation's support (taken when the plain search passes
    # its node budget) is exact: optimal(gap_tol = 0) equals brute force on every instance of the
    # families where it is used, and it is used on some of them
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
    from select_families import FAMILIES

    used, bad = 0, []
    for fam in ("clusters-2cm", "two-lines", "close-range", "rim", "crossing-lines"):
        for n in (20, 24, 30):
            for t in range(6):
                cam, pose, pts, sig = FAMILIES[fam](np.random.default_rng([t, n, 99]), n)
                for k in (4, 5, 6):
                    try:
                        o = hullnav.select(cam, pose, pts, "optimal", k, sigma_px=sig, gap_tol=0)
                    except ValueError:  # too few visible points (close range)
                        continue
                    b = hullnav.select(cam, pose, pts, "brute-force", k, sigma_px=sig, threads=1)
                    used += o.extra["partition"] == "regions"
                    if not (o.value <= b.value * (1 + 1e-10) and o.proven_optimal):
                        bad.append((fam, n, t, k, o.value, b.value, o.extra))
    assert used >= 10, used
    assert not bad, bad[:5]


@pytest.mark.parametrize("trial", [0, 1])
def test_optimal_close_range_1000_solved(trial):
    # close range, n = 1000, k = hull size (issue #11's remaining miss): the plain search needed > 20 s
    # (192 000 nodes to reach the default gap_tol on trial 0, not within 20 s on trial 1); branching
    # on the regions of the root relaxation's support solves both within a few hundred compositions
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
    from select_families import FAMILIES

    cam, pose, pts, sig = FAMILIES["close-range"](np.random.default_rng([trial, 1000, 11]), 1000)
    o = hullnav.select(cam, pose, pts, "optimal", time_limit=20.0)
    assert o.status == "ok" and o.gap <= 1e-4 + 1e-12, (o.status, o.gap, o.nodes)
    assert o.extra["partition"] == "regions" and o.nodes <= 5000, (o.extra, o.nodes)
    ex = hullnav.select(cam, pose, pts, "exchange", o.k)
    assert o.value <= ex.value * (1 + 1e-12)


def two_diagonals():
    s = np.linspace(-0.5, 0.5, 4)
    return np.c_[np.r_[np.c_[s, s], np.c_[s, -s]], np.zeros(8)]


def test_relaxation_and_certify_never_raise_on_two_diagonals():
    pts = two_diagonals()
    b = hullnav.select(CAM, POSE, pts, "brute-force", 4)
    r = hullnav.select(CAM, POSE, pts, "relaxation", 4)
    assert r.k == 4 and math.isfinite(r.pdop) and r.lower_bound <= b.value * (1 + 1e-9)
    for m in ("hull", "greedy", "exchange", "optimal", "max-area"):
        s = hullnav.select(CAM, POSE, pts, m, 4, certify=True)
        assert s.lower_bound is not None and s.lower_bound <= b.value * (1 + 1e-9), m


def test_relaxation_never_raises_on_crossing_lines():
    # about 9 % of such layouts rounded to a singular subset before the repair
    for seed in range(40):
        rng = np.random.default_rng([seed, 11])
        n = 8 + seed % 9
        s = rng.uniform(-0.5, 0.5, n)
        sg = np.where(np.arange(n) % 2 == 0, 1.0, -1.0)
        pts = np.c_[s, sg * s, np.zeros(n)]
        r = hullnav.select(CAM, POSE, pts, "relaxation", 4 + seed % 3)
        assert math.isfinite(r.pdop) and r.lower_bound <= r.value * (1 + 1e-9)


@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan"), float("inf"), -float("inf")])
def test_invalid_time_limit_rejected(bad):
    with pytest.raises(InvalidInputError, match="time_limit"):
        hullnav.select(CAM, POSE, two_diagonals(), "optimal", 4, time_limit=bad)


def _core_select(method, time_limit, gap_tol=1e-4):
    """The engine through its binding, bypassing the Python checks (the core must refuse by itself)."""
    s = _core.SelectSettings()
    s.method = _core.Method(method)
    s.k = 4
    s.time_limit = time_limit
    s.gap_tol = gap_tol
    return _core.select(CAM, POSE, np.ascontiguousarray(two_diagonals(), dtype=float), s)


@pytest.mark.parametrize("algo", ["optimal", "exchange", "brute_force", "greedy", "relaxation"])
def test_core_rejects_invalid_time_limit(algo):
    method = getattr(_core.Method, algo)
    for bad in (0.0, -1.0, float("nan"), -math.inf):
        with pytest.raises(InvalidInputError, match="time_limit"):
            _core_select(method, bad)
    with pytest.raises(InvalidInputError, match="gap_tol"):
        _core_select(_core.Method.optimal, math.inf, gap_tol=-1.0)
    # +inf is "no limit" and a huge finite limit does not overflow the deadline
    for tl in (math.inf, 1e300, 1e12):
        assert _core_select(method, tl).status == "ok"


def test_huge_time_limit_is_no_limit():
    o = hullnav.select(CAM, POSE, clusters_issue(), "optimal", 4, time_limit=1e300, gap_tol=0)
    assert o.status == "ok" and o.proven_optimal


@pytest.mark.parametrize("method", ["optimal", "exchange", "greedy", "relaxation", "brute-force"])
def test_time_limit_bounds_wall_time(method):
    # n = 3000: unbounded, exchange / optimal / greedy take well over the limit; the issue's
    # contract is wall <= 1.2 limit + 1 ms (measured in benchmarks/bench_select.py --families);
    # the test allows for a loaded machine.
    rng = np.random.default_rng([5, 11])
    n = 3000
    pts = np.c_[rng.uniform(-0.5, 0.5, (n, 2)), np.zeros(n)]
    limit = 0.005
    k = 5 if method == "brute-force" else None  # C(3000, 5) ~ 2e15 subsets
    best = math.inf
    for _ in range(3):  # the fastest of 3: on a shared, loaded machine a run can be descheduled
        t0 = time.perf_counter()
        s = hullnav.select(CAM, POSE, pts, method, k, time_limit=limit, threads=1)
        wall = time.perf_counter() - t0
        best = min(best, wall)  # the whole call: the limit counts from the call's start
        assert wall < 2.0, (method, wall)
        # a stopped method still returns a complete subset of the asked size (greedy and relaxation
        # used to come back empty with status time_limit)
        assert s.status == "time_limit", method
        assert s.k >= 4 and s.k == (k or s.hull_size or s.k) and len(set(s.indices.tolist())) == s.k, (method, s.k)
        assert math.isfinite(s.value) and s.value > 0
    assert best <= 4 * limit + 0.02, (method, best)
    if method == "optimal":
        assert s.status == "time_limit" and s.lower_bound is not None and s.lower_bound <= s.value


def test_optimal_stopped_early_carries_certified_gap():
    rng = np.random.default_rng([3, 11])
    pts = np.c_[rng.uniform(-0.45, 0.45, (4, 2))[np.arange(60) % 4] + rng.normal(0, 0.002, (60, 2)), np.zeros(60)]
    exact = hullnav.select(CAM, POSE, pts, "brute-force", 4)
    for tl in (1e-4, 1e-3):
        s = hullnav.select(CAM, POSE, pts, "optimal", 4, time_limit=tl, gap_tol=0)
        if s.status == "time_limit":
            assert not s.proven_optimal
        assert s.lower_bound <= exact.value * (1 + 1e-9) and s.value >= exact.value * (1 - 1e-12)
