"""Hostile selection options (issue 22, build item 6 and bug 3): every wrong type or range of every
option is an InvalidInputError naming the option, whatever ran before (no settings cache decides);
time_limit=None is no limit and every finite positive limit is a real one; max_subsets=inf is no cap;
brute force with a time limit is never refused for size."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

import hullnav
from hullnav import _core

CAM = hullnav.Camera.paper()
POSE = hullnav.Pose.from_euler([0.5, 1.0, 10.0], [30.0, 10.0, 25.0], degrees=True)


def scene(n, seed=0):
    rng = np.random.default_rng([seed, n, 22])
    return np.c_[rng.uniform(-0.5, 0.5, (n, 2)), np.zeros(n)]


PTS = scene(40)
SMALL = scene(12)  # C(12, 6) = 924: the warm brute-force calls stay cheap

# (method, option, value): each must be refused with an InvalidInputError whose text names the option.
# None is a documented value of threads (all cores), max_nodes, max_iter, hull_tol_px (the default) and
# seed (fresh entropy), so it is a wrong value only for the other options.
BAD = [
    *[("brute-force", "threads", v) for v in (True, False, 1.0, -1, 2**31, 2**70, "2", np.float64(2.0))],
    *[("exchange", "restarts", v) for v in (True, 1.0, -1, 2**31, 2**64, None, "1", 1.5)],
    *[("optimal", "max_nodes", v) for v in (True, 5.0, 0, -5, 2**63, 2**70, "5")],
    *[("brute-force", "max_subsets", v) for v in (0, 0.5, -1, math.nan, -math.inf, None, "10", True)],
    *[("optimal", "time_limit", v) for v in (0, 0.0, -1, -1e-300, math.nan, math.inf, -math.inf, "1", True, 1j)],
    *[("optimal", "gap_tol", v) for v in (-1, -1e-12, math.nan, math.inf, None, "0", True)],
    *[("exchange", "seed", v) for v in (-1, 2**64, 1.5, "1", True)],
    *[("exchange", "start", v) for v in ("bogus", "", None, 1, True)],
    *[("greedy", "direction", v) for v in ("sideways", "", None, 1, True)],
    *[("relaxation", "rel_tol", v) for v in (0, 1, -0.1, math.nan, math.inf, None, "0.1")],
    *[("relaxation", "max_iter", v) for v in (-1, 1.0, 2**70, "5", True)],
    *[("hull", "hull_tol_px", v) for v in (-1, math.nan, math.inf, "1")],
]


@pytest.mark.parametrize(("method", "name", "value"), BAD, ids=[f"{m}-{n}={v!r}" for m, n, v in BAD])
def test_bad_option_refused_naming_it_fresh_and_after_a_good_call(method, name, value):
    good = {
        "threads": 1,
        "restarts": 1,
        "max_nodes": 5,
        "max_subsets": 1e9,
        "time_limit": 1.0,
        "gap_tol": 0.0,
        "seed": 1,
        "start": "hull",
        "direction": "forward",
        "rel_tol": 0.1,
        "max_iter": 5,
        "hull_tol_px": 0.0,
    }[name]
    for warm in (False, True):  # the second round runs after an accepted call with the equal good value
        if warm:
            hullnav.select(CAM, POSE, SMALL, method, 6, **{name: good})
        with pytest.raises(hullnav.InvalidInputError, match=name):
            hullnav.select(CAM, POSE, SMALL, method, 6, **{name: value})


def test_numpy_integers_and_reals_accepted():
    assert hullnav.select(CAM, POSE, PTS, "exchange", 6, restarts=np.int64(2)).k == 6
    assert hullnav.select(CAM, POSE, PTS, "optimal", 6, max_nodes=np.int32(50)).k == 6
    assert hullnav.select(CAM, POSE, PTS, "optimal", 6, time_limit=np.float64(5.0)).k == 6


def test_every_finite_time_limit_is_a_real_deadline():
    # the core's Deadline: +inf (and anything not > 0) is none; every finite positive limit is finite
    assert _core.deadline_seconds_left(math.inf) == math.inf
    for t in (1e-3, 1.0, 1e7, 1e8, 1e9):
        left = _core.deadline_seconds_left(t)
        assert math.isfinite(left) and 0.9 * t <= left <= t, (t, left)
    for t in (1e10, 1e20, 1e300, np.finfo(float).max):  # past the clock: clamped to a finite horizon
        left = _core.deadline_seconds_left(t)
        assert math.isfinite(left) and left > 1e9, (t, left)


def test_huge_finite_time_limit_finishes_a_small_search():
    for t in (1e7, 1e300):
        s = hullnav.select(CAM, POSE, PTS, "brute-force", 4, time_limit=t)
        assert s.status == "ok" and s.k == 4
        o = hullnav.select(CAM, POSE, PTS, "optimal", 6, time_limit=t)
        assert o.status == "ok"


def test_small_time_limit_stops_a_long_brute_force():
    # C(40, 20) = 1.4e11 subsets (hours): the limit stops it within a few times the limit
    t0 = time.perf_counter()
    s = hullnav.select(CAM, POSE, PTS, "brute-force", 20, time_limit=0.05, threads=1)
    wall = time.perf_counter() - t0
    assert s.status == "time_limit" and s.k == 20 and len(s.indices) == 20
    assert wall < 2.0, wall


def test_max_subsets_inf_is_no_cap_and_the_cap_names_itself():
    with pytest.raises(hullnav.InvalidInputError, match="max_subsets"):
        hullnav.select(CAM, POSE, PTS, "brute-force", 6, max_subsets=1000)
    a = hullnav.select(CAM, POSE, PTS, "brute-force", 6, max_subsets=math.inf)  # C(40, 6) = 3.8e6 > 1000
    b = hullnav.select(CAM, POSE, PTS, "brute-force", 6)
    assert a.status == b.status == "ok" and list(a.indices) == list(b.indices)


def test_bug3_brute_force_with_a_time_limit_never_refuses_for_size():
    pts = scene(1000, seed=3)  # C(1000, 8) = 2.4e19 > 2^64
    assert math.comb(1000, 8) > 2**64
    for extra in ({"max_subsets": math.inf}, {}):
        t0 = time.perf_counter()
        s = hullnav.select(CAM, POSE, pts, "brute-force", 8, time_limit=0.01, **extra)
        wall = time.perf_counter() - t0
        assert s.status == "time_limit" and s.k == 8 and len(set(s.indices.tolist())) == 8
        assert math.isfinite(s.value) and s.value > 0
        assert s.lower_bound is None or s.lower_bound <= s.value
        assert wall < 2.0, wall  # 0.01 s of search plus the call's setup on a loaded machine
    c = hullnav.select(CAM, POSE, pts, "brute-force", 8, time_limit=0.01, max_subsets=math.inf, certify=True)
    assert c.status == "time_limit" and 0 < c.lower_bound <= c.value and math.isfinite(c.gap)  # a certificate
    with pytest.raises(hullnav.InvalidInputError, match="max_subsets"):  # no limit at all: refused, named
        hullnav.select(CAM, POSE, pts, "brute-force", 8)
