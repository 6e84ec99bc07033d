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

A store defends itself (docs/campaigns.md, "Results stores that defend themselves"): every open of an
existing store — a resume, a report, an export — first runs :func:`check_store`: SQLite's
``PRAGMA quick_check``, the schema (exactly the tables, columns, keys and nothing else that this
version writes), the writing version (a store written by a newer hullnav is refused), the stored
configuration, the rows (each one of a trial the configuration defines) and every value's type
(a number in a numeric column, the row named otherwise).  A store that fails is refused with one
:class:`StoreError` line before anything is written.
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import sqlite3
import time
from pathlib import Path

from .config import ConfigError, canonical, config_hash, diff_keys, expand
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


class StoreCorruptError(StoreError):
    """A damaged results store: SQLite's integrity check fails, a value is not of its column's type,
    a row belongs to no trial of the stored configuration, or the configuration itself is damaged."""


class StoreSchemaError(StoreError):
    """A results store whose schema is not exactly the one this version writes (a missing or an
    unknown table, column, key, index, view or trigger)."""


class StoreVersionError(StoreError):
    """A results store written by a newer hullnav than this one."""


#: Columns of ``results`` by the type their values must have (None is allowed in every one of them
#: except the key and ``status``).
INTEGER_COLUMNS = ("k", "n_visible", "nodes")
REAL_COLUMNS = (
    "pdop",
    "adop",
    "gdop",
    "value",
    "seconds",
    "lower_bound",
    "gap",
    "tx",
    "ty",
    "tz",
    "phi",
    "theta",
    "psi",
)
TEXT_COLUMNS = ("error", "search_status", "indices", "extra")
JSON_COLUMNS = ("indices", "extra")
STATUSES = ("ok", "error")
assert set(INTEGER_COLUMNS + REAL_COLUMNS + TEXT_COLUMNS + ("status",)) == set(COLUMNS)


def describe(path, exc: BaseException) -> str:
    """One line for an SQLite error on the store ``path``."""
    text = str(exc)
    low = text.lower()
    if "readonly" in low or "read-only" in low or "read only" in low:
        return f"{path}: the results store is read-only ({text}); nothing was written"
    if "malformed" in low:
        return (
            f"{path}: the results store is damaged (SQLite: {text}); nothing was written — restore it "
            "from a copy, or choose another --out"
        )
    if "not a database" in low or "file is encrypted" in low:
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


# ---- the checks before a store is used ----------------------------------------------------------
_TABLES = ("meta", "experiments", "results", "runs")
_REFERENCE: dict | None = None


def _schema_of(db) -> dict:
    """Every schema object but SQLite's own: {(type, name): (columns, indexes)}, where a table's
    columns are ``PRAGMA table_info`` rows (name, declared type, NOT NULL, default, primary key) and
    its indexes the (unique, origin, partial, columns) of ``PRAGMA index_list``."""
    out = {}
    for typ, name in db.execute(
        "SELECT type, name FROM sqlite_master WHERE name NOT LIKE 'sqlite\\_%' ESCAPE '\\' ORDER BY type, name"
    ):
        cols, idx = (), ()
        if typ == "table":
            q = name.replace('"', '""')
            cols = tuple(tuple(r[1:]) for r in db.execute(f'PRAGMA table_info("{q}")'))
            idx = []
            for _, iname, unique, origin, partial in db.execute(f'PRAGMA index_list("{q}")'):
                qi = iname.replace('"', '""')
                icols = tuple(r[2] for r in db.execute(f'PRAGMA index_info("{qi}")'))
                idx.append((unique, origin, partial, icols))
            idx = tuple(sorted(idx))
        out[(typ, name)] = (cols, idx)
    return out


def _reference() -> dict:
    global _REFERENCE
    if _REFERENCE is None:
        db = sqlite3.connect(":memory:")
        try:
            db.executescript(_SCHEMA)
            _REFERENCE = _schema_of(db)
        finally:
            db.close()
    return _REFERENCE


def _release(version: str) -> tuple[int, ...] | None:
    """The release numbers of a version string ("0.1.0", "99.0", "1.2.3rc1" -> (1, 2, 3)); None for
    a string without one."""
    m = re.match(r"\s*v?(\d{1,9}(?:\.\d{1,9})*)", version)
    if m is None:
        return None
    rel = [int(x) for x in m.group(1).split(".")]
    while len(rel) > 1 and rel[-1] == 0:
        rel.pop()
    return tuple(rel)


def _shown(v, width: int = 40) -> str:
    r = repr(v)
    return r if len(r) <= width else r[: width - 3] + "..."


