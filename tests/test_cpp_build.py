"""The C++ test-program bundles of tests/cpp_build.py: a program declared ``own_includes`` (the
README's C++ call) comes first in its bundle and compiles against its own ``#include`` lines only, so
a missing include still fails there, as it does in a translation unit of its own (standard headers
only, ``-fsyntax-only``: about a second)."""

from __future__ import annotations

import subprocess

import pytest

import cpp_build

pytestmark = pytest.mark.skipif(not cpp_build.have_compiler(), reason="no C++ compiler")

USES_VECTOR_UNINCLUDED = "#include <cstdint>\nstd::vector<int> v;\nint main() { return static_cast<int>(v.size()); }\n"
INCLUDES_VECTOR = "#include <vector>\nint main() { std::vector<int> w; return static_cast<int>(w.size()); }\n"


def _bundle(tmp_path, first_text: str, first: bool) -> subprocess.CompletedProcess:
    (tmp_path / "a_prog.cpp").write_text(first_text)
    (tmp_path / "b_prog.cpp").write_text(INCLUDES_VECTOR)
    group = cpp_build.bundle_group([tmp_path / "b_prog.cpp", tmp_path / "a_prog.cpp"])
    assert [p.name for p in group] == ["a_prog.cpp", "b_prog.cpp"]
    src = cpp_build.bundle_source(group, tmp_path / "bundle.cpp")
    text = src.read_text()
    if "<vector>" not in first_text:  # own_includes: a_prog's code before b_prog's prologue, else after it
        assert (text.index("a_prog.cpp") < text.index("#include <vector>")) == first
    return subprocess.run(
        [cpp_build.CXX, *cpp_build.FLAGS, "-fsyntax-only", str(src)], capture_output=True, text=True, timeout=120
    )


def test_own_includes_program_compiles_against_its_own_includes(tmp_path, monkeypatch):
    monkeypatch.setattr(cpp_build, "_first", {"a_prog.cpp"})
    res = _bundle(tmp_path, USES_VECTOR_UNINCLUDED, first=True)
    assert res.returncode != 0 and "vector" in res.stderr, res.stderr[-2000:]  # the missing include fails
    fixed = "#include <vector>\n" + USES_VECTOR_UNINCLUDED
    res = _bundle(tmp_path, fixed, first=True)
    assert res.returncode == 0, res.stderr[-2000:]


def test_other_programs_share_the_bundle_scope(tmp_path, monkeypatch):
    """Without own_includes the bundle's file scope holds every program's includes (so the check
    above needs the flag)."""
    monkeypatch.setattr(cpp_build, "_first", set())
    res = _bundle(tmp_path, USES_VECTOR_UNINCLUDED, first=False)
    assert res.returncode == 0, res.stderr[-2000:]
