"""Hostile input to the Python API (issue #13): every bad argument raises a HullnavError naming it,
and every memory layout / byte order of the same data gives the same answer.

Table-driven: (call, expected error class, message fragment).
"""

from __future__ import annotations

import numpy as np
import pytest
from hullnav.errors import HullnavError, InvalidInputError

import hullnav

CAM = hullnav.Camera.from_sensor(3.8, 8.9, 1280, 768)
POSE = hullnav.Pose.from_euler([0.5, 1.0, 10.0], [30.0, 10.0, 25.0], degrees=True)


def _points(n=12, seed=3):
    rng = np.random.default_rng(seed)
    return np.column_stack([rng.uniform(-1.5, 1.5, (n, 2)), np.zeros(n)])


PTS = _points()
XY = hullnav.project(CAM, POSE, PTS).xy


def _noisy_xy(pts=PTS, seed=1):
    return hullnav.project(CAM, POSE, pts).xy + np.random.default_rng(seed).normal(0, 0.3, (len(pts), 2))


# ---- every layout and byte order of the same data gives the same answer --------------------


def _layouts(a: np.ndarray):
    """The same values as: C order, Fortran order, strided view, negative strides, read-only,
    unaligned, big-endian, little-endian (explicit), float32-exact, list."""
    a = np.asarray(a, dtype=np.float64)
    out = {"c": a.copy(), "fortran": np.asfortranarray(a)}
    wide = np.zeros((a.shape[0], a.shape[1] * 2))
    wide[:, ::2] = a
    out["strided"] = wide[:, ::2]
    out["negative"] = a[::-1].copy()[::-1]
    ro = a.copy()
    ro.flags.writeable = False
    out["readonly"] = ro
    buf = np.zeros(a.size * 8 + 1, dtype=np.uint8)
    un = np.frombuffer(buf[1:].data, dtype=np.float64).reshape(a.shape)
    un[...] = a
    out["unaligned"] = un
    out["big-endian"] = a.astype(">f8")
    out["little-endian"] = a.astype("<f8")
    out["big-endian-fortran"] = np.asfortranarray(a.astype(">f8"))
    out["list"] = a.tolist()
    return out


def _same(f, data):
    ref = f(data["c"])
    for name, arr in data.items():
        got = f(arr)
        np.testing.assert_array_equal(np.asarray(got), np.asarray(ref), err_msg=name)


def test_layouts_convex_hull():
    xy = np.random.default_rng(0).normal(size=(300, 2))  # also the radix path (>= 512 below)
    _same(lambda a: hullnav.convex_hull(a), _layouts(xy))
    big = np.random.default_rng(1).normal(size=(600, 2))
    _same(lambda a: hullnav.convex_hull(a), _layouts(big))
    _same(lambda a: hullnav.convex_hull(a, "graham"), _layouts(xy))
    _same(lambda a: hullnav.convex_hull(a, "chan", k=5), _layouts(xy))


def test_layouts_big_endian_hull_is_right():
    # the reported silent wrong answer: '>f8' read as native bytes
    xy = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0], [0.5, 0.5]])
    assert hullnav.convex_hull(xy.astype(">f8")).tolist() == [0, 1, 2, 3]


def test_layouts_model_and_select():
    pts = _layouts(PTS)
    _same(lambda a: hullnav.project(CAM, POSE, a).xy, pts)
    _same(lambda a: hullnav.jacobian(CAM, POSE, a), pts)
    _same(lambda a: hullnav.dop(CAM, POSE, a).covariance, pts)
    _same(lambda a: hullnav.select(CAM, POSE, a, "exchange", k=6).indices, pts)
    _same(lambda a: hullnav.select(CAM, POSE, a, "hull").indices, pts)
    sig = np.linspace(0.5, 2.0, len(PTS))
    _same(lambda s: hullnav.dop(CAM, POSE, PTS, sigma_px=np.ravel(s)).covariance, _layouts(sig[:, None]))


