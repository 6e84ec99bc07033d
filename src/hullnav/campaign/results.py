"""A campaign store's rows, indexed for summaries, and the exactly rounded statistics helpers.

Every statistic is computed from rows in (experiment, trial, method) order with exactly rounded
sums (``math.fsum``), so a summary depends only on the stored numbers — never on how the campaign
was split, resumed or distributed.
"""

from __future__ import annotations

import math
from collections import defaultdict

from .config import expand
from .store import Store, StoreCorruptError, StoreError


class Results:
    """The store's rows, indexed: ``get(exp_id, trial, method)`` -> dict or None.

    The reader every report goes through.  The store was checked when it was opened
    (:func:`~hullnav.campaign.store.check_store`: integrity, schema, version, every value's type),
    and the rows read here are checked again field by field (a number in every numeric field, the
    row named otherwise), so a report never meets text where it computes.  ``missing_trials``
    counts the trials without a row for every method (an interrupted or damaged run);
    :meth:`require_complete` refuses such a store where a report needs every trial.
    """

    FIELDS = ("status", "error", "k", "pdop", "adop", "gdop", "value", "seconds", "gap", "search_status")
    NUMERIC = ("k", "pdop", "adop", "gdop", "value", "seconds", "gap")

    def __init__(self, store: Store):
        self.path = store.path
        self.cfg = store.config()
        if self.cfg is None:
            raise StoreError(f"{store.path}: the store holds no campaign")
        self.experiments = {e.id: e for e in expand(self.cfg)}
        self.rows: dict[tuple, dict] = {}
        cols = "rowid, experiment_id, trial, method, " + ", ".join(self.FIELDS)
        for r in store.rows(cols):
            d = dict(zip(self.FIELDS, r[4:]))
            for f in self.NUMERIC:
                v = d[f]
                if v is not None and type(v) not in (int, float):
                    raise StoreCorruptError(
                        f"{store.path}: results row {r[0]} (experiment_id {r[1]}, trial {r[2]}, method {r[3]!r}): "
                        f"{f} holds {type(v).__name__} {str(v)[:40]!r}, not a number; the store is damaged"
                    )
            self.rows[(r[1], r[2], r[3])] = d
        self.runs = store.runs()
        self.expected_rows = sum(e.trials * len(e.methods) for e in self.experiments.values())
        per: dict[tuple, int] = defaultdict(int)
        for eid, t, _ in self.rows:
            per[(eid, t)] += 1
        self.trials_total = sum(e.trials for e in self.experiments.values())
        self.missing_trials = self.trials_total - sum(
            1 for (eid, _), c in per.items() if eid in self.experiments and c >= len(self.experiments[eid].methods)
        )

    def require_complete(self, what: str = "this report") -> None:
        """Raise :class:`~hullnav.campaign.store.StoreError` (one line, naming the fix) when a trial
        lacks rows: ``what`` compares methods trial by trial and needs every trial."""
        if self.missing_trials:
            raise StoreError(
                f"{self.path}: the store is incomplete: {self.missing_trials} of {self.trials_total} trials "
                f"lack rows ({len(self.rows)} of {self.expected_rows} rows stored: an interrupted run, or rows "
                f"deleted); {what} needs every trial: complete it with --resume"
            )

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