def _name(v, width: int = 40) -> str:
    """A name or version as text: itself when short and printable, else its (shortened) repr."""
    if isinstance(v, str) and v.isprintable() and len(v) <= width and v.strip() == v and v:
        return v
    return _shown(v, width)


def _check_schema(db, path) -> None:
    have, want = _schema_of(db), _reference()
    tables = {n for t, n in have if t == "table"}
    if not tables & set(_TABLES):
        raise StoreSchemaError(
            f"{path}: not a hullnav results store (an SQLite database without the campaign tables); "
            "choose another --out"
        )
    missing = [n for n in _TABLES if ("table", n) not in have]
    if missing:
        raise StoreSchemaError(
            f"{path}: not a complete hullnav results store: table{'s' if len(missing) > 1 else ''} "
            f"{', '.join(missing)} missing; refused, nothing was written"
        )
    extra = sorted(k for k in have if k not in want)
    if extra:
        t, n = extra[0]
        raise StoreSchemaError(
            f"{path}: the results store holds {t} {_name(n)}, which this hullnav does not write "
            "(an unknown schema); refused, nothing was written"
        )
    for key in want:
        if key not in have:  # an index of ours
            raise StoreSchemaError(f"{path}: the results store lacks {key[0]} {key[1]}; refused, nothing was written")
        (hc, hi), (wc, wi) = have[key], want[key]
        name = key[1]
        if hc != wc:
            hn, wn = [c[0] for c in hc], [c[0] for c in wc]
            unknown = [c for c in hn if c not in wn]
            lost = [c for c in wn if c not in hn]
            if unknown:
                why = f"an unknown column {name}.{_name(unknown[0])} (not written by this hullnav)"
            elif lost:
                why = f"column {name}.{lost[0]} is missing"
            else:
                diff = next(i for i, (a, b) in enumerate(zip(hc, wc)) if a != b) if hn == wn else None
                why = (
                    f"column {name}.{hc[diff][0]} is declared {hc[diff][1:]!r}, expected {wc[diff][1:]!r}"
                    if diff is not None
                    else f"the columns of {name} are in another order"
                )
            raise StoreSchemaError(f"{path}: not this hullnav's results schema: {why}; refused, nothing was written")
        if hi != wi:
            raise StoreSchemaError(
                f"{path}: not this hullnav's results schema: the keys or indexes of table {name} differ; "
                "refused, nothing was written"
            )


def _value_problem(col: str, v) -> str | None:
    """Why a stored value does not fit its column, or None."""
    if col in INTEGER_COLUMNS or col in ("experiment_id", "trial"):
        if v is None and col not in ("experiment_id", "trial"):
            return None
        if type(v) is int:
            return None if col != "trial" or v >= 0 else f"{col} = {v} is negative"
        return f"{col} holds {type(v).__name__} {_shown(v)}, not an integer"
    if col in REAL_COLUMNS:
        if v is None or type(v) in (int, float):
            return None
        return f"{col} holds {type(v).__name__} {_shown(v)}, not a number"
    if col == "status":
        return None if v in STATUSES else f"status holds {_shown(v)}, not 'ok' or 'error'"
    if col == "method":
        return None if type(v) is str else f"method holds {type(v).__name__} {_shown(v)}, not text"
    if v is None:
        return None
    if type(v) is not str:
        return f"{col} holds {type(v).__name__} {_shown(v)}, not text"
    if col in JSON_COLUMNS:
        try:
            json.loads(v)
        except ValueError:
            return f"{col} holds {_shown(v)}, not JSON"
    return None


def _bad_value_sql() -> str:
    """A WHERE clause matching every results row with a value of the wrong type, in SQL (one scan).

    ``c + 0 IS NOT c`` is true exactly for text and blobs (a number plus 0 is itself; NULL + 0 is
    NULL), and cheaper than ``typeof``; an integer column also refuses a real with a fraction."""
    conds = [f"{c} + 0 IS NOT {c} OR {c} != CAST({c} AS INTEGER)" for c in ("experiment_id", "trial")]
    conds += ["experiment_id IS NULL OR trial IS NULL OR trial < 0", "method IS NULL OR typeof(method) != 'text'"]
    conds += ["status IS NOT 'ok' AND status IS NOT 'error'"]
    conds += [f"{c} + 0 IS NOT {c} OR {c} != CAST({c} AS INTEGER)" for c in INTEGER_COLUMNS]
    conds += [f"{c} + 0 IS NOT {c}" for c in REAL_COLUMNS]
    conds += [f"{c} IS NOT NULL AND typeof({c}) != 'text'" for c in TEXT_COLUMNS]
    return " OR ".join(f"({c})" for c in conds)


