"""Brute force and optimal(gap_tol=0) against an independent exhaustive NumPy reference on 1 000+
instances across the scenario families of issue #11 (n <= 24, small k)."""

from __future__ import annotations

import itertools
import math
import sys
from pathlib import Path

import numpy as np

import hullnav

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
from select_families import FAMILIES  # noqa: E402

CRITS = ("pdop", "adop", "gdop", "logdet")


def reference_best(H, w, k, crit):
    """min over all k-subsets of the criterion, by batched NumPy inverses (no rank-2 updates)."""
    n = len(H)
    U = H if w is None else H * np.sqrt(w)[:, None, None]
    info = np.einsum("nri,nrj->nij", U, U)  # (n, 6, 6)
    sub = np.fromiter(itertools.chain.from_iterable(itertools.combinations(range(n), k)), np.intp).reshape(-1, k)
    A = info[sub[:, 0]].copy()
    for j in range(1, k):  # (subsets, 6, 6), one column at a time
        A += info[sub[:, j]]
    sign, ld = np.linalg.slogdet(A)
    ok = (sign > 0) & (ld - 6 * np.log(np.abs(A).max(axis=(1, 2))) > -30 * np.log(10))
    vals = np.full(len(sub), np.inf)
    if crit == "logdet":
        vals[ok] = -ld[ok]
    else:
        G = np.linalg.inv(A[ok])
        d = np.einsum("sii->si", G)
        blk = {"pdop": slice(0, 3), "adop": slice(3, 6), "gdop": slice(0, 6)}[crit]
        vals[ok] = np.sqrt(d[:, blk].sum(1))
    return float(vals.min())


def instances():
    names = sorted(FAMILIES)
    i = 0
    while True:
        fam = names[i % len(names)]
        rng = np.random.default_rng([i, 11])
        n = int(rng.integers(7, 13)) if i % 10 else int(rng.integers(16, 25))
        yield i, fam, n, rng
        i += 1


def test_brute_force_and_optimal_match_exhaustive_reference():
    checked = 0
    bad = []
    for i, fam, n, rng in instances():
        if checked >= 1040:
            break
        cam, pose, pts, sig = FAMILIES[fam](rng, n)
        crit = CRITS[i % 4]
        proj = hullnav.project(cam, pose, pts)
        vis = proj.visible
        if np.any(proj.status == 3):
            continue
        H = hullnav.jacobian(cam, pose, pts[vis])
        w = None if np.ndim(sig) == 0 else 1.0 / np.asarray(sig)[vis] ** 2
        need = 4 if not pts[:, 2].any() else 6
        k = need + (i // 4) % 3 if n <= 12 else need
        if len(H) < k + 1:
            continue
        ref = reference_best(H, w, k, crit)
        if not math.isfinite(ref):
            continue
        b = hullnav.select(cam, pose, pts, "brute-force", k, crit, sigma_px=sig, threads=1)
        o = hullnav.select(cam, pose, pts, "optimal", k, crit, sigma_px=sig, gap_tol=0)
        tol = 1e-9 * (abs(ref) if crit != "logdet" else max(1.0, abs(ref)))
        for name, s in (("brute-force", b), ("optimal", o)):
            if not (abs(s.value - ref) <= tol and s.status == "ok"):
                bad.append((i, fam, n, k, crit, name, s.value, ref))
        checked += 1
    assert checked >= 1000
    assert not bad, bad[:10]
