"""DOP-aware selection methods (the C++ core's ``select_*.hpp``) and the relaxation certificate.

Every method minimises the criterion itself (``pdop`` default, ``adop``, ``gdop``, ``logdet``) with
the per-point weights 1/sigma_i^2; see docs/selection.md for the algorithms and why the bounds are
rigorous.

``"exchange"``     best-improvement swaps with rank-2 updates, from the hull (trimmed/grown to k) and
                   from greedy forward selection, and for n <= ``both_below`` (default 40) also from
                   greedy backward elimination, keeping the best (the recommended default).  Option
                   ``start``: "auto", "hull", "forward", "backward" ("greedy" = "backward").
``"optimal"``      exact branch and bound (relaxation bounds, incumbent from exchange).  Options
                   ``time_limit`` (s), ``max_nodes``; when a limit stops it, status "time_limit" and the
                   best subset found with its certified gap.
``"brute-force"``  all C(n, k) subsets in revolving-door order, rank-2 updates, multithreaded
                   (option ``threads``; refuses more than ``max_subsets`` = 2e9 subsets unless a
                   ``time_limit`` is given).
``"relaxation"``   the continuous relaxation alone, rounded to the k largest weights, with its bound.
``"greedy"``       option ``direction``: "backward" (default) or "forward".
``"max-area"``     the largest-area k-gon among the hull vertices (k > hull size: the hull, then
                   greedy forward selection to k).
"""

from __future__ import annotations

import math

import numpy as np

from . import _core
from .errors import InvalidInputError
from .select import MethodResult, Problem, register

CRIT_CODE = {"pdop": 0, "adop": 1, "gdop": 2, "logdet": 3}
_TIME_LIMIT_STATUS = 8


def _value(criterion: str, phi: float) -> float:
    """Criterion value from the core's surrogate (squared DOP, or log det G)."""
    if criterion == "logdet":
        return float(phi)
    if not math.isfinite(phi):
        return float(phi) if phi > 0 else 0.0
    return math.sqrt(max(phi, 0.0))


def _run(prob: Problem, k: int, algo: str, *, initial=None, direction: int = -1, max_nodes: int = 0,
         max_iter: int = 0, rel_tol: float = 1e-7, threads: int | None = None, starts: int = 0):
    tl = prob.options.get("time_limit")
    init = None if initial is None else np.ascontiguousarray(initial, dtype=np.int64)
    return _core.select_core(algo, prob.H, prob.weights, int(k), CRIT_CODE[prob.criterion],
                             math.inf if tl is None else float(tl), int(threads or prob.options.get("threads", 0) or 0),
                             direction, init, int(max_nodes), int(max_iter), float(rel_tol), int(starts),
                             float(prob.options.get("gap_tol", 1e-4)))


def _result(prob: Problem, r, *, exact: bool = False, extra: dict | None = None) -> MethodResult:
    status = "time_limit" if r.status == _TIME_LIMIT_STATUS else "ok"
    lb = None
    if math.isfinite(r.phi_lower) and (not exact or True):
        lb = _value(prob.criterion, r.phi_lower)
    ex = {"phi": float(r.phi), "evaluated": int(r.evaluated), "proven": bool(r.proven)}
    if extra:
        ex.update(extra)
    return MethodResult(np.sort(r.indices), lower_bound=lb, nodes=int(r.nodes), status=status, extra=ex)


def _hull_or_none(prob: Problem):
    try:
        return prob.hull()
    except ImportError:  # pragma: no cover - hull module missing
        return None


_START_NAMES = {1: "hull", 2: "forward", 4: "backward", 8: "restart"}


def _starts(prob: Problem) -> tuple[int, np.ndarray | None]:
    """The exchange start set: "auto" = the hull (trimmed/grown to k) and greedy forward selection,
    plus greedy backward elimination when n <= both_below (default 40); the best result wins."""
    start = prob.options.get("start", "auto")
    if start not in ("auto", "hull", "greedy", "forward", "backward"):
        raise InvalidInputError(
            f"exchange: start must be 'auto', 'hull', 'forward', 'backward' or 'greedy'; got {start!r}")
    h = _hull_or_none(prob) if start in ("auto", "hull") else None
    if start == "hull":
        return 1, h
    if start == "forward":
        return 2, None
    if start in ("greedy", "backward"):
        return 4, None
    mask = (1 if h is not None and len(h) else 0) | 2
    if prob.n <= int(prob.options.get("both_below", 40)):
        mask |= 4
    if prob.options.get("restarts", True):
        mask |= 8   # perturbation restarts from the best start (select_exchange.hpp)
    return mask, h