def test_layouts_estimate_and_robust():
    xy = _noisy_xy()
    _same(lambda a: hullnav.estimate_pose(CAM, PTS, a).pose.position, _layouts(xy))
    _same(lambda a: hullnav.estimate_pose(CAM, a, xy).pose.position, _layouts(PTS))
    _same(lambda a: hullnav.reject_outliers(CAM, PTS, a).mask, _layouts(xy))


# ---- refused inputs ----------------------------------------------------------------------------

Z = PTS.astype(complex)
OBJ = np.array(PTS.tolist(), dtype=object)
BAD = [
    # complex data is refused, never truncated to its real part
    ("dop complex points", lambda: hullnav.dop(CAM, POSE, Z), "complex"),
    ("dop complex sigma", lambda: hullnav.dop(CAM, POSE, PTS, sigma_px=np.ones(len(PTS), complex)), "complex"),
    ("dop complex scalar sigma", lambda: hullnav.dop(CAM, POSE, PTS, sigma_px=1 + 0j), "sigma_px"),
    ("project complex", lambda: hullnav.project(CAM, POSE, Z), "complex"),
    ("jacobian complex", lambda: hullnav.jacobian(CAM, POSE, Z), "complex"),
    ("convex_hull complex", lambda: hullnav.convex_hull(XY.astype(complex)), "xy"),
    ("convex_hull object", lambda: hullnav.convex_hull(np.array(XY.tolist(), dtype=object)), "xy"),
    ("estimate complex xy", lambda: hullnav.estimate_pose(CAM, PTS, XY.astype(complex)), "complex"),
    ("estimate complex pts", lambda: hullnav.estimate_pose(CAM, Z, XY), "complex"),
    ("reject complex xy", lambda: hullnav.reject_outliers(CAM, PTS, XY.astype(complex)), "complex"),
    ("reject complex pts", lambda: hullnav.reject_outliers(CAM, Z, XY), "complex"),
    ("dop object points", lambda: hullnav.dop(CAM, POSE, OBJ), "points"),
    ("dop string points", lambda: hullnav.dop(CAM, POSE, [["a", "b", "c"]] * 6), "points"),
    ("dop bool points", lambda: hullnav.dop(CAM, POSE, PTS > 0), "points"),
    # sigma: the covariance sigma^2 G must be finite and non-zero
    ("dop sigma 1e300", lambda: hullnav.dop(CAM, POSE, PTS, sigma_px=1e300), "sigma_px"),
    ("dop sigma 1e-300", lambda: hullnav.dop(CAM, POSE, PTS, sigma_px=1e-300), "sigma_px"),
    ("dop sigma array 1e300", lambda: hullnav.dop(CAM, POSE, PTS, sigma_px=np.full(len(PTS), 1e300)), "sigma_px"),
    ("dop sigma array nan", lambda: hullnav.dop(CAM, POSE, PTS, sigma_px=np.full(len(PTS), np.nan)), "sigma_px"),
    ("estimate sigma 1e300", lambda: hullnav.estimate_pose(CAM, PTS, XY, sigma_px=1e300), "sigma_px"),
    ("select sigma 1e300", lambda: hullnav.select(CAM, POSE, PTS, "exchange", k=6, sigma_px=1e300), "sigma_px"),
    ("select complex", lambda: hullnav.select(CAM, POSE, Z, "exchange", k=6), "complex"),
    # every selection method refuses complex points
    *[
        (f"select {m} complex", (lambda m=m: hullnav.select(CAM, POSE, Z, m, k=6)), "complex")
        for m in hullnav.methods()
    ],
    # relaxation / certificate tolerances
    ("rel_tol -1", lambda: hullnav.select(CAM, POSE, PTS, "relaxation", k=6, rel_tol=-1), "rel_tol"),
    ("rel_tol nan", lambda: hullnav.select(CAM, POSE, PTS, "relaxation", k=6, rel_tol=float("nan")), "rel_tol"),
    ("rel_tol inf", lambda: hullnav.select(CAM, POSE, PTS, "relaxation", k=6, rel_tol=float("inf")), "rel_tol"),
    ("gap_tol -1", lambda: hullnav.select(CAM, POSE, PTS, "optimal", k=6, gap_tol=-1), "gap_tol"),
    ("gap_tol nan", lambda: hullnav.select(CAM, POSE, PTS, "optimal", k=6, gap_tol=float("nan")), "gap_tol"),
    (
        "max_subsets nan",
        lambda: hullnav.select(CAM, POSE, PTS, "brute-force", k=6, max_subsets=float("nan")),
        "max_subsets",
    ),
    ("max_subsets -1", lambda: hullnav.select(CAM, POSE, PTS, "brute-force", k=6, max_subsets=-1), "max_subsets"),
    # select argument types
    ("method list", lambda: hullnav.select(CAM, POSE, PTS, method=["hull"]), "method"),
    ("method none", lambda: hullnav.select(CAM, POSE, PTS, method=None), "method"),
    ("bogus option", lambda: hullnav.select(CAM, POSE, PTS, "hull", bogus=1), "bogus"),
    # max-area's quadratic workspace is bounded before anything is allocated (15 000 points: 3.6 GB)
    ("max-area 15000 points", lambda: hullnav.select(CAM, POSE, _points(15000), "max-area"), "max-area"),
    ("max-area k*m too big", lambda: hullnav.select(CAM, POSE, _points(15000), "max-area", k=5000), "smaller k"),
    ("seed -1", lambda: hullnav.select(CAM, POSE, PTS, "random", k=6, seed=-1), "seed"),
    ("seed str", lambda: hullnav.select(CAM, POSE, PTS, "random", k=6, seed="abc"), "seed"),
    ("seed float", lambda: hullnav.select(CAM, POSE, PTS, "random", k=6, seed=1.5), "seed"),
    ("seed 2**64", lambda: hullnav.select(CAM, POSE, PTS, "random", k=6, seed=2**64), "seed"),
    ("threads 2**40", lambda: hullnav.select(CAM, POSE, PTS, "brute-force", k=6, threads=2**40), "threads"),
    ("k str", lambda: hullnav.select(CAM, POSE, PTS, "exchange", k="6"), "k"),
    ("k huge", lambda: hullnav.select(CAM, POSE, PTS, "exchange", k=2**70), "k"),
    # camera construction
    ("from_sensor str pixel", lambda: hullnav.Camera.from_sensor(3.8, "x", 1280, 768), "pixel"),
    ("from_sensor None pixel", lambda: hullnav.Camera.from_sensor(3.8, None, 1280, 768), "pixel"),
    ("from_sensor str focal", lambda: hullnav.Camera.from_sensor("a", 8.9, 1280, 768), "Camera"),
    ("Camera str", lambda: hullnav.Camera("abc"), "Camera"),
    # estimate_pose
    (
        "estimate max_iterations 2**40",
        lambda: hullnav.estimate_pose(CAM, PTS, XY, max_iterations=2**40),
        "max_iterations",
    ),
    ("estimate max_iterations 0", lambda: hullnav.estimate_pose(CAM, PTS, XY, max_iterations=0), "max_iterations"),
    (
        "estimate max_iterations bool",
        lambda: hullnav.estimate_pose(CAM, PTS, XY, max_iterations=True),
        "max_iterations",
    ),
    # reject_outliers
    ("reject refine -1", lambda: hullnav.reject_outliers(CAM, PTS, XY, refine=-1), "refine"),
    ("reject refine 0.5", lambda: hullnav.reject_outliers(CAM, PTS, XY, refine=0.5), "refine"),
    ("reject threshold str", lambda: hullnav.reject_outliers(CAM, PTS, XY, threshold_px="3"), "threshold_px"),
    ("reject confidence str", lambda: hullnav.reject_outliers(CAM, PTS, XY, confidence="0.9"), "confidence"),
    ("reject batch 1e7", lambda: hullnav.reject_outliers(CAM, PTS, XY, batch=10**7), "batch"),
    (
        "reject max_iterations 2**40",
        lambda: hullnav.reject_outliers(CAM, PTS, XY, max_iterations=2**40),
        "max_iterations",
    ),
    ("reject seed -1", lambda: hullnav.reject_outliers(CAM, PTS, XY, seed=-1), "seed"),
    ("reject seed str", lambda: hullnav.reject_outliers(CAM, PTS, XY, seed="abc"), "seed"),
]


