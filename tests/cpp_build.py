"""Build helper for the header-only C++ tests: compiles a test program against the headers alone.

The flags are the on-board profile: C++17, all warnings as errors, no exceptions.  Programs can be
built a second time under AddressSanitizer and UndefinedBehaviorSanitizer.

Every build is cached for the whole test run, keyed by (source, sanitizers, extra flags, compiler):
a program compiles exactly once per flag set per run, however many modules, fixtures or
parametrizations ask for it.  The programs named by :func:`program_fixture` (and by
:func:`prebuild`) are compiled in the background, in parallel, as soon as collection ends
(conftest's ``pytest_collection_finish`` calls :func:`start_prebuilds`), so the compiler runs
while the Python tests do.  ``HULLNAV_TEST_BUILD_JOBS`` sets how many compilers run at once
(default: the usable cores).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import threading
import time
import zlib
from concurrent.futures import Future, ThreadPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
INCLUDE = ROOT / "cpp" / "include"
CXX = os.environ.get("CXX", "g++")

FLAGS = ["-std=c++17", "-O2", "-Wall", "-Wextra", "-Werror", "-fno-exceptions", "-pedantic"]
SANITIZE = ["-fsanitize=address,undefined", "-fno-sanitize-recover=all", "-fno-omit-frame-pointer", "-O1", "-g"]


def eigen_include() -> Path:
    """Eigen's headers, from cmeel-eigen (PyPI) or the system."""
    for p in sys.path:
        cand = Path(p) / "cmeel.prefix" / "include" / "eigen3"
        if (cand / "Eigen" / "Core").exists():
            return cand
    for cand in (Path("/usr/include/eigen3"), Path("/usr/local/include/eigen3")):
        if (cand / "Eigen" / "Core").exists():
            return cand
    raise RuntimeError("Eigen headers not found: pip install cmeel-eigen")


def have_compiler() -> bool:
    return shutil.which(CXX) is not None


# --------------------------------------------------------------------------------------------
# the per-run build cache

_lock = threading.Lock()
_builds: dict[tuple, Future] = {}          # key -> Future[Path]
_pool: ThreadPoolExecutor | None = None
_dir: Path | None = None
_registered: dict[tuple, str] = {}         # (source, sanitize, extra) -> file of the test module that needs it
_running: set[subprocess.Popen] = set()
#: (key, seconds) of every compile this run, in completion order (the suite's build log)
compiled: list[tuple[tuple, float]] = []


def _key(source: Path, sanitize: bool, extra) -> tuple:
    return (str(Path(source).resolve()), bool(sanitize), tuple(extra or ()), CXX)


def _cache_dir() -> Path:
    global _dir
    with _lock:
        if _dir is None:
            import tempfile

            _dir = Path(tempfile.mkdtemp(prefix="hullnav-cpp-"))
            import atexit

            atexit.register(shutil.rmtree, _dir, True)
        return _dir


def _compile(source: Path, exe: Path, sanitize: bool, extra) -> Path:
    exe.parent.mkdir(parents=True, exist_ok=True)
    cmd = [CXX, *FLAGS, *(SANITIZE if sanitize else []), "-I", str(INCLUDE), "-isystem", str(eigen_include()),
           *(extra or []), str(source), "-o", str(exe), "-pthread"]
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    with _lock:
        _running.add(proc)
    try:
        _, stderr = proc.communicate()
    finally:
        with _lock:
            _running.discard(proc)
    if proc.returncode != 0:
        raise AssertionError(f"compile failed: {' '.join(cmd)}\n{stderr}")
    compiled.append((_key(source, sanitize, extra), time.perf_counter() - t0))
    return exe


def _exe_name(source: Path, sanitize: bool, extra) -> str:
    tag = f"-{zlib.crc32(' '.join(extra).encode()):08x}" if extra else ""
    return Path(source).stem + tag + ("_san" if sanitize else "")


