"""The formatters and the linter pass on the whole tree: ``ruff check`` and ``ruff format --check`` on
the Python (configuration: ``[tool.ruff]`` in pyproject.toml), ``clang-format --dry-run --Werror`` on
the C++ (``.clang-format``). Each test skips, naming the package, when its tool is not installed (both
are in the ``test`` extra). The packaging of the optional pieces is checked here too."""

from __future__ import annotations

import importlib.util
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CPP_DIRS = ["cpp", "src/bindings", "tests/cpp", "examples", "benchmarks"]
CPP_SUFFIXES = {".hpp", ".cpp", ".h", ".cc"}


def _ruff() -> list[str] | None:
    if importlib.util.find_spec("ruff") is not None:
        return [sys.executable, "-m", "ruff"]
    exe = shutil.which("ruff")
    return [exe] if exe else None


def _clang_format() -> str | None:
    if importlib.util.find_spec("clang_format") is not None:
        import clang_format

        exe = clang_format.get_executable("clang-format")
        if Path(exe).exists():
            return exe
    return shutil.which("clang-format")


RUFF = _ruff()
CLANG_FORMAT = _clang_format()
needs_ruff = pytest.mark.skipif(
    RUFF is None, reason="ruff is not installed (pip install ruff; it is in the test extra)"
)
needs_clang_format = pytest.mark.skipif(
    CLANG_FORMAT is None, reason="clang-format is not installed (pip install clang-format; it is in the test extra)"
)


def _run(cmd: list[str]) -> subprocess.CompletedProcess:
    return subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=300)


def _tail(text: str, lines: int = 60) -> str:
    return "\n".join(text.strip().splitlines()[-lines:])


@needs_ruff
def test_ruff_check():
    res = _run([*RUFF, "check", "--no-cache", "--output-format", "concise", "."])
    assert res.returncode == 0, f"ruff check found problems (ruff check --fix . repairs some):\n{_tail(res.stdout)}"


@needs_ruff
def test_ruff_format():
    res = _run([*RUFF, "format", "--no-cache", "--check", "."])
    assert res.returncode == 0, f"files to reformat (ruff format .):\n{_tail(res.stdout)}"


def cpp_files() -> list[Path]:
    return sorted(p for d in CPP_DIRS for p in (ROOT / d).rglob("*") if p.suffix in CPP_SUFFIXES and p.is_file())


def test_cpp_files_found():
    names = {p.relative_to(ROOT).as_posix() for p in cpp_files()}
    assert {"cpp/include/hullnav/engine.hpp", "src/bindings/module.cpp", "examples/onboard.cpp"} <= names


@needs_clang_format
def test_clang_format():
    files = [str(p.relative_to(ROOT)) for p in cpp_files()]
    res = _run([CLANG_FORMAT, "--style=file", "--dry-run", "--Werror", *files])
    bad = sorted({line.split(":")[0] for line in res.stderr.splitlines() if ": error:" in line})
    assert res.returncode == 0, (
        f"clang-format would change {len(bad)} files (clang-format -i FILE): {', '.join(bad)}\n{_tail(res.stderr, 30)}"
    )


def test_optional_dependencies():
    """matplotlib is the plot extra, not a base dependency; the test extra brings every tool its tests use."""
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    names = lambda reqs: {r.split(";")[0].split("[")[0].split(">")[0].split("<")[0].split("=")[0].strip() for r in reqs}  # noqa: E731
    extras = project["optional-dependencies"]
    assert "matplotlib" not in names(project["dependencies"])
    assert names(extras["plot"]) == {"matplotlib"}
    assert names(extras["plot"]) <= names(extras["test"])
    assert {"ruff", "clang-format", "sphinx", "numpydoc", "pydata-sphinx-theme"} <= names(extras["test"])
