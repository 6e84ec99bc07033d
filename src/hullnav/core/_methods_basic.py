"""Baseline selection methods: all points, and a random subset."""

from __future__ import annotations

import numpy as np

from .select import MethodResult, Problem, register


@register("all", "every visible point (k is ignored unless given)")
def _all(prob: Problem, k: int) -> MethodResult:
    if k >= prob.n:
        return MethodResult(np.arange(prob.n, dtype=np.int64))
    # k given and smaller than n: the first k visible points (documented, deterministic).
    return MethodResult(np.arange(k, dtype=np.int64))


@register("random", "k visible points drawn uniformly without replacement (a baseline)")
def _random(prob: Problem, k: int) -> MethodResult:
    rng = np.random.default_rng(prob.options.get("seed"))
    return MethodResult(np.sort(rng.choice(prob.n, size=k, replace=False)).astype(np.int64))
