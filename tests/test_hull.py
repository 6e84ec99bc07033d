"""Convex hull: exact properties against a brute-force reference in exact rational arithmetic,
every degenerate case, agreement of all algorithms, the paper's k-capped wrap, and the exact
orientation predicate."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
from hullnav._core import orient2d, orient2d_exact
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import hullnav
from hullnav import InvalidInputError, convex_hull

METHODS = ("monotone", "graham", "chan")


# ---- exact reference -------------------------------------------------------------------------


def orient_exact(a, b, c) -> int:
    ax, ay, bx, by, cx, cy = (Fraction(float(v)) for v in (*a, *b, *c))
    d = (ax - cx) * (by - cy) - (ay - cy) * (bx - cx)
    return (d > 0) - (d < 0)


def reference_vertices(xy) -> set[int]:
    """Brute force: the extreme points, as their smallest index. A distinct point is not extreme
    iff it lies inside or on a non-degenerate triangle of other points, or on a segment between
    two of them (exact rational arithmetic; O(n^4), fine for the small sets used here)."""
    pts = [tuple(map(float, p)) for p in xy]
    first = {}
    for i, p in enumerate(pts):
        first.setdefault(p, i)
    uniq = list(first)
    if len(uniq) <= 2:
        return set(first.values())
    out = set()
    for p in uniq:
        others = [q for q in uniq if q != p]
        inside = False
        m = len(others)
        for a in range(m):
            if inside:
                break
            for b in range(a + 1, m):
                A, B = others[a], others[b]
                if (
                    orient_exact(A, B, p) == 0
                    and min(A[0], B[0]) <= p[0] <= max(A[0], B[0])
                    and min(A[1], B[1]) <= p[1] <= max(A[1], B[1])
                ):
                    inside = True
                    break
                for c in range(b + 1, m):
                    C = others[c]
                    o1, o2, o3 = orient_exact(A, B, p), orient_exact(B, C, p), orient_exact(C, A, p)
                    if (o1 >= 0 and o2 >= 0 and o3 >= 0) or (o1 <= 0 and o2 <= 0 and o3 <= 0):
                        if orient_exact(A, B, C) != 0:
                            inside = True
                            break
                if inside:
                    break
        if not inside:
            out.add(first[p])
    return out


def check_hull(xy, h):
    """Exact checks of one answer: vertices are distinct, smallest-index representatives, start
    at the lowest-x (then lowest-y) point, turn strictly CCW, and contain every point."""
    xy = np.asarray(xy, dtype=float)
    h = np.asarray(h)
    assert h.dtype == np.int64
    n = len(xy)
    if n == 0:
        assert len(h) == 0
        return
    pts = [tuple(p) for p in xy.tolist()]
    first = {}
    for i, p in enumerate(pts):
        first.setdefault(p, i)
    assert len(set(h.tolist())) == len(h)
    for i in h:
        assert first[pts[i]] == i, "a coincident point must be reported as its smallest index"
    start = min(first, key=lambda p: (p[0], p[1]))
    assert pts[h[0]] == start
    V = [pts[i] for i in h]
    H = len(V)
    if len(first) == 1:
        assert H == 1
        return
    if H == 2:  # all collinear: the two extreme ends, everything on the segment
        a, b = V
        for p in first:
            assert orient_exact(a, b, p) == 0
            assert min(a[0], b[0]) <= p[0] <= max(a[0], b[0]) and min(a[1], b[1]) <= p[1] <= max(a[1], b[1])
        return
    assert H >= 3
    for j in range(H):
        assert orient_exact(V[j - 1], V[j], V[(j + 1) % H]) > 0, "vertices must turn strictly CCW"
    for p in first:
        for j in range(H):
            assert orient_exact(V[j], V[(j + 1) % H], p) >= 0, "a point lies outside the hull"


# ---- strategies --------------------------------------------------------------------------------

small_grid = st.integers(-3, 3).map(float)
any_float = st.floats(allow_nan=False, allow_infinity=False, width=64)
moderate = st.floats(-1e6, 1e6, allow_nan=False, allow_infinity=False)
near = st.sampled_from([0.5, 0.5 + 2.0**-53, 0.5 - 2.0**-54, 12.0, 24.0, 24.0 + 2.0**-48, 1.0, 1.0 + 2.0**-52])


def point_sets(elem, max_size=24):
    return st.lists(st.tuples(elem, elem), min_size=0, max_size=max_size).map(
        lambda v: np.array(v, dtype=float).reshape(-1, 2)
    )


all_sets = st.one_of(point_sets(small_grid), point_sets(moderate), point_sets(near), point_sets(any_float, 12))
PROP = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@PROP
@given(all_sets)
def test_properties_and_agreement(xy):
    h = convex_hull(xy)
    check_hull(xy, h)
    for m in ("graham", "chan"):
        np.testing.assert_array_equal(convex_hull(xy, m), h, err_msg=m)
    # A cap that is not reached changes nothing.
    np.testing.assert_array_equal(convex_hull(xy, "chan", k=max(len(h), 1)), h)
    np.testing.assert_array_equal(convex_hull(xy, "chan", k=len(xy) + 5), h)


@settings(max_examples=60, deadline=None)
@given(st.one_of(point_sets(small_grid, 12), point_sets(near, 12), point_sets(moderate, 10)))
def test_matches_brute_force(xy):
    assert set(convex_hull(xy).tolist()) == reference_vertices(xy)


@PROP
@given(all_sets, st.integers(1, 30))
def test_capped_wrap_is_the_papers(xy, k):
    """With a cap the answer is the first k vertices of the clockwise wrap from the start vertex,
    listed counter-clockwise: hull[0] followed by the last k - 1 vertices of the full hull."""
    h = convex_hull(xy)
    got = convex_hull(xy, "chan", k=k)
    if k >= len(h):
        np.testing.assert_array_equal(got, h)
    else:
        np.testing.assert_array_equal(got, np.r_[h[:1], h[len(h) - k + 1 :]])


@settings(max_examples=80, deadline=None)
@given(
    st.integers(20, 600),
    st.floats(1e-3, 1e3),
    st.floats(-1e3, 1e3),
    st.integers(0, 3),
    st.integers(0, 2**32 - 1),
    st.integers(1, 40),
)
def test_chan_with_large_group_hulls(n, r, c, dup, seed, k):
    """Points near a circle make every group hull large, so Chan's O(log m) tangent search (and
    its fallbacks on ties and coincident points) is exercised; all algorithms must agree."""
    rng = np.random.default_rng([seed, 11])
    t = rng.uniform(0, 2 * np.pi, n)
    xy = np.c_[c + r * np.cos(t), c + r * np.sin(t)]
    if dup:  # coincident copies and points pulled inside
        xy = np.r_[xy, xy[rng.integers(0, n, n // (2 * dup))], 0.5 * xy[: n // 3] + 0.5 * c]
    xy = xy[rng.permutation(len(xy))]
    h = convex_hull(xy)
    np.testing.assert_array_equal(convex_hull(xy, "chan"), h)
    np.testing.assert_array_equal(convex_hull(xy, "graham"), h)
    got = convex_hull(xy, "chan", k=k)
    np.testing.assert_array_equal(got, h if k >= len(h) else np.r_[h[:1], h[len(h) - k + 1 :]])


@PROP
@given(point_sets(moderate, 40), st.randoms(use_true_random=False))
def test_order_of_input_does_not_change_the_hull(xy, rnd):
    perm = list(range(len(xy)))
    rnd.shuffle(perm)
    perm = np.array(perm, dtype=np.int64)
    a = set(convex_hull(xy).tolist())
    b = convex_hull(xy[perm])
    # Same geometric vertex set (indices map through the permutation, up to coincident copies).
    assert {tuple(xy[i]) for i in a} == {tuple(xy[perm[j]]) for j in b.tolist()}


@settings(max_examples=300, deadline=None)
@given(st.tuples(*[st.one_of(any_float, near, small_grid)] * 6))
def test_orient2d_exact_sign(v):
    ref = orient_exact(v[0:2], v[2:4], v[4:6])
    assert orient2d(*v) == ref
    assert orient2d_exact(*v) == ref


# ---- degenerate cases ----------------------------------------------------------------------


@pytest.mark.parametrize("method", METHODS)
def test_degenerate_cases(method):
    f = lambda xy: convex_hull(np.asarray(xy, dtype=float).reshape(-1, 2), method).tolist()  # noqa: E731
    assert f([]) == []
    assert f([[3, 4]]) == [0]
    assert f([[3, 4], [1, 2]]) == [1, 0]
    assert f([[3, 4], [3, 4]]) == [0]
    assert f([[3, 4]] * 5 + [[1, 1]] + [[3, 4]]) == [5, 0]
    assert f([[0, 0]] * 7) == [0]
    assert f([[2, 2], [0, 0], [1, 1], [3, 3], [3, 3]]) == [1, 3]  # collinear: the ends
    assert f([[0, 5], [0, 1], [0, 3]]) == [1, 0]  # vertical line
    assert f([[0, 0], [2, 0], [2, 2], [0, 2], [1, 0], [2, 1], [1, 2], [0, 1], [1, 1]]) == [0, 1, 2, 3]
    assert f([[1, 1], [0, 0], [2, 0], [0, 0], [2, 0], [1, 3]]) == [1, 2, 5]  # duplicates: smallest index
    assert f([[-0.0, 0.0], [0.0, -0.0], [1, 0], [0, 1]]) == [0, 2, 3]  # -0.0 == 0.0
    # Huge and tiny coordinates: exact predicates, no overflow trouble.
    assert f([[-1e308, -1e308], [1e308, -1e308], [0, 1e308], [0, -1e308]]) == [0, 1, 2]
    assert f([[0, 0], [5e-324, 0], [0, 5e-324], [5e-324, 5e-324]]) == [0, 1, 3, 2]


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("n", [3, 100])
def test_non_finite_is_an_error(bad, method, n):
    xy = np.random.default_rng(0).random((n, 2))
    xy[n // 2, 1] = bad
    with pytest.raises(InvalidInputError, match="finite"):
        convex_hull(xy, method)


@pytest.mark.parametrize(
    "bad", [np.zeros((3, 3)), np.zeros(4), np.zeros((2, 2, 2)), [[1, 2], [3]], "abc", None, np.array([[1 + 1j, 2]])]
)
def test_bad_input_is_an_error(bad):
    with pytest.raises(InvalidInputError):
        convex_hull(bad)


@pytest.mark.parametrize(
    "kw",
    [
        dict(method="quick"),
        dict(method=None),
        dict(k=3),
        dict(method="graham", k=3),
        dict(method="chan", k=0),
        dict(method="chan", k=-2),
        dict(method="chan", k=2.5),
        dict(method="chan", k=True),
    ],
)
def test_bad_options_are_errors(kw):
    with pytest.raises(InvalidInputError):
        convex_hull(np.random.default_rng(0).random((10, 2)), **kw)


def test_input_kinds():
    xy = np.random.default_rng(1).random((50, 2))
    h = convex_hull(xy)
    np.testing.assert_array_equal(convex_hull(xy.tolist()), h)
    np.testing.assert_array_equal(convex_hull(np.asfortranarray(xy)), h)
    big = np.zeros((50, 4))
    big[:, ::2] = xy
    np.testing.assert_array_equal(convex_hull(big[:, ::2]), h)  # strided view, no copy
    np.testing.assert_array_equal(
        convex_hull((xy * 100).astype(np.int32)), convex_hull((xy * 100).astype(np.int32).astype(float))
    )
    assert convex_hull(xy, "chan", k=np.int64(3)).tolist() == convex_hull(xy, "chan", k=3).tolist()
    r = convex_hull(xy)
    assert r.flags.writeable and r.flags.c_contiguous and r.dtype == np.int64


# ---- structured inputs ---------------------------------------------------------------------


@pytest.mark.parametrize("method", METHODS)
def test_grid(method):
    g = np.array([(x, y) for x in range(-5, 6) for y in range(-4, 5)], dtype=float)
    rng = np.random.default_rng(2)
    g = g[rng.permutation(len(g))]
    h = convex_hull(g, method)
    assert {tuple(g[i]) for i in h} == {(-5, -4), (5, -4), (5, 4), (-5, 4)}
    check_hull(g, h)


@pytest.mark.parametrize("n", [3, 17, 360, 1000])
def test_circle_points(n):
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    xy = np.c_[np.cos(t), np.sin(t)] * 3.0 + [1.0, -2.0]
    h = convex_hull(xy)
    if n <= 100:
        check_hull(xy, h)
    for m in ("graham", "chan"):
        np.testing.assert_array_equal(convex_hull(xy, m), h)
    # Rounded circle points are not all exactly in convex position; most are.
    assert len(h) >= 0.9 * n
    # Integer points on a circle of radius 5 are exactly convex: all 12 are vertices.
    c = np.array(
        [(3, 4), (4, 3), (5, 0), (4, -3), (3, -4), (0, -5), (-3, -4), (-4, -3), (-5, 0), (-4, 3), (-3, 4), (0, 5)],
        float,
    )
    assert len(convex_hull(c)) == 12


@pytest.mark.parametrize("method", METHODS)
def test_near_collinear_perturbations(method):
    """Points on a line, some moved by one ulp: the exact hull is decided by those ulps."""
    x = np.linspace(0.1, 7.3, 41)
    y = 0.3 * x + 0.1
    xy = np.c_[x, y]
    rng = np.random.default_rng(5)
    for _trial in range(20):
        p = xy.copy()
        idx = rng.choice(len(p), size=rng.integers(1, 6), replace=False)
        p[idx, 1] = np.nextafter(p[idx, 1], rng.choice([-np.inf, np.inf], size=len(idx)))
        h = convex_hull(p, method)
        check_hull(p, h)
        np.testing.assert_array_equal(h, convex_hull(p))


def test_million_random_points():
    rng = np.random.default_rng([1, 0, 6])
    xy = rng.normal(size=(1_000_000, 2))
    h = convex_hull(xy)
    np.testing.assert_array_equal(convex_hull(xy, "chan"), h)
    from scipy.spatial import ConvexHull

    assert set(h.tolist()) == set(ConvexHull(xy).vertices.tolist())
    # Every point is inside (vectorised exact check on the hull edges would be slow; use the
    # float test with a margin and exact checks for the few close calls).
    V = xy[h]
    E = np.roll(V, -1, axis=0) - V
    for j in range(len(V)):
        d = E[j, 0] * (xy[:, 1] - V[j, 1]) - E[j, 1] * (xy[:, 0] - V[j, 0])
        close = np.flatnonzero(d < 1e-9)
        for i in close:
            assert orient_exact(V[j], V[(j + 1) % len(V)], xy[i]) >= 0


def test_package_exports():
    assert hullnav.convex_hull is convex_hull
    assert "convex_hull" in hullnav.__all__


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_radix_sort_path_with_ties(seed):
    """>= 512 surviving points take the radix-sorted monotone chain: x ties (x rounded to a coarse
    grid), exact duplicates and -0.0 / +0.0 must give the same hull as Graham's angle sort."""
    rng = np.random.default_rng(seed)
    n = 3000
    t = rng.uniform(0, 2 * np.pi, n)
    xy = np.c_[np.round(np.cos(t), 2), np.sin(t)]
    xy = np.r_[xy, xy[:50], [[-0.0, 1.0], [0.0, 1.0], [0.0, -1.0], [-0.0, -1.0]]]
    rng.shuffle(xy)
    h = convex_hull(xy)
    np.testing.assert_array_equal(h, convex_hull(xy, "graham"))
    assert len(set(map(tuple, xy[h]))) == len(h)  # coincident points reported once
    for i in h:  # ... as the smallest index
        same = np.flatnonzero((xy[:, 0] == xy[i, 0]) & (xy[:, 1] == xy[i, 1]))
        assert i == same.min()
    check_hull(xy[:200], convex_hull(xy[:200]))