def _exchange_core(prob: Problem, k: int):
    mask, h = _starts(prob)
    r = _run(prob, k, "exchange", initial=h, starts=mask)
    return _START_NAMES.get(r.start, "?"), r


@register("exchange", "best-improvement swap search with rank-2 updates from the hull / greedy start (recommended)")
def _exchange(prob: Problem, k: int) -> MethodResult:
    name, r = _exchange_core(prob, k)
    res = _result(prob, r, extra={"start": name, "passes": int(r.nodes)})
    res.lower_bound = None   # exchange proves nothing; certify=True adds the relaxation bound
    res.nodes = None
    return res


@register("optimal", "exact optimum by branch and bound on the continuous relaxation (certified)")
def _optimal(prob: Problem, k: int) -> MethodResult:
    mask, h = _starts(prob)
    mask &= ~8   # no perturbation restarts for the incumbent: the search closes the gap anyway
    r = _run(prob, k, "optimal", initial=h, starts=mask, max_nodes=int(prob.options.get("max_nodes", 0) or 0))
    return _result(prob, r)


@register("brute-force", "every k-subset in revolving-door order with rank-2 updates, multithreaded")
def _brute(prob: Problem, k: int) -> MethodResult:
    total = math.comb(prob.n, k)
    cap = float(prob.options.get("max_subsets", 2e9))
    if total > cap and prob.options.get("time_limit") is None:
        raise InvalidInputError(
            f"brute-force: C({prob.n}, {k}) = {total:.3g} subsets exceeds max_subsets = {cap:.3g}; "
            "use method='optimal', or pass time_limit or a larger max_subsets")
    r = _run(prob, k, "brute-force")
    res = _result(prob, r, extra={"subsets": total})
    if res.status == "time_limit":
        res.lower_bound = None  # a partial enumeration proves nothing
    return res


@register("relaxation", "continuous relaxation (Frank-Wolfe bound), rounded to the k largest weights")
def _relaxation(prob: Problem, k: int) -> MethodResult:
    r = _run(prob, k, "relaxation", rel_tol=float(prob.options.get("rel_tol", 1e-7)),
             max_iter=int(prob.options.get("max_iter", 0) or 0))
    res = _result(prob, r, extra={"iterations": int(r.nodes)})
    res.nodes = None
    return res


@register("greedy", "greedy backward elimination (or direction='forward' selection) with rank-2 updates")
def _greedy(prob: Problem, k: int) -> MethodResult:
    d = prob.options.get("direction", "backward")
    if d not in ("backward", "forward"):
        raise InvalidInputError(f"greedy: direction must be 'backward' or 'forward'; got {d!r}")
    r = _run(prob, k, "greedy", direction=-1 if d == "backward" else 1)
    res = _result(prob, r, extra={"direction": d})
    res.lower_bound = None
    res.nodes = None
    return res


@register("max-area", "largest-area k-gon among the hull vertices (the exact capped hull)")
def _max_area(prob: Problem, k: int) -> MethodResult:
    h = prob.hull()
    if len(h) >= 3 and k <= len(h):
        sub, area = _core.max_area_kgon(np.ascontiguousarray(prob.xy[h]), int(k))
        return MethodResult(np.sort(h[sub]), extra={"area_px2": float(area), "hull_size": int(len(h))})
    r = _run(prob, k, "greedy", initial=h, direction=1)
    return MethodResult(np.sort(r.indices), extra={"hull_size": int(len(h)), "grown": True})


def lower_bound(prob: Problem, k: int) -> float:
    """A proven lower bound on the best criterion value over all k-subsets of the visible points:
    the Frank-Wolfe duality bound of the continuous relaxation (valid at any iterate)."""
    r = _run(prob, k, "relaxation", rel_tol=float(prob.options.get("rel_tol", 1e-7)))
    return _value(prob.criterion, r.phi_lower)
