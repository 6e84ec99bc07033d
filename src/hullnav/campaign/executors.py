"""Where chunks of trials run: in this process, a local process pool, or a Dask cluster.

Every executor takes a list of :class:`Chunk` and calls ``on_done(chunk, rows)`` in the calling
process as each finishes (in completion order — the store does not care).  Infrastructure
failures (a worker process that dies, a Dask ``KilledWorker``) never lose trials: the chunk is
resubmitted, split into single trials after its first failure, and a single trial that keeps
killing its worker is recorded as an error row ("worker died") after ``max_attempts`` tries.

Local workers die with their parent: each is a direct child of the campaign process (the "spawn"
start method: a forkserver would sit between them, and its workers hold it alive) and, on Linux,
asks the kernel for ``SIGKILL`` when its parent dies (``prctl(PR_SET_PDEATHSIG)``); everywhere a
watchdog thread also waits on the pipe multiprocessing keeps to the parent (EOF when the parent
dies) and checks the parent pid.  So a ``kill -9`` of a run leaves no worker behind.
"""

from __future__ import annotations

import os
import re
import sys
import threading
from dataclasses import dataclass, field

from .trial import run_chunk


@dataclass
class Chunk:
    exp: dict
    trials: list[int]
    attempts: int = 0
    errors: list[str] = field(default_factory=list)

    @property
    def key(self) -> str:
        return f"hullnav-{self.exp['id']:x}-{self.trials[0]}-{self.trials[-1]}-{len(self.trials)}-{self.attempts}"


def default_workers() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def failed_rows(chunk: Chunk, message: str) -> list[tuple]:
    from .schema import COLUMNS

    rows = []
    for t in chunk.trials:
        for m in chunk.exp["methods"]:
            vals = {c: None for c in COLUMNS}
            vals.update(status="error", error=message)
            rows.append((int(chunk.exp["id"]), int(t), m, *[vals[c] for c in COLUMNS]))
    return rows


def _retry(chunk: Chunk, why: str, max_attempts: int) -> tuple[list[Chunk], list[tuple] | None]:
    """Chunks to resubmit after an infrastructure failure, or the error rows to record."""
    chunk.attempts += 1
    chunk.errors.append(why)
    if len(chunk.trials) > 1:  # split: find the culprit, keep the others
        return [Chunk(chunk.exp, [t], attempts=chunk.attempts) for t in chunk.trials], None
    if chunk.attempts >= max_attempts:
        return [], failed_rows(chunk, f"worker died {chunk.attempts} times running this trial ({why})")
    return [chunk], None


class InProcess:
    """Run every chunk in this process (``--workers 1``)."""

    name = "in-process"

    def __init__(self):
        self.workers = 1

    def run(self, cfg, chunks, on_done) -> None:
        for c in chunks:
            on_done(c, run_chunk(cfg, c.exp, c.trials))


#: How often (s) a worker's watchdog checks that its parent is alive, where it cannot wait on the
#: parent's pipe.
WATCHDOG_INTERVAL = 0.5


def _set_pdeathsig() -> bool:
    """Linux: ask for SIGKILL when the parent dies (``prctl(PR_SET_PDEATHSIG, SIGKILL)``)."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        import ctypes
        import signal

        libc = ctypes.CDLL(None, use_errno=True)
        pr_set_pdeathsig = 1
        return libc.prctl(pr_set_pdeathsig, int(signal.SIGKILL), 0, 0, 0) == 0
    except (OSError, AttributeError, ValueError):  # pragma: no cover - no libc / no prctl
        return False


def _parent_gone(parent_pid: int) -> bool:
    return os.getppid() != parent_pid


def _watchdog(parent_pid: int) -> None:
    import multiprocessing as mp

    parent = mp.parent_process()
    sentinel = None
    if parent is not None:
        try:
            sentinel = parent.sentinel
        except (ValueError, AttributeError):  # pragma: no cover
            sentinel = None
    if sentinel is not None:
        from multiprocessing.connection import wait

        while not _parent_gone(parent_pid):
            if wait([sentinel], timeout=WATCHDOG_INTERVAL * 10):
                break  # EOF on the parent's pipe: the parent is gone
    else:  # pragma: no cover - not a multiprocessing child
        import time

        while not _parent_gone(parent_pid):
            time.sleep(WATCHDOG_INTERVAL)
    os._exit(70)


def _exit_quietly() -> None:
    """A worker's last atexit step: flush and ``os._exit(0)``, as a forked worker always ends.  The
    interpreter's teardown after a spawned worker's last task does nothing useful here, and it
    would print nanobind's leak report for the cameras the trial caches at module level."""
    for f in (sys.stdout, sys.stderr):
        try:
            f.flush()
        except Exception:  # noqa: BLE001, S110 - a closed stream: nothing to flush
            pass
    os._exit(0)


