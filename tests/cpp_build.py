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
(measured: 57 s against 52 + 46 + 17 + ... s for the programs one by one): most of a build is the
front end's template instantiation for the core headers (about 60 s of CPU per translation unit with
GCC 12, whatever the program uses of it), which every separate translation unit pays again.
A :func:`prebuild` with extra flags that its flag set already has is the same build (the fuzz
driver's ``-fsanitize=float-cast-overflow`` is in :data:`SANITIZE`, so the driver is in the sanitizer
bundle).  A program's prologue (the preprocessor lines before its first declaration, ``#if`` blocks
included) goes to the bundle's file scope; an ``#include`` further down is allowed when the bundle
already includes that header at file scope (it is then a no-op).  A program that cannot be bundled
(any other ``#include`` after its first declaration, no ``main``, extra flags) is compiled on its own.
A program declared with ``prebuild(..., own_includes=True)`` (the README's C++ call,
tests/test_readme_snippet.py: a translation unit of its own cost 77-99 s of compiler CPU) comes
first in its bundle, its prologue and code before the other programs' prologues, so its code still
compiles against its own ``#include`` lines only.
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
# -fsanitize=float-cast-overflow: float -> integer casts out of range are UB that GCC's
# -fsanitize=undefined does not check by default (the fuzz driver's flag, now every sanitized
# program's, so the driver goes into the sanitizer bundle).  -g1: line tables and function names,
# what a sanitizer report needs; the full -g (variables, var-tracking) cost compiler time and no check.
# -Og, not -O1: the same instrumentation (every ASan/UBSan check is inserted whatever the level, and
# fewer optimisations can only leave more of them in place) for 36 % less compiler time: the
# sanitizer bundle took 149 s of CPU at -Og against 233 s at -O1 (GCC 12, the same bundle, one after
# the other at load 4-7, 2026-12-18); its programs run 1.5-2x slower (about 1.3 s more in all).  The
# plain bundle keeps the on-board -O2 (its warnings depend on the optimiser).
SANITIZE = [
    "-fsanitize=address,undefined",
    "-fsanitize=float-cast-overflow",
    "-fno-sanitize-recover=all",
    "-fno-omit-frame-pointer",
    "-Og",
    "-g1",
]


def _is_gcc() -> bool:
    try:
        out = subprocess.run([CXX, "--version"], capture_output=True, text=True, timeout=30).stdout
    except (OSError, subprocess.SubprocessError):
        return False
    return "clang" not in out.lower() and (
        "gcc" in out.lower() or "g++" in out.lower() or "free software" in out.lower()
    )


if _is_gcc():
    # GCC 12 at -O1/-Og with the sanitizers reports a false positive inside Eigen's assignment evaluator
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
_first: set[str] = set()  # file names of the bundled programs that see only their own includes (own_includes)
#: (key, wall seconds, CPU seconds) of every compile this run, in completion order (the suite's build log)
compiled: list[tuple[tuple, float, float]] = []


def _extra(sanitize: bool, extra) -> tuple:
    """``extra`` less the flags its flag set already has (so that e.g. the fuzz driver's
    ``-fsanitize=float-cast-overflow`` build is the sanitizer bundle's)."""
    base = set(FLAGS) | (set(SANITIZE) if sanitize else set())
    return tuple(f for f in (extra or ()) if f not in base)


def _key(source: Path, sanitize: bool, extra) -> tuple:
    return (str(Path(source).resolve()), bool(sanitize), _extra(sanitize, extra), CXX)


def _cache_dir() -> Path:
    global _dir
    with _lock:
        if _dir is None:
            import tempfile

            _dir = Path(tempfile.mkdtemp(prefix="hullnav-cpp-"))
            import atexit

            atexit.register(shutil.rmtree, _dir, True)
        return _dir


def scratch_dir(name: str) -> Path:
    """A folder of its own inside this run's build directory (removed at exit), for generated
    program sources (a bundled program's folder goes on the bundle's include path)."""
    d = _cache_dir() / name
    d.mkdir(parents=True, exist_ok=True)
    return d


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
    extra = list(_extra(sanitize, extra))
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


def prebuild(source: Path, sanitize: bool = False, extra: list[str] | None = None, own_includes: bool = False) -> None:
    """Declare (at import) a build that this test module will ask for: compiled in the background
    once collection ends, if any of the module's tests were collected.  A build without extra flags
    goes into the bundle of its flag set; ``own_includes=True`` puts it first there, its prologue and
    its code before any other program's prologue, so that its code compiles against its own
    ``#include`` lines only (and the bundle's base headers ``<cstdio>``, ``<cstring>``,
    ``<type_traits>`` and the programs' ``#define`` lines), as it would on its own."""
    caller = sys._getframe(1).f_globals.get("__file__", "")
    extra = _extra(sanitize, extra)
    if not extra:
        _programs.add(Path(source).name)  # goes into the bundle of its flag set
        if own_includes:
            _first.add(Path(source).name)
    _registered.setdefault((str(Path(source).resolve()), bool(sanitize), extra), str(caller))


def modules_with_builds() -> set[str]:
    """The test modules that declared builds (program_fixture or prebuild)."""
    return {str(Path(m).resolve()) for m in _registered.values()}


_DIRECTIVE = re.compile(r"\s*#\s*(\w+)")
#: the directives a program's prologue (what goes to the bundle's file scope) may hold
_PROLOGUE_DIRECTIVES = {"include", "define", "undef", "pragma", "if", "ifdef", "ifndef", "elif", "else", "endif"}
#: what every bundle includes at file scope before the programs' own prologues
_BUNDLE_BASE = ["#include <cstdio>", "#include <cstring>", "#include <type_traits>"]


def _scan(source: Path) -> tuple[list[tuple[int, str]], list[str]] | None:
    """A program's prologue, the preprocessor lines before its first declaration, each with its
    conditional depth (``#if`` nesting), and the ``#include`` lines further down; None when it cannot
    go into a bundle (no ``main``, a prologue that ends inside an ``#if``, a continued directive)."""
    text = Path(source).read_text()
    body = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
    lines = [ln.split("//", 1)[0].rstrip() for ln in body.splitlines()]
    head, depth, pro = 0, 0, []
    while head < len(lines):
        ln = lines[head].strip()
        if ln:
            m = _DIRECTIVE.match(ln)
            if not m or m.group(1) not in _PROLOGUE_DIRECTIVES:
                break
            if ln.endswith("\\"):
                return None
            d = m.group(1)
            if d == "endif" or d in ("elif", "else"):
                depth -= 1
            if depth < 0:
                return None
            pro.append((depth, ln))
            if d in ("if", "ifdef", "ifndef", "elif", "else"):
                depth += 1
        head += 1
    if depth != 0 or not re.search(r"\bint\s+main\s*\(", body):
        return None
    later = [ln.strip() for ln in lines[head:] if re.match(r"\s*#\s*include\b", ln)]
    return pro, later


def _prologue(source: Path) -> list[str] | None:
    """The preprocessor lines before a program's first declaration (``#pragma`` dropped), or None
    when the program cannot go into a bundle at all (see :func:`_scan`; an ``#include`` further
    down is judged by :func:`bundle_group`)."""
    scan = _scan(source)
    if scan is None:
        return None
    return [ln for _, ln in scan[0] if not _DIRECTIVE.match(ln).group(1) == "pragma"]


def _norm_include(line: str) -> str:
    return re.sub(r"^#\s*include\s*", "#include ", line.strip())


def bundle_group(sources) -> list[Path]:
    """The programs of ``sources`` that go into one bundle: those with a prologue whose every
    ``#include`` after the first declaration is one the bundle already includes at file scope (so it
    is a no-op there, as a second inclusion of a guarded header is; e.g. the README program's
    ``<cstdio>`` after its code)."""
    group = bundle_order(s for s in sources if _scan(Path(s)) is not None)

    def includes(s):
        return {_norm_include(ln) for d, ln in _scan(s)[0] if d == 0 and _DIRECTIVE.match(ln).group(1) == "include"}

    while True:
        base = {_norm_include(ln) for ln in _BUNDLE_BASE}
        scope, first = set(base), set(base)
        for s in group:
            scope |= includes(s)
        keep = []
        for s in group:
            if s.name in _first:  # at its code, the file scope holds its own and the earlier first ones'
                first |= includes(s)
            if all(_norm_include(ln) in (first if s.name in _first else scope) for ln in _scan(s)[1]):
                keep.append(s)
        if keep == group:
            return group
        group = keep


def bundle_order(sources) -> list[Path]:
    """The programs in the order of their bundle: the ``own_includes`` ones first, then by path."""
    return sorted((Path(s) for s in sources), key=lambda s: (s.name not in _first, str(s.resolve())))


def bundle_source(sources: list[Path], path: Path) -> Path:
    """Write the bundle translation unit of ``sources`` (see the module docstring)."""
    scans = [_scan(Path(src)) for src in sources]
    # the unconditional macros first (they configure the headers, e.g. EIGEN_RUNTIME_NO_MALLOC), then
    # the base headers, then each program's prologue in order (conditional blocks kept as written,
    # each unconditional #include once), all at file scope: the programs' own includes inside their
    # namespaces are then no-ops.  The own_includes programs (bundle_order puts them first) each have
    # their prologue and then their namespace before the others' prologues.
    out = ["// generated by tests/cpp_build.py: the C++ test programs as one translation unit"]
    defines: list[str] = []
    for pro, _ in scans:
        for d, ln in pro:
            if d == 0 and _DIRECTIVE.match(ln).group(1) == "define" and ln not in defines:
                defines.append(ln)
    out += defines
    out += _BUNDLE_BASE
    seen = {_norm_include(ln) for ln in _BUNDLE_BASE}
    names: list[str] = []

    def program(i, src):
        names.append(Path(src).stem)
        out.append(f'namespace hullnav_bundle_{i} {{\n#include "{Path(src).resolve()}"\n}}')

    n_first = 0
    while n_first < len(sources) and Path(sources[n_first]).name in _first:
        n_first += 1
    for i, (pro, _) in enumerate(scans):
        for d, ln in pro:
            kind = _DIRECTIVE.match(ln).group(1)
            if kind == "pragma" or (d == 0 and kind == "define"):
                continue
            if d == 0 and kind == "include":
                if _norm_include(ln) in seen:
                    continue
                seen.add(_norm_include(ln))
            out.append(ln)
        if i < n_first:
            program(i, sources[i])
    for i in range(n_first, len(sources)):
        program(i, sources[i])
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
            group = bundle_group(sorted({s for s, sn, ex in todo if sn == san and not ex and s.name in _programs}))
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
