"""One way per thing in the Python API: the deprecated spellings still work for one release, each
with a DeprecationWarning naming its replacement and the same result bit for bit, and none of the
project's own code (package, tests, examples, benchmarks, docs' code blocks) uses them."""

from __future__ import annotations

import ast
import math
import re
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

import hullnav
from hullnav.core.spec import MethodSpec, parse_spec

ROOT = Path(__file__).resolve().parents[1]
POS = [0.5, 1.0, 10.0]
DEG = [30.0, 10.0, 25.0]


def _same_pose(a, b):
    np.testing.assert_array_equal(a.position, b.position)
    np.testing.assert_array_equal(a.rotation, b.rotation)
    np.testing.assert_array_equal(a.euler_rad, b.euler_rad)


def _warns_here(fn, match):
    """fn() under a DeprecationWarning matching ``match``, attributed to this file (the caller's line)."""
    with pytest.warns(DeprecationWarning, match=match) as rec:
        out = fn()
    assert any(Path(w.filename).resolve() == Path(__file__).resolve() for w in rec), [
        (w.filename, w.lineno) for w in rec
    ]
    return out


# ------------------------------------------------------------------ Pose: one matrix, one Euler
def test_from_euler_degrees_flag():
    deg = hullnav.Pose.from_euler(POS, DEG, degrees=True)
    rad = hullnav.Pose.from_euler(POS, np.radians(DEG), degrees=False)
    np.testing.assert_allclose(rad.rotation, deg.rotation, atol=1e-15)
    np.testing.assert_array_equal(deg.euler_rad, np.array(DEG) * (math.pi / 180))
    a = np.array([0.1, -0.2, 0.3])
    np.testing.assert_array_equal(hullnav.Pose.from_euler(POS, a, degrees=False).euler_rad, a)
    with pytest.raises(TypeError):
        hullnav.Pose.from_euler(POS, DEG, degrees="yes")
    with pytest.raises(hullnav.InvalidInputError):
        hullnav.Pose.from_euler(POS)


def test_from_euler_without_degrees_still_reads_degrees():
    old = _warns_here(lambda: hullnav.Pose.from_euler(POS, DEG), r"default becomes degrees=False")
    _same_pose(old, hullnav.Pose.from_euler(POS, DEG, degrees=True))


def test_from_euler_rad_is_from_euler_radians():
    a = np.radians(DEG)
    old = _warns_here(lambda: hullnav.Pose.from_euler_rad(POS, a), r"from_euler\(position, angles, degrees=False\)")
    _same_pose(old, hullnav.Pose.from_euler(POS, a, degrees=False))


def test_old_angles_deg_keyword():
    old = _warns_here(lambda: hullnav.Pose.from_euler(POS, angles_deg=DEG), r"degrees=True")
    _same_pose(old, hullnav.Pose.from_euler(POS, DEG, degrees=True))
    with pytest.raises(hullnav.InvalidInputError):
        hullnav.Pose.from_euler(POS, DEG, angles_deg=DEG)
    with pytest.raises(hullnav.InvalidInputError):
        hullnav.Pose.from_euler(POS, angles_deg=DEG, degrees=False)


def test_pose_constructor_is_from_matrix():
    R = hullnav.Pose.from_euler(POS, DEG, degrees=True).rotation
    old = _warns_here(lambda: hullnav.Pose(POS, R), r"Pose\.from_matrix")
    _same_pose(old, hullnav.Pose.from_matrix(POS, R))
    with pytest.warns(DeprecationWarning), pytest.raises(hullnav.InvalidInputError):
        hullnav.Pose(POS, 2 * np.eye(3))


def test_euler_deg_is_degrees_of_euler_rad():
    p = hullnav.Pose.from_euler(POS, DEG, degrees=True)
    old = _warns_here(lambda: p.euler_deg, r"numpy\.degrees\(Pose\.euler_rad\)")
    np.testing.assert_array_equal(old, np.asarray(p.euler_rad) / (np.pi / 180))
    np.testing.assert_allclose(old, np.degrees(p.euler_rad), rtol=1e-15)


