"""The core on flight processors (issue #16): tools/flight/check.sh builds the frame program
(cpp/flight/) for the host, for aarch64 Linux (run under qemu-aarch64) and for a bare-metal Cortex-M7
(MPS2 AN500 under qemu-system-arm, semihosting), and every frame must agree with the host build and
with Python.

The three builds run once per test session (one check.sh call, builds in parallel). The tests skip,
naming the missing Debian packages, only where a cross toolchain or an emulator is not installed
(.ci/run installs them, so in CI they run).
"""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import pytest

from cpp_build import ROOT

FLIGHT = ROOT / "tools" / "flight"  # check.sh and compare.py; the C++ sources are in cpp/flight/
CHECK = FLIGHT / "check.sh"


def _missing() -> str:
    res = subprocess.run(["bash", str(CHECK), "--missing"], capture_output=True, text=True)
    return res.stdout.strip() if res.returncode == 0 else "(check.sh --missing failed)"


MISSING = _missing()
pytestmark = pytest.mark.skipif(
    bool(MISSING), reason=f"flight toolchains/emulators not installed: apt-get install -y {MISSING}"
)


def _compare_module():
    spec = importlib.util.spec_from_file_location("flight_compare", FLIGHT / "compare.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # dataclasses look their module up there
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="session")
def flight(tmp_path_factory):
    """Run check.sh once: (exit status, its report, the output directory, the compare module).
    HULLNAV_FLIGHT_DIR=<a directory check.sh filled> reuses its builds and runs (compare only)."""
    env = dict(os.environ, PYTHON=sys.executable)
    reuse = os.environ.get("HULLNAV_FLIGHT_DIR")
    if reuse:
        out = Path(reuse)
        res = subprocess.run(
            [sys.executable, str(FLIGHT / "compare.py"), str(out)], capture_output=True, text=True, env=env, timeout=300
        )
    else:
        out = tmp_path_factory.mktemp("flight")
        res = subprocess.run(["bash", str(CHECK), str(out)], capture_output=True, text=True, env=env, timeout=900)
    if res.returncode == 2:
        pytest.fail(f"flight builds failed:\n{res.stdout}\n{res.stderr}")
    return res.returncode, res.stdout + res.stderr, out, _compare_module()


@pytest.mark.parametrize("target", ["host", "aarch64", "m7"])
def test_every_frame_matches_python(flight, target):
    _, report, out, cmp = flight
    run = cmp.parse((out / target / "frame.out").read_text())
    assert run.end == "ok", f"{target} run did not finish:\n{report}"
    assert len(run.frames) == 6
    bad = []
    for fr in run.frames:
        bad += cmp.compare_with_python(fr, cmp.python_reference(fr), target)
    assert not bad, "\n".join(bad)
    # the fixed frames exercise what they are meant to: off-image points, a node budget that binds
    assert any(len(fr.visible["idx"]) < fr.spec["m"] for fr in run.frames)
    assert any(fr.select["optimal"]["status"] == 8 for fr in run.frames)


@pytest.mark.parametrize("target", ["aarch64", "m7"])
def test_cross_builds_match_the_host_build(flight, target):
    _, _, out, cmp = flight
    host = cmp.parse((out / "host" / "frame.out").read_text())
    run = cmp.parse((out / target / "frame.out").read_text())
    bad = cmp.compare_runs(run, host, target)
    assert not bad, "\n".join(bad)


def test_budgets_and_image(flight):
    """No heap call on any target; the bare-metal image holds no allocator, exception or RTTI code;
    static memory for n = 64 <= 256 KiB and every measured call's stack <= 16 KiB (issue #16)."""
    _, report, out, cmp = flight
    for target in ("host", "aarch64", "m7"):
        run = cmp.parse((out / target / "frame.out").read_text())
        assert run.heap_calls == 0, f"{target}: heap calls"
        stacks = [s["stack"] for fr in run.frames for s in fr.select.values()]
        stacks += [e["stack"] for fr in run.frames for e in fr.estimate.values()]
        assert 0 < max(stacks) + 256 <= cmp.STACK_LIMIT, (target, max(stacks))
        ws64 = next(w for w in run.workspace if w["n"] == 64)
        assert max(ws64[m] for m in cmp.METHODS) <= cmp.STATIC_LIMIT_64
    assert cmp.image_hygiene("m7", out) == []
    img = cmp.image_budget("m7", out / "m7" / "frame.elf")
    assert img["data"] + img["bss"] <= cmp.STATIC_LIMIT_64, img


def test_check_script_passes(flight):
    rc, report, _, _ = flight
    assert rc == 0, report
    assert "OK: every frame matches" in report
