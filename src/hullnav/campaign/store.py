"""The campaign store: one SQLite file (WAL), one row per trial × method.

Crash safety: rows reach the database only inside a transaction that holds whole trials (every
method row of a trial goes in the same batch), so after a kill -9 or power loss the file holds
complete trials only; the table's UNIQUE (experiment_id, trial, method) key forbids duplicates,
and ``--resume`` reruns exactly the trials that are absent.
"""

from __future__ import annotations

import json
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


class Store:
    """An open campaign store."""

    def __init__(self, path, *, create: bool = True):
        """``path``: the SQLite file, or a campaign directory (its ``results.sqlite``)."""
        self.path = Path(path)
        if self.path.is_dir():
            self.path = self.path / "results.sqlite"
        if not create and not self.path.exists():
            raise ConfigError(f"{self.path}: no campaign store here")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.db = sqlite3.connect(str(self.path), timeout=60.0, isolation_level=None)
        self.db.execute("PRAGMA journal_mode=WAL")
        self.db.execute("PRAGMA synchronous=FULL")
        self.db.executescript(_SCHEMA)

    def close(self) -> None:
        self.db.close()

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
        return None if text is None else json.loads(text)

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
                raise ConfigError(f"{self.path} already holds a campaign; pass --resume to continue it, "
                                  "or choose another --out")
            if config_hash(old) != config_hash(cfg):
                keys = diff_keys(old, cfg)
                raise ConfigError(f"{self.path} holds a campaign with a different configuration "
                                  f"(differs in: {', '.join(keys[:8])}{' ...' if len(keys) > 8 else ''}); "
                                  "resume it with the same configuration, or choose another --out")
            return
        with self.transaction():
            self.db.execute("INSERT INTO meta VALUES ('config', ?)", (canonical(cfg),))
            self.db.execute("INSERT INTO meta VALUES ('config_hash', ?)", (config_hash(cfg),))
            self.db.execute("INSERT INTO meta VALUES ('hullnav_version', ?)", (version,))
            self.db.execute("INSERT INTO meta VALUES ('created', ?)", (repr(time.time()),))
            self.db.executemany("INSERT INTO experiments VALUES (?, ?, ?, ?)",
                                [(e.id, e.key, e.n, canonical(e.as_dict())) for e in experiments])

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
            self.db.executemany(
                f"INSERT OR REPLACE INTO results VALUES ({', '.join('?' * (3 + len(COLUMNS)))})", rows)

    def count(self) -> int:
        return self.db.execute("SELECT COUNT(*) FROM results").fetchone()[0]

    def rows(self, columns: str = "*", where: str = "", params=()):
        q = f"SELECT {columns} FROM results {where} ORDER BY experiment_id, trial, method"
        return self.db.execute(q, params).fetchall()

    # ---- runs ----------------------------------------------------------------------------
    def start_run(self, executor: str, workers: int, tasks: int) -> int:
        with self.transaction():
            cur = self.db.execute("INSERT INTO runs (started, executor, workers, tasks, status) VALUES (?,?,?,?,?)",
                                  (time.time(), executor, workers, tasks, "running"))
        return int(cur.lastrowid)

    def update_run(self, run: int, done: int, status: str | None = None) -> None:
        with self.transaction():
            self.db.execute("UPDATE runs SET finished = ?, done = ?, status = COALESCE(?, status) WHERE run = ?",
                            (time.time(), done, status, run))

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
            + " FROM results r JOIN experiments e USING (experiment_id) ORDER BY r.experiment_id, r.trial, r.method")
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
        types = {"experiment_id": pa.int64(), "n": pa.int64(), "trial": pa.int64(), "k": pa.int64(),
                 "n_visible": pa.int64(), "nodes": pa.int64()}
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