def test_focal_px_is_fx():
    cam = hullnav.Camera(800.0, fy=810.0, width=640, height=480)
    assert _warns_here(lambda: cam.focal_px, r"Camera\.fx") == cam.fx == 800.0


def test_deprecations_can_be_errors():
    with warnings.catch_warnings():
        warnings.simplefilter("error", DeprecationWarning)
        with pytest.raises(DeprecationWarning):
            hullnav.Pose.from_euler(POS, DEG)
        hullnav.Pose.from_euler(POS, DEG, degrees=True)  # the new spellings are silent


# ------------------------------------------------------------------ the one spec parser
@pytest.mark.parametrize(
    "spec, points, want",
    [
        ("hull", False, ("hull", "pdop", None)),
        ("exchange:gdop", False, ("exchange", "gdop", None)),
        ("exchange:", False, ("exchange", "pdop", None)),
        ("hull@predicted", True, ("hull", "pdop", "predicted")),
        ("optimal:gdop@measured", True, ("optimal", "gdop", "measured")),
        ("hull", True, ("hull", "pdop", None)),
    ],
)
def test_parse_spec(spec, points, want):
    got = parse_spec(spec, points=points)
    assert isinstance(got, MethodSpec) and tuple(got) == want


@pytest.mark.parametrize(
    "spec, points, match",
    [
        ("", False, "empty method"),
        (":gdop", False, "empty method"),
        ("hull@predicted", False, "Basilisk pose sensor only"),
        ("hull@later", True, "@measured or @predicted"),
        (3, False, "method string"),
    ],
)
def test_parse_spec_refuses(spec, points, match):
    with pytest.raises(hullnav.InvalidInputError, match=match):
        parse_spec(spec, points=points)


def test_studies_and_basilisk_share_the_parser():
    """The studies keep a spec they cannot parse out as before (as an unknown method)."""
    from hullnav.studies._config import available_methods

    assert available_methods(["hull", "exchange:gdop", "hull@predicted", "nope"]) == ["hull", "exchange:gdop"]
    with pytest.raises(hullnav.InvalidInputError, match="no such selection method"):
        available_methods(["hull@predicted"])


# ------------------------------------------------------------------ Basilisk: the spec suffix
def test_scenario_select_on_becomes_the_spec_suffix():
    pytest.importorskip("Basilisk")
    from hullnav.basilisk import ScenarioConfig

    base = ScenarioConfig()
    assert base.sensor_spec("hull") == "hull" and base.sensor_spec("hull@predicted") == "hull@predicted"
    old = _warns_here(lambda: ScenarioConfig(select_on="predicted"), r"hull@predicted")
    assert old.sensor_spec("hull") == "hull@predicted"
    assert old.sensor_spec("exchange:gdop@measured") == "exchange:gdop@measured"
    with pytest.raises(hullnav.InvalidInputError):
        ScenarioConfig(select_on="both")


def test_sensor_select_on_attribute():
    pytest.importorskip("Basilisk")
    from hullnav.basilisk import HullnavPoseSensor

    s = HullnavPoseSensor()
    assert s.selectOn == "measured"
    _warns_here(lambda: setattr(s, "selectOn", "predicted"), r"method spec")
    assert s.selectOn == "predicted"


# ------------------------------------------------------------------ nobody here uses them
SCAN = ("src", "tests", "examples", "benchmarks", "cpp", "tools")


def _in_warns_block(tree) -> set[int]:
    """Lines inside ``with pytest.warns(...)`` / ``pytest.deprecated_call()`` (deliberate uses)."""
    lines: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.With):
            for item in node.items:
                f = item.context_expr.func if isinstance(item.context_expr, ast.Call) else None
                if isinstance(f, ast.Attribute) and f.attr in ("warns", "deprecated_call"):
                    lines.update(range(node.lineno, node.end_lineno + 1))
    return lines


#: Every deprecated spelling contains one of these: a source without any needs no parse (the scan
#: parses only those that do; parsing all of the project's files took 11-60 s).
_MENTIONS = re.compile(r"from_euler|\bPose\s*\(|euler_deg|selectOn|select_on")