def worker_init(parent_pid: int) -> None:
    """A local worker's initializer: die with the campaign process ``parent_pid`` (see the module
    docstring).  Never raises (a failing initializer would break the pool)."""
    try:
        import atexit

        atexit.register(_exit_quietly)
        _set_pdeathsig()
        if _parent_gone(parent_pid):  # it died before the request took effect
            os._exit(70)
        threading.Thread(target=_watchdog, args=(parent_pid,), name="hullnav-parent-watchdog", daemon=True).start()
    except Exception:  # noqa: BLE001 - pragma: no cover - the pool must still work
        pass


class ProcessPool:
    """A local process pool (``--workers N``; default: the usable cores)."""

    name = "process-pool"

    def __init__(self, workers: int | None = None, max_attempts: int = 3):
        self.workers = int(workers or default_workers())
        self.max_attempts = max_attempts

    def _pool(self):
        import multiprocessing as mp
        from concurrent.futures import ProcessPoolExecutor

        # "spawn": every worker a direct child of this process (so PR_SET_PDEATHSIG and the parent's
        # pipe refer to it); a forkserver's workers keep the forkserver alive after a kill -9 of this
        # process, and it them.
        return ProcessPoolExecutor(
            max_workers=self.workers,
            mp_context=mp.get_context("spawn"),
            initializer=worker_init,
            initargs=(os.getpid(),),
        )

    def run(self, cfg, chunks, on_done) -> None:
        """At most ``workers`` chunks are in flight, so after a worker dies exactly the chunks that
        were running are suspects: they are split and rerun one at a time to find the culprit."""
        from collections import deque
        from concurrent.futures import FIRST_COMPLETED, wait
        from concurrent.futures.process import BrokenProcessPool

        fresh = deque(chunks)
        suspects: deque[Chunk] = deque()
        pool = None
        breaks, progress_made = 0, False
        try:
            while fresh or suspects:
                if pool is None:
                    pool = self._pool()
                if suspects:  # one at a time, alone in the pool
                    c = suspects.popleft()
                    f = pool.submit(run_chunk, cfg, c.exp, c.trials)
                    try:
                        rows = f.result()
                    except BrokenProcessPool:
                        pool.shutdown(wait=True, cancel_futures=True)
                        pool = None
                        again, rows = _retry(c, "worker process died", self.max_attempts)
                        suspects.extendleft(reversed(again))
                        if rows:
                            on_done(c, rows)
                        continue
                    breaks = 0
                    on_done(c, rows)
                    continue
                futs: dict = {}
                broken = False
                while (fresh or futs) and not broken:
                    while fresh and len(futs) < self.workers and not broken:
                        c = fresh.popleft()
                        try:
                            futs[pool.submit(run_chunk, cfg, c.exp, c.trials)] = c
                        except BrokenProcessPool:
                            fresh.appendleft(c)
                            broken = True
                    if not futs:
                        break
                    done, _ = wait(list(futs), return_when=FIRST_COMPLETED)
                    for f in done:
                        c = futs.pop(f)
                        exc = f.exception()
                        if exc is None:
                            progress_made = True
                            on_done(c, f.result())
                        elif isinstance(exc, BrokenProcessPool):
                            broken = True
                            suspects.append(c)
                        else:  # pragma: no cover - run_chunk records trial errors itself
                            raise exc
                if broken:
                    breaks = 0 if progress_made else breaks + 1
                    if breaks >= 5:
                        raise RuntimeError(
                            "the local worker processes keep dying before finishing any "
                            "trial (5 times in a row); see the messages above"
                        )
                    progress_made = False
                    for f, c in futs.items():
                        if f.done() and f.exception() is None:
                            on_done(c, f.result())
                        else:
                            suspects.append(c)
                    pool.shutdown(wait=True, cancel_futures=True)
                    pool = None
                    # split the suspects (and count the failure against them)
                    split: deque[Chunk] = deque()
                    for c in suspects:
                        again, rows = _retry(c, "worker process died", self.max_attempts)
                        split.extend(again)
                        if rows:
                            on_done(c, rows)
                    suspects = split
        finally:
            if pool is not None:
                pool.shutdown(wait=True, cancel_futures=True)


