"""Build helper for the header-only C++ tests: compiles a test program against the headers alone.

The flags are the on-board profile: C++17, all warnings as errors, no exceptions.  Programs can be
built a second time under AddressSanitizer and UndefinedBehaviorSanitizer.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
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


def build(source: Path, out_dir: Path, sanitize: bool = False, extra: list[str] | None = None) -> Path:
    exe = out_dir / (source.stem + ("_san" if sanitize else ""))
    cmd = [CXX, *FLAGS, *(SANITIZE if sanitize else []), "-I", str(INCLUDE), "-isystem", str(eigen_include()),
           *(extra or []), str(source), "-o", str(exe), "-pthread"]
    res = subprocess.run(cmd, capture_output=True, text=True)
    if res.returncode != 0:
        raise AssertionError(f"compile failed: {' '.join(cmd)}\n{res.stderr}")
    return exe


def program_fixture(source: Path):
    """A module-scoped pytest fixture: `source` built twice, with the on-board flags and again under
    AddressSanitizer + UndefinedBehaviorSanitizer (test ids `plain` and `sanitizers`)."""
    import pytest

    @pytest.fixture(scope="module", params=[False, True], ids=["plain", "sanitizers"])
    def exe(request, tmp_path_factory):
        return build(source, tmp_path_factory.mktemp(source.stem), sanitize=request.param)

    return exe


def run(exe: Path, *args: str, input: str | None = None) -> str:
    env = dict(os.environ, ASAN_OPTIONS="detect_leaks=1:abort_on_error=1", UBSAN_OPTIONS="print_stacktrace=1")
    res = subprocess.run([str(exe), *args], capture_output=True, text=True, input=input, env=env, timeout=300)
    if res.returncode != 0:
        raise AssertionError(f"{exe.name} exited {res.returncode}\nstdout:\n{res.stdout}\nstderr:\n{res.stderr}")
    return res.stdout
