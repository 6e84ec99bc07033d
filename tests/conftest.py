"""Shared fixtures."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

TESTS = Path(__file__).parent
sys.path.insert(0, str(TESTS))  # for cpp_build and the test-only campaign trials (campaign_trials)
# campaign workers (process pools, Dask, CLI subprocesses) resolve "campaign_trials:..." too
os.environ["PYTHONPATH"] = os.pathsep.join([str(TESTS), *filter(None, [os.environ.get("PYTHONPATH")])])

import campaign_trials  # noqa: E402,F401  (registers the test-only trial functions)
import cpp_build  # noqa: E402

#: The integration checks: whole-system runs that take minutes (cross-compiled flight targets under
#: emulation, real Basilisk simulations, an outside CMake project against the installed package).
#: They carry the ``integration`` marker, run after every unit test, and are timed on their own:
#: ``pytest -m "not integration"`` runs the unit tests alone.  A single test of a unit module can
#: carry the marker itself (tests/test_calibration.py: the chessboard study's headline, a whole study
#: on the real photographs).
INTEGRATION = {"test_flight.py", "test_basilisk.py", "test_cmake_package.py"}


def pytest_configure(config):
    config.addinivalue_line(
        "markers",
        "integration: a whole-system check (flight targets, Basilisk, CMake consumer); timed apart from the unit tests",
    )


def pytest_collection_modifyitems(items):
    """Unit tests first, integration checks last; among the unit tests the modules that need C++
    builds run last, so their builds compile (in the background) while the rest runs."""
    cpp = cpp_build.modules_with_builds()
    for item in items:
        if Path(item.path).name in INTEGRATION:
            item.add_marker(pytest.mark.integration)
    items.sort(
        key=lambda item: (item.get_closest_marker("integration") is not None, str(Path(item.path).resolve()) in cpp)
    )


class _Timing:
    """Wall time of the unit tests and of the integration checks, each measured on its own."""

    def __init__(self):
        self.start = {}  # group -> first test start (perf_counter)
        self.end = {}  # group -> last test end
        self.count = {}

    def group(self, item) -> str:
        return "integration" if item.get_closest_marker("integration") else "unit"

    def report(self, tr):
        parts = [
            f"{g} tests: {self.count[g]} in {self.end[g] - self.start[g]:.0f} s wall"
            for g in ("unit", "integration")
            if g in self.start
        ]
        if parts:
            tr.write_line("; ".join(parts) + " (unit: from the first test to the last unit test, C++ builds included)")


_timing = _Timing()


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item, nextitem):
    import time

    g = _timing.group(item)
    _timing.start.setdefault(g, time.perf_counter())
    yield
    _timing.end[g] = time.perf_counter()
    _timing.count[g] = _timing.count.get(g, 0) + 1


def pytest_collection_finish(session):
    """Compile the C++ test programs of the collected modules in the background, once each."""
    cpp_build.start_prebuilds({str(item.path) for item in session.items})


def pytest_sessionfinish(session):
    cpp_build.shutdown()


def pytest_terminal_summary(terminalreporter):
    if cpp_build.compiled:
        wall = sum(w for _, w, _ in cpp_build.compiled)
        cpu = sum(c for _, _, c in cpp_build.compiled)
        terminalreporter.write_line(
            f"C++ test programs: {len(cpp_build.compiled)} builds "
            f"({len({k for k, _, _ in cpp_build.compiled})} distinct), "
            f"{cpu:.0f} s of compiler CPU time ({wall:.0f} s of compiler wall time)"
        )
        for key, w, c in cpp_build.compiled:
            name = Path(key[0]).name + (" (sanitizers)" if key[1] else "")
            terminalreporter.write_line(f"  {name}: {c:.0f} s compiler CPU, {w:.0f} s wall")
    _timing.report(terminalreporter)
    import resource

    # CPU time of this process and of its reaped children (the compilers, the C++ test programs, CLI
    # subprocesses, process pools): load-independent, unlike the wall times
    me, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    total = me.ru_utime + me.ru_stime + kids.ru_utime + kids.ru_stime
    compiler = sum(c for _, _, c in cpp_build.compiled)
    terminalreporter.write_line(
        f"CPU time: {total:.0f} s in all, {compiler:.0f} s compiler, {total - compiler:.0f} s the tests "
        "(Python, the test programs, subprocesses)"
    )


@pytest.fixture
def run_cli(capsys):
    """Run ``hullnav ARGS`` in-process; returns (exit code, stdout, stderr)."""
    from hullnav.cli import main

    def run(*args):
        try:
            code = main([str(a) for a in args])
        except SystemExit as exc:  # argparse
            code = exc.code
        out, err = capsys.readouterr()
        return code, out, err

    return run


@pytest.fixture
def write_csv(tmp_path):
    def write(text: str, name: str = "points.csv") -> Path:
        p = tmp_path / name
        p.write_text(text)
        return p

    return write
