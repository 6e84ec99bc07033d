"""The C++ call shown in README.md (and the same one in docs/engine.md) compiles exactly as written
with the on-board flags and runs: the ```cpp block is taken verbatim as the start of a program, and
a main() appended after it calls the function it defines, once on a frame that fits its static
workspace and once on one point more than the workspace holds (the empty workspace: the call fails
with Status::capacity, never overruns).

The program goes into the plain bundle of the C++ test programs (tests/cpp_build.py; a translation
unit of its own cost 77-99 s of compiler CPU, the bundle's front end already instantiates the same
core headers), first there (``own_includes``): its code follows its own ``#include`` lines and the
bundle's base headers only, not the other programs' includes, so a block that forgets an include it
needs still fails here.  Run alone (``pytest tests/test_readme_snippet.py``) it is compiled on its
own, exactly as a translation unit."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from cpp_build import ROOT, build, have_compiler, prebuild, run, scratch_dir

MAIN = r"""
// ---- appended by tests/test_readme_snippet.py ----
#include <cstdio>

int main() {
  static double pts[3 * (kMax + 1)];
  std::uint64_t state = 2019;  // 1 m x 1 m planar target, a fixed LCG
  for (std::int64_t i = 0; i < 3 * (kMax + 1); ++i) {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    pts[i] = i % 3 == 2 ? 0.0 : static_cast<double>(state >> 11) * (1.0 / 9007199254740992.0) - 0.5;
  }
  const double deg = 3.14159265358979323846 / 180.0;
  hullnav::Pose pose;  // the paper's Table 1 pose
  pose.R = hullnav::euler_paper(30 * deg, 10 * deg, 25 * deg);
  pose.t = hullnav::Vec3(0.5, 1.0, 10.0);
  static std::int64_t sel[kMax + 1];
  const std::int64_t k = select_features(pose, pts, 30, sel);
  std::printf("fits %lld", static_cast<long long>(k));
  for (std::int64_t j = 0; j < k; ++j) std::printf(" %lld", static_cast<long long>(sel[j]));
  std::printf("\ntoo_many %lld\n", static_cast<long long>(select_features(pose, pts, kMax + 1, sel)));
  return 0;
}
"""


def cpp_call_block(path) -> str:
    """The first ```cpp block of `path` that calls hullnav's selection engine."""
    for block in re.findall(r"^```cpp\n(.*?)^```", path.read_text(), flags=re.S | re.M):
        if "select(in, s, ws, out)" in block:
            return block
    raise AssertionError(f"{path.name}: no ```cpp block with the selection call")


def test_engine_page_shows_the_readme_call():
    assert cpp_call_block(ROOT / "docs" / "engine.md") == cpp_call_block(ROOT / "README.md")


def _snippet_source() -> Path:
    """The README block + MAIN, written at import (into this run's build directory, a folder of its
    own: the bundle adds each program's folder to the include path) so that it compiles in the
    background with the other C++ test programs instead of inside the test."""
    try:
        text = cpp_call_block(ROOT / "README.md") + MAIN
    except AssertionError:  # no block: the tests below say so
        text = "int main() { return 1; }\n"
    src = scratch_dir("readme") / "readme_snippet.cpp"
    src.write_text(text)
    return src


SNIPPET = _snippet_source()
if have_compiler():
    prebuild(SNIPPET, own_includes=True)  # the plain bundle (the appended <cstdio> is its base header)


@pytest.mark.skipif(not have_compiler(), reason="no C++ compiler")
def test_readme_cpp_call_compiles_as_written_and_runs(tmp_path):
    block = cpp_call_block(ROOT / "README.md")
    assert len([ln for ln in block.splitlines() if ln.strip() and not ln.strip().startswith("//")]) <= 12
    assert SNIPPET.read_text() == block + MAIN
    out = dict(line.split(maxsplit=1) for line in run(build(SNIPPET, tmp_path)).splitlines())
    rows = [int(v) for v in out["fits"].split()]
    k, idx = rows[0], rows[1:]
    assert 4 <= k <= 30 and len(idx) == k
    assert idx == sorted(set(idx)) and all(0 <= i < 30 for i in idx)  # exchange: ascending input rows
    assert int(out["too_many"]) == -1  # kMax + 1 points: the static buffer cannot hold the call
