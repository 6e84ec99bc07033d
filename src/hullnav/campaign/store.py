"""The campaign store: one SQLite file (WAL), one row per trial × method.

Crash safety: rows reach the database only inside a transaction that holds whole trials (every
method row of a trial goes in the same batch), so after a kill -9 or power loss the file holds
complete trials only; the table's UNIQUE (experiment_id, trial, method) key forbids duplicates,
and ``--resume`` reruns exactly the trials that are absent.

One writer per store: :func:`writer_lock` (an exclusive ``flock`` on ``results.sqlite.lock``) is held
by every run for its whole duration, so a second run on the same directory is refused at once
(:class:`StoreBusyError`) instead of racing the first.  A file that is not a hullnav store (empty
when read, garbage, another SQLite database) and a read-only store give one :class:`StoreError`
naming the file; nothing already stored is changed by either.
"""

from __future__ import annotations

import contextlib
import json
import os
import sqlite3
import time
from pathlib import Path

from .config import ConfigError, canonical, config_hash, diff_keys
from .schema import COLUMNS

_SCHEMA = """
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS experiments (
    experiment_id INTEGER PRIMARY KEY,
    key TEXT NOT NULL UNIQUE,
    n INTEGER NOT NULL,
    spec TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS results (
    experiment_id INTEGER NOT NULL,
    trial INTEGER NOT NULL,
    method TEXT NOT NULL,
    status TEXT NOT NULL,          -- 'ok' or 'error'
    error TEXT,                    -- the error text of a failed trial
    k INTEGER, n_visible INTEGER,
    pdop REAL, adop REAL, gdop REAL, value REAL,
    seconds REAL,                  -- wall time of the selection (a timing: never in determinism checks)
    lower_bound REAL, gap REAL, nodes INTEGER, search_status TEXT,
    indices TEXT,                  -- JSON list of selected input indices
    tx REAL, ty REAL, tz REAL, phi REAL, theta REAL, psi REAL,   -- the pose used (m, deg)
    extra TEXT,                    -- JSON: anything else a method reported
    UNIQUE (experiment_id, trial, method)
);
CREATE TABLE IF NOT EXISTS runs (
    run INTEGER PRIMARY KEY AUTOINCREMENT,
    started REAL NOT NULL, finished REAL,
    executor TEXT, workers INTEGER, tasks INTEGER, done INTEGER DEFAULT 0, status TEXT
);
"""


class StoreError(ConfigError):
    """A results store that cannot be used: not a hullnav store, unreadable, read-only."""


class StoreBusyError(StoreError):
    """Another process is writing to this results store."""


def describe(path, exc: BaseException) -> str:
    """One line for an SQLite error on the store ``path``."""
    text = str(exc)
    low = text.lower()
    if "readonly" in low or "read-only" in low or "read only" in low:
        return f"{path}: the results store is read-only ({text}); nothing was written"
    if "not a database" in low or "malformed" in low or "file is encrypted" in low:
        return f"{path}: not a hullnav results store (not a valid SQLite database: {text})"
    if "locked" in low or "busy" in low:
        return f"{path}: the results store is locked by another process ({text})"
    return f"{path}: results store error: {text}"


def _store_path(path) -> Path:
    p = Path(path)
    return p / "results.sqlite" if p.is_dir() else p


@contextlib.contextmanager
def writer_lock(path):
    """Hold the single-writer lock of the store ``path`` (a campaign directory or its SQLite file).

    Refused at once (no waiting) with :class:`StoreBusyError` while another process holds it.  The
    lock is an ``flock`` on ``<store>.lock``: the operating system drops it when its holder dies,
    so a killed run never leaves a stale lock behind."""
    p = _store_path(path)
    lock = p.with_name(p.name + ".lock")
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not POSIX: no lock (documented)
        yield
        return
    try:
        p.parent.mkdir(parents=True, exist_ok=True)
        fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o644)
    except OSError as exc:
        if isinstance(exc, PermissionError) or exc.errno == 30:  # EROFS
            raise StoreError(
                f"{p}: the results store is read-only (cannot create {lock.name}: {exc.strerror}); nothing was written"
            ) from None
        raise
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            try:
                holder = os.pread(fd, 32, 0).decode(errors="replace").strip() or "?"
            except OSError:
                holder = "?"
            raise StoreBusyError(
                f"{p}: another hullnav run (pid {holder}) is writing to this results store; "
                "wait for it to finish, or choose another --out"
            ) from None
        with contextlib.suppress(OSError):
            os.ftruncate(fd, 0)
            os.pwrite(fd, str(os.getpid()).encode(), 0)
        yield
    finally:
        os.close(fd)  # releases the lock