@pytest.mark.parametrize("name,call,fragment", BAD, ids=[b[0] for b in BAD])
def test_refused(name, call, fragment):
    with _no_warning():
        with pytest.raises(HullnavError) as ei:
            call()
    assert isinstance(ei.value, ValueError)
    assert fragment.lower() in str(ei.value).lower(), str(ei.value)


class _no_warning:
    """No ComplexWarning (or any other warning) on the way to the error."""

    def __enter__(self):
        import warnings

        self._cm = warnings.catch_warnings()
        self._cm.__enter__()
        warnings.simplefilter("error")

    def __exit__(self, *exc):
        return self._cm.__exit__(*exc)


def test_reject_refine_zero_gives_finite_rms():
    # refine=0 means "no refinement": a defined answer, never rms nan
    xy = _noisy_xy()
    r = hullnav.reject_outliers(CAM, PTS, xy, refine=0)
    assert np.isfinite(r.rms_px)


def test_sigma_limits_still_accept_ordinary_values():
    for s in (1e-6, 0.1, 1.0, 1e6):
        d = hullnav.dop(CAM, POSE, PTS, sigma_px=s)
        assert np.all(np.isfinite(d.covariance)) and np.any(d.covariance != 0)


def test_errors_are_invalid_input():
    with pytest.raises(InvalidInputError):
        hullnav.dop(CAM, POSE, Z)