def _has_json1(db) -> bool:
    try:
        db.execute("SELECT json_valid('1')").fetchone()
        return True
    except sqlite3.Error:  # pragma: no cover - SQLite built without JSON
        return False


def _row_name(rowid, eid, trial, method) -> str:
    return f"results row {rowid} (experiment_id {eid}, trial {trial}, method {_shown(method)})"


def _check_rows(db, path, cfg: dict | None) -> None:
    sql = _bad_value_sql()
    if _has_json1(db):
        sql += "".join(f" OR ({c} IS NOT NULL AND typeof({c}) = 'text' AND NOT json_valid({c}))" for c in JSON_COLUMNS)
    cols = ("experiment_id", "trial", "method", *COLUMNS)
    bad = db.execute(f"SELECT rowid, * FROM results WHERE {sql} ORDER BY rowid LIMIT 1").fetchone()
    if bad is not None:
        nbad = db.execute(f"SELECT COUNT(*) FROM results WHERE {sql}").fetchone()[0]
        vals = dict(zip(cols, bad[1:]))
        why = next((w for c in cols if (w := _value_problem(c, vals[c])) is not None), "a value of the wrong type")
        more = f" ({nbad - 1} more row{'s' if nbad > 2 else ''} like it)" if nbad > 1 else ""
        raise StoreCorruptError(
            f"{path}: {_row_name(bad[0], *bad[1:4])}: {why}{more}; the store is damaged, refused, nothing was written"
        )
    if cfg is None:
        if db.execute("SELECT 1 FROM results LIMIT 1").fetchone() is not None:
            raise StoreCorruptError(
                f"{path}: the results store holds results but no campaign configuration; refused, nothing was written"
            )
        return
    exps = _experiments(path, cfg)
    want = {e.id: (e.trials, frozenset(e.methods), e.key, e.n) for e in exps}
    stored = {r[0]: r[1:] for r in db.execute("SELECT experiment_id, key, n FROM experiments")}
    for eid, (_, _, key, n) in want.items():
        if stored.get(eid) != (key, n):
            raise StoreCorruptError(
                f"{path}: the experiments table does not match the stored configuration (experiment_id {eid} "
                f"{'is missing' if eid not in stored else 'differs'}); refused, nothing was written"
            )
    if len(stored) != len(want):
        eid = next(e for e in stored if e not in want)
        raise StoreCorruptError(
            f"{path}: the experiments table holds experiment_id {eid}, which the stored configuration does not "
            "define; refused, nothing was written"
        )
    # every row a trial and a method of the configuration: two passes over the key index, then the
    # first culprit
    for eid, method in db.execute("SELECT DISTINCT experiment_id, method FROM results"):
        w = want.get(eid)
        if w is None or method not in w[1]:
            what = (
                "no experiment of the stored configuration has this id"
                if w is None
                else "the experiment does not run this method"
            )
            rowid, trial = db.execute(
                "SELECT rowid, trial FROM results WHERE experiment_id = ? AND method = ? ORDER BY rowid LIMIT 1",
                (eid, method),
            ).fetchone()
            raise StoreCorruptError(
                f"{path}: {_row_name(rowid, eid, trial, method)}: {what}; refused, nothing was written"
            )
    for eid, last in db.execute("SELECT experiment_id, MAX(trial) FROM results GROUP BY 1"):
        n = want[eid][0]
        if not last < n:
            rowid, trial, method = db.execute(
                "SELECT rowid, trial, method FROM results WHERE experiment_id = ? AND trial >= ? ORDER BY rowid LIMIT 1",
                (eid, n),
            ).fetchone()
            raise StoreCorruptError(
                f"{path}: {_row_name(rowid, eid, trial, method)}: the experiment has trials 0-{n - 1}; "
                "refused, nothing was written"
            )


def _experiments(path, cfg: dict):
    try:
        return expand(cfg)
    except (ConfigError, KeyError, TypeError, ValueError, AttributeError) as exc:
        raise StoreCorruptError(
            f"{path}: the stored campaign configuration cannot be read by this hullnav ({type(exc).__name__}: "
            f"{_shown(str(exc), 80)}); refused, nothing was written"
        ) from None


