"""A campaign store's rows, indexed for summaries, and the exactly rounded statistics helpers.

Every statistic is computed from rows in (experiment, trial, method) order with exactly rounded
sums (``math.fsum``), so a summary depends only on the stored numbers — never on how the campaign
was split, resumed or distributed.
"""

from __future__ import annotations

import math
from collections import defaultdict

from .config import expand
from .store import Store


class Results:
    """The store's rows, indexed: ``get(exp_id, trial, method)`` -> dict or None."""

    FIELDS = ("status", "error", "k", "pdop", "adop", "gdop", "value", "seconds", "gap", "search_status")

    def __init__(self, store: Store):
        self.cfg = store.config()
        if self.cfg is None:
            raise ValueError(f"{store.path}: the store holds no campaign")
        self.experiments = {e.id: e for e in expand(self.cfg)}
        self.rows: dict[tuple, dict] = {}
        cols = "experiment_id, trial, method, " + ", ".join(self.FIELDS)
        for r in store.rows(cols):
            self.rows[(r[0], r[1], r[2])] = dict(zip(self.FIELDS, r[3:]))
        self.runs = store.runs()

    def get(self, eid: int, trial: int, method: str):
        return self.rows.get((eid, trial, method))

    def trials(self, eid: int | None = None):
        """The trial numbers of an experiment (default: the campaign's trial count)."""
        return range(self.cfg["trials"] if eid is None else self.experiments[eid].trials)

    def values(self, eid: int, method: str, field: str) -> list[float]:
        """The field of every ok row of a method in an experiment, in trial order."""
        out = []
        for t in self.trials(eid):
            r = self.rows.get((eid, t, method))
            if r is not None and r["status"] == "ok" and r[field] is not None:
                out.append(float(r[field]))
        return out

    def counts(self, eid: int, method: str) -> tuple[int, int]:
        ok = err = 0
        for t in self.trials(eid):
            r = self.rows.get((eid, t, method))
            if r is None:
                continue
            if r["status"] == "ok":
                ok += 1
            else:
                err += 1
        return ok, err

    def errors(self) -> dict[str, int]:
        """Failed rows by error text (first 120 characters), for the report."""
        out: dict[str, int] = defaultdict(int)
        for r in self.rows.values():
            if r["status"] != "ok":
                out[(r["error"] or "?")[:120]] += 1
        return dict(sorted(out.items(), key=lambda kv: (-kv[1], kv[0])))


def mean(xs) -> float | None:
    xs = list(xs)
    return math.fsum(xs) / len(xs) if xs else None


def rnd(x, digits: int = 12):
    """Round for JSON (stable text; None stays None)."""
    if x is None:
        return None
    return float(f"{x:.{digits}g}")