def test_max_area_with_a_small_k_on_many_points_still_works():
    pts = _points(15000)
    s = hullnav.select(CAM, POSE, pts, "max-area", k=6)
    assert len(s.indices) == 6 and np.isfinite(s.pdop)


@pytest.mark.parametrize(
    "method,kw",
    [
        ("greedy", {}),
        ("greedy", {"direction": "forward"}),
        ("relaxation", {}),
        ("max-area", {"k": 300}),
        ("exchange", {}),
        ("optimal", {}),
    ],
)
def test_time_limit_always_returns_a_complete_selection(method, kw):
    """Found by the C++ fuzzer (tests/test_fuzz.py): a time limit that stopped greedy, relaxation or
    max-area's greedy growth gave status 'time_limit' with an empty selection and PDOP 0 -- a
    silently wrong answer.  A stopped method now returns its complete k-subset, like exchange."""
    pts = _points(400, seed=5)
    kw = {"k": 10, **kw}
    s = hullnav.select(CAM, POSE, pts, method, time_limit=1e-6, **kw)
    assert s.status in ("time_limit", "ok")
    assert len(s.indices) == kw["k"] and len(set(s.indices.tolist())) == kw["k"]
    assert np.isfinite(s.pdop) and s.pdop > 0
    ref = hullnav.dop(CAM, POSE, pts, subset=s.indices)
    assert s.pdop == pytest.approx(ref.pdop, rel=1e-9)


def test_brute_force_stopped_before_any_subset_is_an_error_not_an_empty_result():
    """Found by the C++ fuzzer (tests/test_fuzz.py, input 4872): brute force stopped by its time limit
    before it met a k-subset that gives a pose evaluated its unfilled index buffer (a crash in C++,
    an empty 'time_limit' result from Python).  Now a clear error; without the limit it succeeds."""
    pose = hullnav.Pose.from_euler([0, 0, 10.0], [10, 5, 3], degrees=True)
    line = np.c_[np.linspace(-0.4, 0.4, 40), np.zeros(40), np.zeros(40)]  # every 4 of these: singular
    rng = np.random.default_rng(0)
    pts = np.r_[line, np.c_[rng.uniform(-0.4, 0.4, (4, 2)), np.zeros(4)]]
    with pytest.raises(hullnav.HullnavError, match="ran out before any k-subset"):
        hullnav.select(CAM, pose, pts, "brute-force", 4, time_limit=1e-6)
    s = hullnav.select(CAM, pose, pts, "brute-force", 4)
    assert s.k == 4 and s.status == "ok" and s.pdop > 0
