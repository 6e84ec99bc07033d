"""One selection engine: a compiled C++ program calling hullnav::select (engine.hpp, on-board flags,
no Python) and hullnav.select return the same indices and values for every method, on 1 200 random
instances (planar and non-planar targets, every criterion, per-point sigma, points off the image,
measured image coordinates, hull tolerances hull_tol_px > 0 in about 30 % of the calls, per-point
2 x 2 image covariances point_cov in about 25 % of the calls without per-point sigma), with no
heap allocation on the C++ path and a capacity error (never an overrun) for a workspace one element
short."""

from __future__ import annotations

import math

import numpy as np
import pytest

import hullnav
from cpp_build import ROOT, have_compiler, program_fixture, run

pytestmark = pytest.mark.skipif(not have_compiler(), reason="no C++ compiler")

METHODS = ["hull", "chan", "max-area", "greedy", "exchange", "relaxation", "optimal", "brute-force", "random", "all"]
CRITERIA = ["pdop", "adop", "gdop", "logdet"]
STARTS = ["auto", "hull", "forward", "backward"]
N_CASES = 1200
#: under the sanitizers a brute-force call enumerates at most this many subsets (see sanitizer_cases)
SAN_MAX_SUBSETS = 20_000


def instances():
    """Deterministic random selection calls covering the engine's branches."""
    out = []
    for c in range(N_CASES):
        rng = np.random.default_rng([c, 10])
        method = METHODS[c % len(METHODS)]
        n = int(rng.integers(5, 26))
        planar = rng.random() < 0.6
        pts = np.c_[rng.uniform(-0.5, 0.5, (n, 2)), np.zeros(n) if planar else rng.uniform(-0.3, 0.3, n)]
        if rng.random() < 0.08:  # degenerate layouts: one or two lines
            u = rng.uniform(-0.5, 0.5, n)
            lines = 1 + int(rng.random() < 0.5)
            pts[:, 0] = u
            pts[:, 1] = np.where(np.arange(n) % lines == 0, 0.3 * u, -0.7 * u + 0.1)
        close = rng.random() < 0.25  # close range: some points off the image
        tz = rng.uniform(1.2, 2.5) if close else rng.uniform(4.0, 25.0)
        pose = hullnav.Pose.from_euler(
            [rng.uniform(-1, 1), rng.uniform(-1, 1), tz], rng.uniform(-40, 40, 3), degrees=True
        )
        crit = CRITERIA[int(rng.integers(4))]
        need = 4 if planar else 6
        if method == "brute-force":
            k = int(rng.integers(need, max(need, min(n, need + 3)) + 1))
        elif rng.random() < 0.4:
            k = None
        else:
            k = int(rng.integers(need - 1, n + 2))  # includes refused values on both sides
        sigma = rng.uniform(0.2, 2.0, n) if rng.random() < 0.3 else None
        image = None
        if rng.random() < 0.12 and method not in ("brute-force",):
            xy = hullnav.project(hullnav.Camera.paper(), pose, pts).xy
            image = np.where(np.isfinite(xy), xy + rng.normal(0, 0.5, xy.shape), 0.0)
        out.append(
            dict(
                pose=pose,
                pts=pts,
                method=method,
                k=k,
                crit=crit,
                sigma=sigma,
                image=image,
                attitude="euler" if rng.random() < 0.85 else "rotvec",
                certify=bool(rng.random() < 0.3),
                seed=int(rng.integers(2**63)),
                start=STARTS[int(rng.integers(4))] if rng.random() < 0.3 else "auto",
                both_below=int(rng.integers(0, 60)),
                direction="forward" if rng.random() < 0.3 else "backward",
                hull_tol=hull_tol(c),
                cov=point_cov(c, n) if sigma is None else None,
            )
        )
    return out


