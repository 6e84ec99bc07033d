"""The hull headers compile alone in the on-board profile (-fno-exceptions -Werror, no Python),
make no heap allocation, agree with the extension, and run clean under ASan/UBSan."""

from __future__ import annotations

import numpy as np
import pytest

import hullnav
from cpp_build import ROOT, have_compiler, program_fixture, run

pytestmark = pytest.mark.skipif(not have_compiler(), reason="no C++ compiler")
SRC = ROOT / "tests" / "cpp" / "test_hull.cpp"


def point_sets():
    rng = np.random.default_rng([3, 1])
    sets = [
        (np.zeros((0, 2)), 3),
        (np.array([[1.0, 2.0]]), 2),
        (np.array([[1.0, 2.0], [1.0, 2.0]]), 2),
        (np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0], [0.5, 0.5]]), 5),
        (np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0.5], [0.5, 0]], float), 2),
        (rng.random((37, 2)), 4),
        (rng.normal(size=(300, 2)), 7),
        (rng.integers(0, 4, (80, 2)).astype(float), 3),
        (
            np.c_[
                np.cos(np.linspace(0, 2 * np.pi, 100, endpoint=False)),
                np.sin(np.linspace(0, 2 * np.pi, 100, endpoint=False)),
            ],
            9,
        ),
        # >= 512 points in convex position with x ties: the radix-sort path
        (
            np.c_[
                np.round(np.cos(np.linspace(0, 2 * np.pi, 1500, endpoint=False)), 2),
                np.sin(np.linspace(0, 2 * np.pi, 1500, endpoint=False)),
            ],
            11,
        ),
    ]
    return sets


def text(sets):
    lines = [str(len(sets))]
    for xy, k in sets:
        lines.append(f"{len(xy)} {k}")
        lines += [f"{x!r} {y!r}" for x, y in xy.tolist()]
    return "\n".join(lines) + "\n"


def _check(exe):
    sets = point_sets()
    out = run(exe, input=text(sets)).splitlines()
    pos = 0
    for xy, k in sets:
        head = out[pos].split()
        assert head[0] == "set"
        assert head[1:5] == ["0", "0", "0", "0"]
        assert head[5] == ("7" if len(xy) > 1 else head[5])  # Status::capacity for a short workspace
        assert head[6] == "0", "the hull path allocated on the heap"
        got = {}
        for line in out[pos + 1 : pos + 5]:
            name, *idx = line.split()
            got[name] = np.array([int(v) for v in idx], dtype=np.int64)
        pos += 5
        ref = hullnav.convex_hull(xy)
        for name in ("monotone", "graham", "chan"):
            np.testing.assert_array_equal(got[name], ref, err_msg=name)
        np.testing.assert_array_equal(got["chan_k"], hullnav.convex_hull(xy, "chan", k=k))
    assert out[pos].split() == ["orient", "0", "-1", "1", "1", "0"]


exe = program_fixture(SRC)


def test_hull_headers_alone_match_python(exe):
    _check(exe)
