"""Shared fixtures."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))  # for cpp_build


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