def _submit(source: Path, sanitize: bool, extra, out_dir: Path | None, background: bool) -> Future:
    key = _key(source, sanitize, extra)
    with _lock:
        fut = _builds.get(key)
        if fut is not None:
            return fut
        fut = _builds[key] = Future()
    exe = (out_dir if out_dir is not None else _cache_dir()) / _exe_name(source, sanitize, extra)

    def job():
        if not fut.set_running_or_notify_cancel():
            return
        try:
            fut.set_result(_compile(Path(source), exe, sanitize, extra))
        except BaseException as exc:  # noqa: BLE001 - re-raised by whoever waits for this build
            fut.set_exception(exc)

    if background:
        _executor().submit(job)
    else:
        job()
    return fut


def _executor() -> ThreadPoolExecutor:
    global _pool
    with _lock:
        if _pool is None:
            try:
                cores = len(os.sched_getaffinity(0))
            except AttributeError:  # pragma: no cover - not Linux
                cores = os.cpu_count() or 1
            jobs = int(os.environ.get("HULLNAV_TEST_BUILD_JOBS", cores))
            _pool = ThreadPoolExecutor(max_workers=max(1, jobs), thread_name_prefix="cpp-build")
        return _pool


def build(source: Path, out_dir: Path, sanitize: bool = False, extra: list[str] | None = None) -> Path:
    """The executable of ``source`` built with the on-board flags (plus the sanitizers, plus
    ``extra``); compiled at most once per run: a second call with the same arguments (any
    ``out_dir``) returns the first build, waiting for it if it is still compiling."""
    return _submit(source, sanitize, extra, out_dir, background=False).result()


def prebuild(source: Path, sanitize: bool = False, extra: list[str] | None = None) -> None:
    """Declare (at import) a build that this test module will ask for: compiled in the background
    once collection ends, if any of the module's tests were collected."""
    caller = sys._getframe(1).f_globals.get("__file__", "")
    _registered.setdefault((str(Path(source).resolve()), bool(sanitize), tuple(extra or ())), str(caller))


def modules_with_builds() -> set[str]:
    """The test modules that declared builds (program_fixture or prebuild)."""
    return {str(Path(m).resolve()) for m in _registered.values()}


def start_prebuilds(module_files) -> int:
    """Start the background builds declared by the given test modules; returns how many."""
    if not have_compiler():
        return 0
    wanted = {str(Path(f).resolve()) for f in module_files}
    n = 0
    # the slowest first (sanitizer builds, then the bigger sources), so the pool drains evenly
    order = sorted(_registered.items(), key=lambda kv: (not kv[0][1], -Path(kv[0][0]).stat().st_size))
    for (src, san, extra), mod in order:
        if str(Path(mod).resolve()) in wanted:
            _submit(Path(src), san, list(extra), None, background=True)
            n += 1
    return n


def shutdown() -> None:
    """End of the run: drop the builds nobody asked for yet and stop the compilers still running
    (a run stopped early, e.g. by -x, does not wait for them)."""
    with _lock:
        pool, procs = _pool, list(_running)
    if pool is not None:
        pool.shutdown(wait=False, cancel_futures=True)
    for proc in procs:
        proc.kill()


def program_fixture(source: Path):
    """A module-scoped pytest fixture: `source` built twice, with the on-board flags and again under
    AddressSanitizer + UndefinedBehaviorSanitizer (test ids `plain` and `sanitizers`).  Both builds
    come from the per-run cache (compiled in the background from the end of collection)."""
    import pytest

    caller = sys._getframe(1).f_globals.get("__file__", "")
    for san in (False, True):
        _registered.setdefault((str(Path(source).resolve()), san, ()), str(caller))

    @pytest.fixture(scope="module", params=[False, True], ids=["plain", "sanitizers"])
    def exe(request):
        return _submit(source, request.param, None, None, background=False).result()

    return exe


def run(exe: Path, *args: str, input: str | None = None) -> str:
    env = dict(os.environ, ASAN_OPTIONS="detect_leaks=1:abort_on_error=1", UBSAN_OPTIONS="print_stacktrace=1")
    res = subprocess.run([str(exe), *args], capture_output=True, text=True, input=input, env=env, timeout=300)
    if res.returncode != 0:
        raise AssertionError(f"{exe.name} exited {res.returncode}\nstdout:\n{res.stdout}\nstderr:\n{res.stderr}")
    return res.stdout
