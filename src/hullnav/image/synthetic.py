"""Synthetic measurement faults for simulations: feature mismatches drawn the same way everywhere
(the kinematic approach study and the Basilisk sensor share this one definition)."""

from __future__ import annotations

import numpy as np


def add_mismatches(xy: np.ndarray, fraction: float, rng: np.random.Generator) -> np.ndarray:
    """Replace round(fraction * len(xy)) image points, in place, by points drawn uniformly in a box
    1.5x the size of the points' bounding box (at least 10 px wide) around its centre: wrong
    matches that land near the target, as a matcher's do.  Returns the mismatch mask.  Random draws,
    in this order: ``rng.choice`` (which points), then ``rng.uniform`` (where they go)."""
    bad = np.zeros(len(xy), bool)
    n_bad = int(round(fraction * len(xy)))
    if n_bad:
        j = rng.choice(len(xy), n_bad, replace=False)
        lo, hi = xy.min(0), xy.max(0)
        centre, half = (lo + hi) / 2, np.maximum((hi - lo) * 0.75, 5.0)
        xy[j] = rng.uniform(centre - half, centre + half, (n_bad, 2))
        bad[j] = True
    return bad
