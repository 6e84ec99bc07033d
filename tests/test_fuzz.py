"""The core's entry points fuzzed under AddressSanitizer + UndefinedBehaviorSanitizer (issue #13).

tests/cpp/fuzz_core.cpp decodes random byte strings into adversarial calls of hullnav::select (every
method, bad settings, NaN/inf/huge/duplicate/collinear/off-image/behind-camera points, k out of range,
short workspaces), convex_hull / simplify_hull (checked against the exact strict hull), the DOP and
estimate_pose, and checks every call: a status (and a reason code) instead of a crash, no UB, no write
outside the exactly sized buffers, no heap allocation, finite results on success.

One sanitizer build per run (cpp_build's cache; the plain build is not needed: the sanitized one
checks strictly more).  A fixed number of deterministic inputs, a few seconds; the driver's summary
is checked so that a driver that stopped reaching the interesting paths fails the test too.  The same
source builds under libFuzzer (clang++ -fsanitize=fuzzer -DHULLNAV_LIBFUZZER) for long runs; see
docs/hostile.md, "C++ fuzzing".
"""

from __future__ import annotations

import os
import subprocess

import pytest

from cpp_build import ROOT, build, have_compiler, prebuild

pytestmark = pytest.mark.skipif(not have_compiler(), reason="no C++ compiler")

SRC = ROOT / "tests" / "cpp" / "fuzz_core.cpp"
# float -> integer casts out of range are UB that GCC's -fsanitize=undefined does not check by default.
# -Wno-maybe-uninitialized: GCC 12 at -O1/-Og + sanitizers reports a false positive inside Eigen's product
# evaluator for this translation unit (which inlines select, hull, DOP and estimator together).
EXTRA = ["-fsanitize=float-cast-overflow", "-Wno-maybe-uninitialized"]
ITERATIONS = int(os.environ.get("HULLNAV_FUZZ_ITERATIONS", "400"))
prebuild(SRC, sanitize=True, extra=EXTRA)


@pytest.fixture(scope="module")
def fuzz_exe(tmp_path_factory):
    return build(SRC, tmp_path_factory.mktemp("fuzz"), sanitize=True, extra=EXTRA)


def _run(exe, *args, timeout=600):
    env = dict(
        os.environ,
        ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:detect_stack_use_after_return=1",
        UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1",
    )
    return subprocess.run([str(exe), *map(str, args)], capture_output=True, text=True, env=env, timeout=timeout)


def _summary(stdout: str) -> dict[str, list[float]]:
    out = {}
    for line in stdout.splitlines():
        name, *vals = line.split()
        out[name] = [float(v) for v in vals]
    return out


def test_fuzz_core_under_sanitizers(fuzz_exe):
    res = _run(fuzz_exe, ITERATIONS, 20261214)
    assert res.returncode == 0, f"exit {res.returncode}\n{res.stdout[-3000:]}\n{res.stderr[-6000:]}"
    s = _summary(res.stdout)
    calls = s["calls"]
    assert sum(calls) == ITERATIONS and min(calls) >= ITERATIONS // len(calls)
    # the driver reaches the interesting paths, not only the argument checks
    status = s["select_status"]
    assert status[0] > 0 and status[1] > 0  # ok, invalid_input
    ok_method = s["select_ok_method"]
    assert sum(ok_method) > 0, ok_method  # (the adversarial settings refuse most select calls)
    reasons = s["select_reason"]
    assert sum(1 for v in reasons[1:23] if v > 0) >= 8, reasons
    hull_ok, polygons, capped, simplified, hull_capacity, hull_invalid = s["hull"]
    assert polygons > 0 and capped > 0 and simplified > 0
    assert min(s["dop"]) > 0 and s["estimate"][0] + s["estimate"][1] > 0
    assert s["robust"][0] > 0 and s["robust"][1] > 0  # reject_outliers: consensus found, and refused


def test_replay_one_input(fuzz_exe):
    """A failure report names the input (`fuzz_core --one IT SEED`); replaying one works."""
    res = _run(fuzz_exe, "--one", 3, 20261214, timeout=60)
    assert res.returncode == 0 and res.stdout.strip() == "ok", res.stderr