class Store:
    """An open campaign store."""

    def __init__(self, path, *, create: bool = True):
        """``path``: the SQLite file, or a campaign directory (its ``results.sqlite``).

        ``create=False`` opens an existing store for reading and never changes the file; a file that
        is not a hullnav store raises :class:`StoreError`.  ``create=True`` (the writer, which holds
        :func:`writer_lock`) creates the store, or opens an existing hullnav store."""
        self.path = _store_path(path)
        if not create and not self.path.exists():
            raise ConfigError(f"{self.path}: no campaign store here")
        if self.path.is_dir():
            raise StoreError(f"{self.path}: is a directory, not a results store")
        fresh = not self.path.exists() or self.path.stat().st_size == 0
        if not create and fresh:
            raise StoreError(f"{self.path}: empty file, not a hullnav results store (no campaign was stored here)")
        if create and not self.path.exists():
            # A store deleted while its writer ran (or after a crash) leaves its WAL and shared-memory
            # files behind; SQLite would apply that stale log to the new file ("disk I/O error").
            for suffix in ("-wal", "-shm"):
                with contextlib.suppress(FileNotFoundError):
                    os.remove(self.path.with_name(self.path.name + suffix))
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.db = None
        try:
            self.db = sqlite3.connect(str(self.path), timeout=60.0, isolation_level=None)
            if not fresh:
                tables = {r[0] for r in self.db.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
                if not {"meta", "experiments", "results", "runs"} <= tables:
                    raise StoreError(
                        f"{self.path}: not a hullnav results store (an SQLite database without "
                        "the campaign tables); choose another --out"
                    )
            if not create:
                row = self.db.execute("SELECT value FROM meta WHERE key = 'config'").fetchone()
                try:
                    ok = row is not None and isinstance(json.loads(row[0]), dict)
                except (TypeError, ValueError):
                    ok = False
                if not ok:
                    raise StoreError(
                        f"{self.path}: the store holds no campaign configuration (a run that "
                        "never started, or not a hullnav store)"
                    )
            if create:
                self.db.execute("PRAGMA journal_mode=WAL")
                self.db.execute("PRAGMA synchronous=FULL")
                self.db.executescript(_SCHEMA)
        except sqlite3.Error as exc:
            self.close()
            raise StoreError(describe(self.path, exc)) from None
        except BaseException:
            self.close()
            raise

    def close(self) -> None:
        if self.db is not None:
            self.db.close()
            self.db = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # ---- configuration -------------------------------------------------------------------
    def meta(self, key: str, default=None):
        row = self.db.execute("SELECT value FROM meta WHERE key = ?", (key,)).fetchone()
        return default if row is None else row[0]

    def config(self) -> dict | None:
        text = self.meta("config")
        if text is None:
            return None
        try:
            return json.loads(text)
        except ValueError:
            raise StoreError(f"{self.path}: the stored campaign configuration is corrupt") from None

    def has_results(self) -> bool:
        return self.db.execute("SELECT 1 FROM results LIMIT 1").fetchone() is not None

    def init_config(self, cfg: dict, experiments, *, resume: bool, version: str) -> None:
        """Store the configuration, or check it against the stored one.

        A store that already holds a configuration is only reopened with ``resume=True`` and the
        identical configuration; anything else is refused (naming the keys that differ).
        """
        old = self.config()
        if old is not None:
            if not resume and not (not self.has_results() and config_hash(old) == config_hash(cfg)):
                raise ConfigError(
                    f"{self.path} already holds a campaign; pass --resume to continue it, or choose another --out"
                )
            if config_hash(old) != config_hash(cfg):
                keys = diff_keys(old, cfg)
                raise ConfigError(
                    f"{self.path} holds a campaign with a different configuration "
                    f"(differs in: {', '.join(keys[:8])}{' ...' if len(keys) > 8 else ''}); "
                    "resume it with the same configuration, or choose another --out"
                )
            return
        with self.transaction():
            self.db.execute("INSERT INTO meta VALUES ('config', ?)", (canonical(cfg),))
            self.db.execute("INSERT INTO meta VALUES ('config_hash', ?)", (config_hash(cfg),))
            self.db.execute("INSERT INTO meta VALUES ('hullnav_version', ?)", (version,))
            self.db.execute("INSERT INTO meta VALUES ('created', ?)", (repr(time.time()),))
            self.db.executemany(
                "INSERT INTO experiments VALUES (?, ?, ?, ?)",
                [(e.id, e.key, e.n, canonical(e.as_dict())) for e in experiments],
            )

    # ---- results -------------------------------------------------------------------------
    def transaction(self):
        return _Tx(self.db)

    def done_trials(self) -> dict[int, set[int]]:
        """experiment id -> set of trials whose rows are stored."""
        out: dict[int, set[int]] = {}
        for e, t in self.db.execute("SELECT DISTINCT experiment_id, trial FROM results"):
            out.setdefault(e, set()).add(t)
        return out

    def write(self, rows) -> None:
        """Insert whole trials' rows in one atomic transaction."""
        with self.transaction():
            self.db.executemany(f"INSERT OR REPLACE INTO results VALUES ({', '.join('?' * (3 + len(COLUMNS)))})", rows)

    def count(self) -> int:
        return self.db.execute("SELECT COUNT(*) FROM results").fetchone()[0]

    def rows(self, columns: str = "*", where: str = "", params=()):
        q = f"SELECT {columns} FROM results {where} ORDER BY experiment_id, trial, method"
        return self.db.execute(q, params).fetchall()

    # ---- runs ----------------------------------------------------------------------------
    def start_run(self, executor: str, workers: int, tasks: int) -> int:
        with self.transaction():
            cur = self.db.execute(
                "INSERT INTO runs (started, executor, workers, tasks, status) VALUES (?,?,?,?,?)",
                (time.time(), executor, workers, tasks, "running"),
            )
        return int(cur.lastrowid)

    def update_run(self, run: int, done: int, status: str | None = None) -> None:
        with self.transaction():
            self.db.execute(
                "UPDATE runs SET finished = ?, done = ?, status = COALESCE(?, status) WHERE run = ?",
                (time.time(), done, status, run),
            )

    def runs(self) -> list[dict]:
        cur = self.db.execute("SELECT * FROM runs ORDER BY run")
        names = [d[0] for d in cur.description]
        return [dict(zip(names, r)) for r in cur.fetchall()]

    # ---- export --------------------------------------------------------------------------
    def table(self) -> tuple[list[str], list[tuple]]:
        """Every result row with its experiment's n: (column names, rows), in key order."""
        cur = self.db.execute(
            "SELECT r.experiment_id, e.n, r.trial, r.method, "
            + ", ".join(f"r.{c}" for c in COLUMNS)
            + " FROM results r JOIN experiments e USING (experiment_id) ORDER BY r.experiment_id, r.trial, r.method"
        )
        names = [d[0] for d in cur.description]
        return names, cur.fetchall()

    def export_csv(self, path) -> int:
        import csv

        names, rows = self.table()
        with open(path, "w", newline="", encoding="utf-8") as fh:
            w = csv.writer(fh)
            w.writerow(names)
            w.writerows(rows)
        return len(rows)

    def export_parquet(self, path) -> int:
        try:
            import pyarrow as pa
            import pyarrow.parquet as pq
        except ImportError:
            raise ConfigError("Parquet export needs pyarrow: pip install pyarrow (or export CSV)") from None
        names, rows = self.table()
        cols = list(zip(*rows)) if rows else [[] for _ in names]
        types = {
            "experiment_id": pa.int64(),
            "n": pa.int64(),
            "trial": pa.int64(),
            "k": pa.int64(),
            "n_visible": pa.int64(),
            "nodes": pa.int64(),
        }
        arrays = []
        for name, col in zip(names, cols):
            if name in types:
                t = types[name]
            elif name in ("method", "status", "error", "search_status", "indices", "extra"):
                t = pa.string()
            else:
                t = pa.float64()
            arrays.append(pa.array(list(col), type=t))
        pq.write_table(pa.Table.from_arrays(arrays, names=names), str(path))
        return len(rows)


class _Tx:
    def __init__(self, db):
        self.db = db

    def __enter__(self):
        self.db.execute("BEGIN IMMEDIATE")
        return self.db

    def __exit__(self, et, ev, tb):
        if et is None:
            self.db.execute("COMMIT")
        else:
            self.db.execute("ROLLBACK")
        return False
