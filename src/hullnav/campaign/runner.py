"""Run a campaign: find the missing trials, hand them to an executor in chunks, store the rows in
atomic batches (whole trials only), report progress.

A missing trial is one without a row for every method of its experiment, whatever the ``runs``
bookkeeping says; a trial with only some of its rows is rerun and only its absent rows are written
(:meth:`Store.write` never replaces a stored row).  Rows are checked before they are written (every
method of the experiment once, values of their columns' types), so a faulty trial function records
error rows instead of poisoning the store."""

from __future__ import annotations

import math
import sqlite3
import time
from pathlib import Path

from .config import ConfigError, check_config, expand
from .executors import Chunk, Dask, InProcess, ProcessPool, default_workers
from .progress import Progress
from .schema import COLUMNS
from .store import INTEGER_COLUMNS, REAL_COLUMNS, TEXT_COLUMNS, Store, StoreError, describe, writer_lock

DEFAULT_DB = "results.sqlite"


def plan(cfg: dict, done: dict[int, set[int]], workers: int, max_chunk: int = 20) -> list[Chunk]:
    """Chunks of the missing trials.  The chunking never changes a number (each trial has its own
    generator); it only balances the load: about 8 chunks per worker, expensive cells first."""
    exps = expand(cfg)
    missing = []
    for e in exps:
        have = done.get(e.id, set())
        ts = [t for t in range(e.trials) if t not in have]
        if ts:
            missing.append((e, ts))
    total = sum(len(ts) for _, ts in missing)
    if not total:
        return []
    size = max(1, min(max_chunk, math.ceil(total / (8 * max(1, workers)))))
    chunks = []
    for e, ts in missing:
        d = e.as_dict()
        for i in range(0, len(ts), size):
            chunks.append(Chunk(d, ts[i : i + size]))
    # expensive first (a rough proxy: points x methods), then by id: better load balance at the end
    chunks.sort(key=lambda c: (-c.exp["n"] * len(c.exp["methods"]), c.exp["id"], c.trials[0]))
    return chunks


_KINDS = (
    {c: "integer" for c in INTEGER_COLUMNS} | {c: "number" for c in REAL_COLUMNS} | {c: "text" for c in TEXT_COLUMNS}
)


def _bad_value(row: tuple) -> str | None:
    for c, v in zip(COLUMNS, row[3:]):
        kind = _KINDS.get(c)
        if kind is None or v is None:
            continue
        ok = (
            (type(v) is int)
            if kind == "integer"
            else (type(v) in (int, float))
            if kind == "number"
            else isinstance(v, str)
        )
        if not ok:
            return f"{c} = {str(v)[:40]!r} ({type(v).__name__}) is not {'an' if kind == 'integer' else 'a'} {kind}"
    if row[3] not in ("ok", "error"):
        return f"status = {str(row[3])[:40]!r} is not 'ok' or 'error'"
    return None


def _error_row(eid: int, t: int, method: str, message: str) -> tuple:
    vals = {c: None for c in COLUMNS}
    vals.update(status="error", error=message)
    return (eid, t, method, *[vals[c] for c in COLUMNS])


def checked_rows(chunk: Chunk, rows: list[tuple]) -> list[tuple]:
    """The rows of a chunk as the store must hold them: exactly one per (trial, method of the
    experiment). A trial whose function returned a row for another method, two rows for one method
    or none for a method, and a row with a value of the wrong type, become error rows naming the
    problem — so every trial is stored whole, once, and every stored value has its column's type."""
    eid = int(chunk.exp["id"])
    methods = list(chunk.exp["methods"])
    by_trial: dict[int, list[tuple]] = {int(t): [] for t in chunk.trials}
    stray = []
    for r in rows:
        if r[0] == eid and r[1] in by_trial:
            by_trial[r[1]].append(r)
        else:
            stray.append(r)
    if stray:  # pragma: no cover - run_chunk labels rows with the chunk's experiment and trials
        raise RuntimeError(f"a chunk of experiment {eid} returned rows of another experiment or trial")
    out = []
    for t, rs in by_trial.items():
        labels = [r[2] for r in rs]
        problem = None
        unknown = [m for m in labels if m not in methods]
        if unknown:
            problem = f"the trial function returned a row for method {unknown[0]!r}, which this experiment does not run"
        elif len(set(labels)) != len(labels):
            dup = next(m for m in labels if labels.count(m) > 1)
            problem = f"the trial function returned {labels.count(dup)} rows for method {dup!r}"
        if problem is not None:
            out.extend(_error_row(eid, t, m, problem) for m in methods)
            continue
        have = {r[2]: r for r in rs}
        for m in methods:
            r = have.get(m)
            if r is None:
                out.append(_error_row(eid, t, m, "the trial function returned no row for this method"))
                continue
            why = _bad_value(r)
            out.append(r if why is None else _error_row(eid, t, m, f"the trial function returned {why}"))
    return out