def check_store(db, path, *, need_config: bool) -> dict | None:
    """Check an open store before it is used; return its configuration (None: none stored yet).

    In order: SQLite's ``PRAGMA quick_check`` (:class:`StoreCorruptError`), the schema — exactly the
    tables, columns, keys and indexes this version writes, nothing missing and nothing else (a
    table, column, index, view or trigger it does not know: :class:`StoreSchemaError`) —, the
    writing version (``meta.hullnav_version``: newer than this hullnav, :class:`StoreVersionError`),
    the stored configuration (valid JSON, its hash, readable by this version), the experiments table,
    every row (a trial and a method of the configuration) and every value (an integer or a number in
    the numeric columns, text in the text columns, JSON in ``indices`` and ``extra``, ``status`` ok or
    error: :class:`StoreCorruptError` naming the first bad row and counting the others).  Nothing is
    written.  ``need_config``: a store without a configuration is refused (a reader's check).
    """
    from .. import __version__

    try:
        problems = [r[0] for r in db.execute("PRAGMA quick_check(20)").fetchall()]
    except sqlite3.DatabaseError as exc:
        msg = describe(path, exc)
        raise (StoreCorruptError if "damaged" in msg else StoreError)(msg) from None
    if problems != ["ok"]:
        first = " ".join(str(problems[0]).split()) if problems else "no answer"
        more = f" (and {len(problems) - 1} more problems)" if len(problems) > 1 else ""
        raise StoreCorruptError(
            f"{path}: the results store is damaged (SQLite integrity check: {_shown(first, 120)}{more}); "
            "nothing was written — restore it from a copy, or choose another --out"
        )
    _check_schema(db, path)
    meta = {}
    for k, v in db.execute("SELECT key, value FROM meta"):
        meta[k] = v
    cfg_text = meta.get("config")
    if cfg_text is None:
        if need_config:
            raise StoreError(
                f"{path}: the store holds no campaign configuration (a run that never started, or not a hullnav store)"
            )
        _check_rows(db, path, None)
        return None
    version = meta.get("hullnav_version")
    if version is None:
        raise StoreCorruptError(
            f"{path}: the results store does not say which hullnav wrote it (meta.hullnav_version is missing); "
            "refused, nothing was written"
        )
    rel, ours = _release(str(version)), _release(__version__)
    if rel is not None and ours is not None and rel > ours:
        raise StoreVersionError(
            f"{path}: the results store was written by hullnav {_name(str(version), 30)}, newer than this "
            f"hullnav {__version__}; use that version (or newer) to resume or report it; refused, nothing was written"
        )
    try:
        cfg = json.loads(cfg_text)
    except (TypeError, ValueError):
        cfg = None
    if not isinstance(cfg, dict):
        raise StoreCorruptError(
            f"{path}: the stored campaign configuration is corrupt (not a JSON object); refused, nothing was written"
        )
    if meta.get("config_hash") != config_hash(cfg):
        raise StoreCorruptError(
            f"{path}: the stored campaign configuration does not match its hash (meta.config_hash): the store was "
            "edited or damaged; refused, nothing was written"
        )
    _check_rows(db, path, cfg)
    return cfg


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
        self.checked_config = None
        try:
            self.db = sqlite3.connect(str(self.path), timeout=60.0, isolation_level=None)
            if not fresh:  # an existing file: checked before anything is written (check_store)
                self.checked_config = check_store(self.db, self.path, need_config=not create)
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

    def done_trials(self, experiments=None) -> dict[int, set[int]]:
        """experiment id -> the set of its *complete* trials: those with a row for every method of
        the experiment (``experiments``: the campaign's, default the stored configuration's).

        What counts is the rows themselves, never the ``runs`` bookkeeping: a trial with a row
        missing (deleted, or lost) is not done, and ``--resume`` reruns it."""
        if experiments is None:
            cfg = self.config()
            experiments = [] if cfg is None else _experiments(self.path, cfg)
        want = {e.id: len(e.methods) for e in experiments}
        out: dict[int, set[int]] = {}
        # the store was checked (check_store): every row is one of a method of its experiment, and
        # the UNIQUE key holds each once, so a trial is complete when it has as many rows as methods
        for e, t, n in self.db.execute("SELECT experiment_id, trial, COUNT(*) FROM results GROUP BY 1, 2"):
            if e in want and n >= want[e]:
                out.setdefault(e, set()).add(t)
        return out

    def write(self, rows) -> None:
        """Insert whole trials' rows in one atomic transaction.

        A row whose (experiment, trial, method) is already stored is left as it is (``INSERT OR
        IGNORE``): a trial rerun because some of its rows were missing fills exactly those, and
        nothing already written is ever changed or duplicated."""
        with self.transaction():
            self.db.executemany(f"INSERT OR IGNORE INTO results VALUES ({', '.join('?' * (3 + len(COLUMNS)))})", rows)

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