def deprecated_uses(source: str) -> list[tuple[int, str]]:
    """(line, what) for every use of a deprecated spelling in Python source."""
    if not _MENTIONS.search(source):
        return []
    tree = ast.parse(source)
    skip = _in_warns_block(tree)
    out = []
    for node in ast.walk(tree):
        what = None
        if isinstance(node, ast.Call):
            f = node.func
            name = f.attr if isinstance(f, ast.Attribute) else f.id if isinstance(f, ast.Name) else None
            kws = {k.arg for k in node.keywords}
            owner = f.value if isinstance(f, ast.Attribute) else None
            owner_name = owner.attr if isinstance(owner, ast.Attribute) else getattr(owner, "id", None)
            if name == "from_euler_rad":
                what = "Pose.from_euler_rad(...): use Pose.from_euler(..., degrees=False)"
            elif name == "from_euler" and owner_name == "Pose" and "degrees" not in kws:
                what = "Pose.from_euler(...) without degrees="
            elif name == "from_euler" and owner_name == "Pose" and "angles_deg" in kws:
                what = "Pose.from_euler(angles_deg=...)"
            elif name == "Pose":
                what = "Pose(position, rotation): use Pose.from_matrix"
            elif name in ("ScenarioConfig", "replace") and "select_on" in kws:
                what = "ScenarioConfig(select_on=...): use the spec suffix '@predicted'"
        elif isinstance(node, ast.Attribute) and node.attr == "euler_deg":
            what = "Pose.euler_deg: use numpy.degrees(Pose.euler_rad)"
        elif isinstance(node, ast.Attribute) and node.attr == "selectOn" and isinstance(node.ctx, ast.Store):
            what = "HullnavPoseSensor.selectOn: use the spec suffix '@predicted'"
        if what and node.lineno not in skip:
            out.append((node.lineno, what))
    return out


def test_the_scan_finds_each_spelling():
    src = (
        "import hullnav\nfrom hullnav import Pose\n"
        "a = hullnav.Pose.from_euler([0, 0, 1], [1, 2, 3])\n"
        "b = Pose.from_euler_rad([0, 0, 1], [1, 2, 3])\n"
        "c = hullnav.Pose([0, 0, 1], R)\n"
        "d = a.euler_deg\n"
        "sensor.selectOn = 'predicted'\n"
        "e = ScenarioConfig(select_on='predicted')\n"
        "f = Pose.from_euler([0, 0, 1], [1, 2, 3], degrees=True)\n"
        "with pytest.warns(DeprecationWarning):\n    g = Pose.from_euler_rad(p, a)\n"
    )
    assert [line for line, _ in deprecated_uses(src)] == [3, 4, 5, 6, 7, 8]


def _python_blocks(md: str) -> list[tuple[int, str]]:
    return [(md[: m.start()].count("\n") + 2, m.group(1)) for m in re.finditer(r"```python\n(.*?)```", md, re.S)]


def test_no_deprecated_spelling_in_the_project():
    me = Path(__file__).resolve()
    bad = []
    for top in SCAN:
        for p in sorted((ROOT / top).rglob("*.py")) if (ROOT / top).is_dir() else ():
            if p.resolve() == me or "build" in p.relative_to(ROOT).parts[:2]:
                continue
            bad += [f"{p.relative_to(ROOT)}:{line}: {what}" for line, what in deprecated_uses(p.read_text())]
    for p in [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]:
        for first, code in _python_blocks(p.read_text()):
            try:
                uses = deprecated_uses(code)
            except SyntaxError:
                continue
            bad += [f"{p.relative_to(ROOT)}:{first + line - 1}: {what}" for line, what in uses]
    assert not bad, "deprecated spellings in the project's own code:\n" + "\n".join(bad)


def test_quickstart_runs_with_deprecations_as_errors():
    ours = [
        arg for prefix in ("Pose", "hullnav.Pose", "Camera") for arg in ("-W", f"error:{prefix}.:DeprecationWarning")
    ]
    res = subprocess.run(
        [sys.executable, *ours, str(ROOT / "examples" / "quickstart.py")], capture_output=True, text=True
    )
    assert res.returncode == 0, res.stderr
