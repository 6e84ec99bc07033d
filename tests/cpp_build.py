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

The test programs of :func:`program_fixture` are not compiled one by one: every such program the
collected modules need is compiled into **one bundle** per flag set (plain, sanitizers), a single
translation unit that includes each program inside its own namespace and dispatches on the name it
is run as (busybox-style symlinks ``test_engine`` -> ``unit_bundle``).  Every program includes the
same core headers, so one bundle costs about as much compiler time as the biggest program alone
(measured: 57 s against 52 + 46 + 17 + ... s for the programs one by one).  A program that cannot be
bundled (an ``#include`` after its first declaration, no ``main``) is compiled on its own.
``HULLNAV_TEST_NO_BUNDLE=1`` compiles every program separately (to find which one breaks a bundle).
"""

from __future__ import annotations

import os
import re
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


def _is_gcc() -> bool:
    try:
        out = subprocess.run([CXX, "--version"], capture_output=True, text=True, timeout=30).stdout
    except (OSError, subprocess.SubprocessError):
        return False
    return "clang" not in out.lower() and (
        "gcc" in out.lower() or "g++" in out.lower() or "free software" in out.lower()
    )


if _is_gcc():
    # GCC 12 at -O1 with the sanitizers reports a false positive inside Eigen's assignment evaluator
    # (AssignEvaluator.h: 'srcEvaluator' may be used uninitialized) once enough of the core is
    # inlined into one translation unit (the sanitizer bundle, the fuzz driver); not a defect of
    # ours, and the plain build keeps -Wmaybe-uninitialized.
    SANITIZE.append("-Wno-maybe-uninitialized")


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
_builds: dict[tuple, Future] = {}  # key -> Future[Path]
_pool: ThreadPoolExecutor | None = None
_dir: Path | None = None
_registered: dict[tuple, str] = {}  # (source, sanitize, extra) -> file of the test module that needs it
_running: set[subprocess.Popen] = set()
_programs: set[str] = set()  # file names of the program_fixture programs (bundled)
#: (key, wall seconds, CPU seconds) of every compile this run, in completion order (the suite's build log)
compiled: list[tuple[tuple, float, float]] = []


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
    cmd = [
        CXX,
        *FLAGS,
        *(SANITIZE if sanitize else []),
        "-I",
        str(INCLUDE),
        "-isystem",
        str(eigen_include()),
        *(extra or []),
        str(source),
        "-o",
        str(exe),
        "-pthread",
    ]
    t0 = time.perf_counter()
    import tempfile

    with tempfile.TemporaryFile(mode="w+") as err:
        proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=err, text=True)
        with _lock:
            _running.add(proc)
        try:
            # wait4: the compiler's own CPU time (load-independent, unlike the wall time)
            _, status, usage = os.wait4(proc.pid, 0)
            proc.returncode = os.waitstatus_to_exitcode(status)
        finally:
            with _lock:
                _running.discard(proc)
        err.seek(0)
        stderr = err.read()
    if proc.returncode != 0:
        raise AssertionError(f"compile failed: {' '.join(cmd)}\n{stderr}")
    compiled.append((_key(source, sanitize, extra), time.perf_counter() - t0, usage.ru_utime + usage.ru_stime))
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
    return _start(fut, source, sanitize, extra, out_dir, background)


def _start(fut: Future, source: Path, sanitize: bool, extra, out_dir: Path | None, background: bool) -> Future:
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
    if not extra:
        _programs.add(Path(source).name)  # goes into the bundle of its flag set
    _registered.setdefault((str(Path(source).resolve()), bool(sanitize), tuple(extra or ())), str(caller))


def modules_with_builds() -> set[str]:
    """The test modules that declared builds (program_fixture or prebuild)."""
    return {str(Path(m).resolve()) for m in _registered.values()}


_PRE = re.compile(r"\s*(#\s*(include|define|pragma)\b.*)?$")


def _prologue(source: Path) -> list[str] | None:
    """The preprocessor lines before a program's first declaration, or None when the program cannot
    go into a bundle (an #include further down, or no ``main``)."""
    text = Path(source).read_text()
    body = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
    lines = [ln.split("//", 1)[0].rstrip() for ln in body.splitlines()]
    head = 0
    while head < len(lines) and _PRE.fullmatch(lines[head]):
        head += 1
    if any(re.match(r"\s*#\s*include\b", ln) for ln in lines[head:]):
        return None
    if not re.search(r"\bint\s+main\s*\(", body):
        return None
    return [ln.strip() for ln in lines[:head] if ln.strip() and not ln.strip().startswith("#pragma")]


def bundle_source(sources: list[Path], path: Path) -> Path:
    """Write the bundle translation unit of ``sources`` (see the module docstring)."""
    pre: list[str] = []
    for src in sources:
        for ln in _prologue(src) or []:
            if ln not in pre:
                pre.append(ln)
    # macros first (they configure the headers, e.g. EIGEN_RUNTIME_NO_MALLOC), then every header once
    # at file scope so the programs' own includes inside their namespaces are no-ops
    out = ["// generated by tests/cpp_build.py: the C++ test programs as one translation unit"]
    out += [ln for ln in pre if ln.startswith("#define")]
    out += ["#include <cstdio>", "#include <cstring>", "#include <type_traits>"]
    out += [ln for ln in pre if not ln.startswith("#define")]
    names = []
    for i, src in enumerate(sources):
        names.append(Path(src).stem)
        out.append(f'namespace hullnav_bundle_{i} {{\n#include "{Path(src).resolve()}"\n}}')
    out.append("""
template <class F> static int hullnav_bundle_call(F f, int argc, char** argv) {
  if constexpr (std::is_invocable_v<F, int, char**>) return f(argc, argv);
  else { (void)argc; (void)argv; return f(); }
}
int main(int argc, char** argv) {
  const char* base = std::strrchr(argv[0], '/');
  base = base ? base + 1 : argv[0];
  std::size_t len = std::strlen(base);
  if (len > 4 && std::strcmp(base + len - 4, "_san") == 0) len -= 4;""")
    for i, name in enumerate(names):
        out.append(
            f'  if (len == {len(name)} && std::strncmp(base, "{name}", len) == 0) '
            f"return hullnav_bundle_call(hullnav_bundle_{i}::main, argc, argv);"
        )
    out.append(
        '  std::fprintf(stderr, "unit_bundle: run me as one of the bundled programs, not %s\\n", base);\n'
        "  return 2;\n}\n"
    )
    path.write_text("\n".join(out))
    return path


def _start_bundle(sources: list[Path], sanitize: bool) -> None:
    """Compile ``sources`` as one bundle; each program's build future resolves to its symlink."""
    cache = _cache_dir()
    tag = "_san" if sanitize else ""
    src = bundle_source(sources, cache / f"unit_bundle{tag}.cpp")
    exe = cache / f"unit_bundle{tag}"
    futs = []
    with _lock:
        for s in sources:
            key = _key(s, sanitize, ())
            if key not in _builds:
                _builds[key] = Future()
                futs.append((s, _builds[key]))
    if not futs:
        return

    def job():
        live = [(s, f) for s, f in futs if f.set_running_or_notify_cancel()]
        try:
            dirs = sorted({str(Path(s).resolve().parent) for s in sources})
            _compile(src, exe, sanitize, [f for d in dirs for f in ("-I", d)])
        except BaseException as exc:  # noqa: BLE001 - re-raised by whoever waits for these builds
            for _, f in live:
                f.set_exception(exc)
            return
        for s, f in live:
            link = cache / (Path(s).stem + tag)
            link.unlink(missing_ok=True)
            link.symlink_to(exe.name)
            f.set_result(link)

    _executor().submit(job)


def start_prebuilds(module_files) -> int:
    """Start the background builds declared by the given test modules; returns how many."""
    if not have_compiler():
        return 0
    wanted = {str(Path(f).resolve()) for f in module_files}
    todo = [
        (Path(src), san, extra) for (src, san, extra), mod in _registered.items() if str(Path(mod).resolve()) in wanted
    ]
    n = 0
    if os.environ.get("HULLNAV_TEST_NO_BUNDLE") != "1":
        for san in (True, False):  # the sanitizer bundle first: the slowest build
            group = sorted(
                {s for s, sn, ex in todo if sn == san and not ex and s.name in _programs and _prologue(s) is not None}
            )
            if len(group) > 1:
                _start_bundle(group, san)
                n += 1
                todo = [t for t in todo if not (t[1] == san and not t[2] and t[0] in group)]
    # the rest: the slowest first (sanitizer builds, then the bigger sources), so the pool drains evenly
    for src, san, extra in sorted(todo, key=lambda t: (not t[1], -t[0].stat().st_size)):
        _submit(src, san, list(extra), None, background=True)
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
    _programs.add(Path(source).name)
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