_ADDRESS = re.compile(
    r"^(?:(?:tcp|tls|ucx|ws|wss)://)?(?:\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9._-]+)(?::(\d{1,5}))?/?$"
    r"|^inproc://[^\s]+$"
)


def check_scheduler_address(address: str) -> None:
    """Refuse what cannot be a Dask scheduler address (``[PROTOCOL://]HOST[:PORT]``) before
    connecting, with one line naming it."""
    m = _ADDRESS.match(address) if len(address) <= 300 else None
    if m is None or (m.group(1) is not None and not 0 < int(m.group(1)) < 65536):
        from .config import ConfigError

        shown = address if len(address) <= 80 else address[:77] + "..."
        raise ConfigError(
            f"--scheduler: {shown!r} is not a Dask scheduler address "
            "(expected [PROTOCOL://]HOST[:PORT], e.g. tcp://10.0.0.5:8786)"
        )


class Dask:
    """A dask.distributed cluster (``--scheduler ADDRESS``, or a Client/LocalCluster object).

    Dask itself reschedules the tasks of a worker that dies; a task whose workers keep dying
    (``KilledWorker``) is split and resubmitted here, so no trial is lost either way.
    """

    name = "dask"

    def __init__(self, scheduler, max_attempts: int = 3, timeout: float = 10.0):
        if isinstance(scheduler, str):
            check_scheduler_address(scheduler)
        try:
            from distributed import Client
        except ImportError:
            from .config import ConfigError

            raise ConfigError("--scheduler needs dask.distributed: pip install 'hullnav[distributed]'") from None
        self._own = False
        if isinstance(scheduler, Client):
            self.client = scheduler
        else:
            addr = getattr(scheduler, "scheduler_address", scheduler)
            try:
                self.client = Client(addr, timeout=timeout)
            except (OSError, ValueError, TypeError) as exc:
                from .config import ConfigError

                raise ConfigError(f"cannot reach the Dask scheduler at {addr}: {exc}") from None
            self._own = True
        self.max_attempts = max_attempts
        info = self.client.scheduler_info()
        self.workers = max(1, sum(w.get("nthreads", 1) for w in info.get("workers", {}).values()))
        self.address = getattr(self.client, "scheduler", None) and self.client.scheduler.address

    def run(self, cfg, chunks, on_done) -> None:
        from distributed import as_completed

        def submit(c):
            f = self.client.submit(run_chunk, cfg, c.exp, c.trials, key=c.key, pure=False, retries=1)
            futmap[f.key] = c
            return f

        futmap: dict[str, Chunk] = {}
        ac = as_completed([submit(c) for c in chunks])
        try:
            for f in ac:
                c = futmap.pop(f.key)
                if f.status == "finished":
                    rows = f.result()
                    f.release()
                    on_done(c, rows)
                    continue
                exc = f.exception()
                f.release()
                again, rows = _retry(c, f"{type(exc).__name__}: {exc}", self.max_attempts)
                for c2 in again:
                    ac.add(submit(c2))
                if rows:
                    on_done(c, rows)
        except BaseException:
            self.client.cancel([f for f in ac.futures] if hasattr(ac, "futures") else [])
            raise

    def close(self) -> None:
        if self._own:
            self.client.close()