def sanitizer_cases(cases):
    """The calls of the sanitizer run: a quarter of them (about 10x slower there), every method still
    covered, the first N_CASES // 4 calls except the brute-force ones that enumerate more than
    SAN_MAX_SUBSETS subsets (C(n, k) up to 2 million: the same loop as 20 000 subsets, no other code
    path, but 20 s of CPU apiece under the sanitizers, 3/4 of that run's time).  The plain run checks
    all N_CASES calls, the big enumerations included."""
    keep = [c for c in cases if c["method"] != "brute-force" or math.comb(len(c["pts"]), c["k"]) <= SAN_MAX_SUBSETS]
    return keep[: N_CASES // 4]


def point_cov(c: int, n: int):
    """point_cov for call c: None in about 75 % of the calls, else n anisotropic, correlated SPD
    covariances (principal sigmas 0.1-3 px, random orientations).  Its own stream (the other fields
    of every call are unchanged)."""
    rng = np.random.default_rng([c, 12])
    if rng.random() < 0.75:
        return None
    s = rng.uniform(0.1, 3.0, (n, 2))
    a = rng.uniform(0, np.pi, n)
    R = np.stack([np.c_[np.cos(a), -np.sin(a)], np.c_[np.sin(a), np.cos(a)]], axis=1)
    return np.einsum("nij,nj,nkj->nik", R, s**2, R)


def hull_tol(c: int) -> float:
    """hull_tol_px for call c: 0 (the strict hull) in about 70 % of the calls, else a tolerance from
    1e-9 px (rounding only) to 10 px (which drops true vertices too).  Its own stream, so the other
    fields of every call are unchanged."""
    rng = np.random.default_rng([c, 11])
    if rng.random() < 0.7:
        return 0.0
    return float([1e-9, 1e-6, 0.3, 1.0, 3.0, 10.0][int(rng.integers(6))])


def text(cases) -> str:
    cam = hullnav.Camera.paper()
    lines = [str(len(cases))]
    for c in cases:
        p = c["pose"]
        e = p.euler_rad
        lines.append(" ".join(repr(float(v)) for v in (cam.fx, cam.fy, cam.cx, cam.cy, cam.width, cam.height)))
        lines.append(
            " ".join(repr(float(v)) for v in (*np.asarray(p.rotation).ravel(), *p.position))
            + (" 1 " + " ".join(repr(float(v)) for v in e) if e is not None else " 0 0 0 0")
        )
        lines.append(
            " ".join(
                str(v)
                for v in (
                    len(c["pts"]),
                    METHODS.index(c["method"]),
                    0 if c["k"] is None else (c["k"] if c["k"] > 0 else 1),
                    CRITERIA.index(c["crit"]),
                    0 if c["attitude"] == "euler" else 1,
                    int(c["certify"]),
                    c["seed"],
                    STARTS.index(c["start"]),
                    c["both_below"],
                    1 if c["direction"] == "forward" else -1,
                    int(c["sigma"] is not None),
                    int(c["image"] is not None),
                )
            )
            + " "
            + repr(c["hull_tol"])
            + " "
            + str(int(c["cov"] is not None))
        )
        for i, q in enumerate(c["pts"]):
            row = [repr(float(v)) for v in q]
            if c["sigma"] is not None:
                row.append(repr(float(c["sigma"][i])))
            if c["image"] is not None:
                row += [repr(float(v)) for v in c["image"][i]]
            if c["cov"] is not None:
                row += [repr(float(v)) for v in c["cov"][i].ravel()]
            lines.append(" ".join(row))
    return "\n".join(lines) + "\n"


def python_select(c):
    kw = dict(
        sigma_px=1.0 if c["sigma"] is None else c["sigma"],
        attitude=c["attitude"],
        certify=c["certify"],
        seed=c["seed"],
        start=c["start"],
        both_below=c["both_below"],
        direction=c["direction"],
        threads=1,
        hull_tol_px=c["hull_tol"],
    )
    if c["cov"] is not None:
        kw["point_cov"] = c["cov"]
    cam = hullnav.Camera.paper()
    if c["image"] is not None:
        return hullnav.select_from_image(
            cam, c["pts"], c["image"], c["method"], c["k"], c["crit"], pose=c["pose"], **kw
        )
    return hullnav.select(cam, c["pose"], c["pts"], c["method"], c["k"], c["crit"], **kw)


exe = program_fixture(ROOT / "tests" / "cpp" / "test_engine.cpp")


def test_cpp_engine_and_python_select_agree(exe):
    cases = sanitizer_cases(instances()) if exe.name.endswith("_san") else instances()
    out = run(exe, input=text(cases)).splitlines()
    assert len(out) == len(cases)
    n_ok = n_err = n_tol = n_tol_changed = n_cov = 0
    per_method = dict.fromkeys(METHODS, 0)
    for c, line in zip(cases, out):
        f = line.split()
        status, allocs = int(f[0]), int(f[10])
        assert allocs == 0, f"the engine allocated on the heap ({c['method']})"
        assert status != 7, f"select_workspace_size() was too small for {c['method']}: {line}"
        try:
            s = python_select(c)
        except hullnav.HullnavError as exc:
            assert status not in (0, 8), f"{c['method']}: Python raised {exc!r}, C++ returned a selection: {line}"
            n_err += 1
            continue
        assert status in (0, 8), f"{c['method']}: C++ status {status}, Python returned {s}"
        idx = [int(v) for v in f[11:]]
        assert idx == s.indices.tolist(), (c["method"], idx, s.indices.tolist())
        for j, name in ((3, "value"), (4, "pdop"), (5, "adop"), (6, "gdop")):
            a, b = float(f[j]), getattr(s, name)
            assert a == pytest.approx(b, rel=1e-12, abs=1e-300), (c["method"], name, a, b)
        assert bool(int(f[7])) == (s.lower_bound is not None)
        if s.lower_bound is not None and math.isfinite(s.lower_bound):
            assert float(f[8]) == pytest.approx(s.lower_bound, rel=1e-12, abs=1e-300)
        n_ok += 1
        n_cov += c["cov"] is not None
        per_method[c["method"]] += 1
        if c["hull_tol"] > 0:
            n_tol += 1
            if c["method"] in ("hull", "chan", "max-area") and c["hull_tol"] >= 0.3:  # not a no-op
                strict = python_select(dict(c, hull_tol=0.0))
                n_tol_changed += strict.indices.tolist() != s.indices.tolist()
    # the instances exercise every method, and refusals as well as selections
    full = len(cases) == N_CASES
    assert n_ok >= (900 if full else 200) and n_err >= (20 if full else 5), (n_ok, n_err)
    assert min(per_method.values()) >= (60 if full else 15), per_method
    assert n_tol >= (200 if full else 50) and n_tol_changed >= (8 if full else 1), (n_tol, n_tol_changed)
    assert n_cov >= (150 if full else 30), n_cov  # selections with per-point covariances (C++ = Python)
