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

import cpp_build  # noqa: E402


def pytest_collection_modifyitems(items):
    """The modules that need C++ builds run last, so their builds compile while the rest runs."""
    cpp = cpp_build.modules_with_builds()
    items.sort(key=lambda item: str(Path(item.path).resolve()) in cpp)


def pytest_collection_finish(session):
    """Compile the C++ test programs of the collected modules in the background, once each."""
    cpp_build.start_prebuilds({str(item.path) for item in session.items})


def pytest_sessionfinish(session):
    cpp_build.shutdown()


def pytest_terminal_summary(terminalreporter):
    if cpp_build.compiled:
        secs = sum(s for _, s in cpp_build.compiled)
        terminalreporter.write_line(f"C++ test programs: {len(cpp_build.compiled)} builds "
                                    f"({len({k for k, _ in cpp_build.compiled})} distinct), {secs:.0f} s of compiler time")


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