def make_executor(workers: int | None = None, scheduler=None, connect_timeout: float = 10.0):
    if scheduler is not None:
        return Dask(scheduler, timeout=connect_timeout)
    w = default_workers() if workers is None else int(workers)
    if w < 1:
        raise ConfigError(f"--workers must be >= 1, got {w}")
    return InProcess() if w == 1 else ProcessPool(w)


def run(
    cfg: dict,
    out,
    *,
    resume: bool = False,
    workers: int | None = None,
    scheduler=None,
    progress: str | None = None,
    commit_seconds: float = 5.0,
    commit_rows: int = 5000,
    db_name: str = DEFAULT_DB,
    stream=None,
    connect_timeout: float = 10.0,
) -> dict:
    """Run (or resume) the campaign ``cfg`` into directory ``out``; returns a small run summary.

    Rows are committed in batches of whole trials, at least every ``commit_seconds`` or
    ``commit_rows`` rows; a kill loses at most the uncommitted batch, which ``resume`` reruns.
    """
    out = Path(out)
    check_config(cfg)
    db = out / db_name
    if db.is_dir():
        raise StoreError(f"{db}: is a directory, not a results store")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise StoreError(f"{out}: cannot create the output directory ({exc.strerror})") from None
    with writer_lock(db):  # one writer per store: a second run is refused here, at once
        try:
            return _run_locked(
                cfg,
                out,
                db,
                resume=resume,
                workers=workers,
                scheduler=scheduler,
                progress=progress,
                commit_seconds=commit_seconds,
                commit_rows=commit_rows,
                stream=stream,
                connect_timeout=connect_timeout,
            )
        except sqlite3.Error as exc:
            raise StoreError(describe(db, exc)) from None


def _run_locked(
    cfg, out, db, *, resume, workers, scheduler, progress, commit_seconds, commit_rows, stream, connect_timeout
) -> dict:
    from .. import __version__

    executor = make_executor(workers, scheduler, connect_timeout)
    try:
        store = Store(db)
    except BaseException:
        if hasattr(executor, "close"):
            executor.close()
        raise
    db_name = db.name
    try:
        exps = expand(cfg)
        store.init_config(cfg, exps, resume=resume, version=__version__)
        done = store.done_trials(exps)  # complete trials only: the rows decide, not the bookkeeping
        ntotal = sum(e.trials for e in exps)
        already = sum(len(v) for v in done.values())
        chunks = plan(cfg, done, executor.workers)
        todo = sum(len(c.trials) for c in chunks)
        prog = Progress(todo, already=already, mode=progress, stream=stream)
        run_id = store.start_run(executor.name, executor.workers, todo)
        buf: list[tuple] = []
        state = {"last": time.monotonic(), "trials": 0, "errors": 0}

        def flush():
            if buf:
                store.write(buf)
                buf.clear()
                store.update_run(run_id, state["trials"])
            state["last"] = time.monotonic()

        def on_done(chunk, rows):
            rows = checked_rows(chunk, rows)
            buf.extend(rows)
            state["trials"] += len(chunk.trials)
            state["errors"] += sum(1 for r in rows if r[3] != "ok")
            prog.update(len(chunk.trials))
            if len(buf) >= commit_rows or time.monotonic() - state["last"] >= commit_seconds:
                flush()

        t0 = time.monotonic()
        status = "interrupted"
        try:
            executor.run(cfg, chunks, on_done)
            status = "complete"
        finally:
            flush()  # whatever arrived is whole trials: keep it (Ctrl-C included)
            store.update_run(run_id, state["trials"], status)
        wall = time.monotonic() - t0
        prog.close(
            f"campaign: {state['trials']} trials in {wall:.1f} s on {executor.workers} "
            f"worker(s) ({executor.name}); {already + state['trials']}/{ntotal} done"
            + (f"; {state['errors']} failed method rows recorded" if state["errors"] else "")
        )
        return {
            "trials_run": state["trials"],
            "trials_total": ntotal,
            "already": already,
            "wall_seconds": wall,
            "workers": executor.workers,
            "executor": executor.name,
            "error_rows": state["errors"],
            "store": str(out / db_name),
        }
    finally:
        store.close()
        if hasattr(executor, "close"):
            executor.close()
