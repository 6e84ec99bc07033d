"""The settings seam (issue #21): Python keywords -> one hullnav.SelectSettings (the C++ struct) ->
the engine, checked by the C++ check().  Validation never depends on what ran before (issue #22),
every wrong type is an InvalidInputError naming the option, and the exported enums work wherever
names do."""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest
from hullnav.errors import InvalidInputError

import hullnav
from hullnav import _core
from hullnav.core.select import OPTIONS, SelectSettings, check_options, method_options, select_settings

CAM = hullnav.Camera.paper()
POSE = hullnav.Pose.from_euler([0.5, 1.0, 10.0], [30.0, 10.0, 25.0], degrees=True)  # the paper's pose
rng = np.random.default_rng([21, 60])
PTS = np.c_[rng.uniform(-0.5, 0.5, (30, 2)), np.zeros(30)]


def _pose():
    return POSE


def test_the_keywords_are_the_fields():
    fields = SelectSettings.options()
    assert tuple(n for n in fields if n not in ("method", "k", "criterion")) == OPTIONS
    s = SelectSettings()
    for name in fields:
        getattr(s, name)  # every option is a read-write field of the one struct
    assert "pixels" not in fields


@pytest.mark.parametrize(
    "first,then",
    [
        ({"threads": 1}, {"threads": True}),
        ({"restarts": 5}, {"restarts": 1.0}),
        ({"max_nodes": 5}, {"max_nodes": 5.0}),
        ({"both_below": 3}, {"both_below": 3.0}),
        ({"certify": False}, {"certify": 0}),
        ({"gap_tol": 0.0}, {"gap_tol": False}),
    ],
)
def test_validation_does_not_depend_on_what_ran_before(first, then):
    """Issue #22: the settings cache keyed on == accepted threads=True, restarts=1.0, max_nodes=5.0
    after a call with 1 / 5.  Refused on a fresh call, refused after the valid one too."""
    (name,) = then
    for _ in range(2):
        with pytest.raises(InvalidInputError, match=name):
            hullnav.select(CAM, _pose(), PTS, "exchange", 6, **then)
        hullnav.select(CAM, _pose(), PTS, "exchange", 6, **first)
    with pytest.raises(InvalidInputError, match=name):
        hullnav.select(CAM, _pose(), PTS, "exchange", 6, **then)


WRONG = [None, True, 1.5, "3", [1], object(), 1 + 0j, 2**70, -(2**70), float("nan")]


@pytest.mark.parametrize("name", OPTIONS)
def test_every_wrong_type_is_a_hullnav_error_naming_the_option(name):
    ok_none = {"time_limit", "threads", "seed", "max_nodes", "max_iter", "hull_tol_px"}
    for v in WRONG:
        if v is None and name in ok_none:
            continue
        try:
            select_settings("exchange", **{name: v})
        except InvalidInputError as exc:
            assert name in str(exc), (name, v, str(exc))
        except Exception as exc:  # noqa: BLE001 - the point of the test
            pytest.fail(f"{name}={v!r}: {type(exc).__name__}: {exc}")
        else:  # accepted: only a real number for a real-valued option, a bool for a flag
            default = getattr(SelectSettings(), name)
            if isinstance(default, bool):
                assert isinstance(v, bool), (name, v)
            else:
                assert isinstance(default, float) or default is None, (name, v)
                assert type(v) in (int, float) and not math.isnan(v), (name, v)


def test_restarts_out_of_the_cpp_type_and_none_are_clean_errors():
    for v in (2**31, 2**63, -(2**31) - 1, None, 1001, -1):
        with pytest.raises(InvalidInputError, match=r"restarts must be an integer in 0\.\.1000"):
            hullnav.select(CAM, _pose(), PTS, "exchange", 6, restarts=v)


def test_none_means_no_limit_or_the_default_and_inf_means_no_cap():
    s = select_settings("optimal", time_limit=None, max_nodes=None, max_iter=None, threads=None)
    assert s.time_limit is None and s.max_nodes == SelectSettings().max_nodes and s.max_iter == 0 and s.threads == 0
    for tl in (1e-3, 1.0, 1e7, 1e8, 1e300):  # every finite positive value is kept
        assert select_settings("optimal", time_limit=tl).time_limit == tl
    with pytest.raises(InvalidInputError, match="time_limit"):
        select_settings("optimal", time_limit=math.inf)  # None is the one spelling of "no limit"
    assert select_settings("brute-force", max_subsets=math.inf).max_subsets == math.inf
    a = hullnav.select(CAM, _pose(), PTS[:12], "brute-force", 5, max_subsets=math.inf)
    assert a.status == "ok" and a.proven_optimal
    with pytest.raises(InvalidInputError, match="max_subsets"):
        hullnav.select(CAM, _pose(), PTS[:12], "brute-force", 5, max_subsets=10)
    assert hullnav.select(CAM, _pose(), PTS, "optimal", 6, time_limit=1e8).status == "ok"


def test_the_exported_enums_work_wherever_names_do():
    pose = _pose()
    for name, enum in (
        ("exchange", hullnav.Method.exchange),
        ("max-area", hullnav.Method.max_area),
        ("brute-force", hullnav.Method.brute_force),
    ):
        a = hullnav.select(CAM, pose, PTS[:14], name, 6, "gdop")
        b = hullnav.select(CAM, pose, PTS[:14], enum, 6, hullnav.Criterion.gdop)
        assert a.indices.tolist() == b.indices.tolist() and a.value == b.value and b.method == name
    a = hullnav.select(CAM, pose, PTS, "exchange", 6, start="forward")
    b = hullnav.select(CAM, pose, PTS, "exchange", 6, start=hullnav.ExchangeStart.forward)
    assert a.indices.tolist() == b.indices.tolist()
    a = hullnav.select(CAM, pose, PTS, "greedy", 6, attitude="rotvec")
    b = hullnav.select(CAM, pose, PTS, "greedy", 6, attitude=_core.Attitude.rotvec)
    assert a.indices.tolist() == b.indices.tolist()
    with pytest.raises(InvalidInputError, match="unknown method"):
        hullnav.select(CAM, pose, PTS, hullnav.Criterion.pdop)
    with pytest.raises(InvalidInputError, match="criterion"):
        hullnav.select(CAM, pose, PTS, "exchange", 6, hullnav.Method.hull)


def test_select_settings_is_what_select_runs():
    s = select_settings("exchange", 7, "adop", restarts=5, start="backward", certify=True)
    assert repr(s) == (
        "SelectSettings(k=7, criterion=Criterion.adop, certify=True, start=ExchangeStart.backward, restarts=5)"
    )
    a = hullnav.select(CAM, _pose(), PTS, "exchange", 7, "adop", restarts=5, start="backward", certify=True)
    b = _core.select(CAM, _pose(), PTS, s)
    assert a.indices.tolist() == b.indices.tolist() and a.value == b.value and a.lower_bound == b.lower_bound
    assert s == copy.copy(s) and s == copy.deepcopy(s) and s != SelectSettings()
    t = SelectSettings(s)
    t.restarts = 3
    assert s.restarts == 5 and t != s
    assert repr(SelectSettings()) == "SelectSettings()"


def test_the_binding_checks_with_the_cpp_texts():
    s = SelectSettings()
    s.k = 6
    s.restarts = 5000  # the field takes any int; check() refuses it, with the C++ text and the value
    with pytest.raises(InvalidInputError, match=r"^restarts must be an integer in 0\.\.1000, got 5000$"):
        s.check()
    with pytest.raises(InvalidInputError, match=r"^restarts must be an integer in 0\.\.1000, got 5000$"):
        _core.select(CAM, _pose(), PTS, s)
    s.restarts = 8
    s.time_limit = -1.0
    with pytest.raises(InvalidInputError, match=r"time_limit must be .*, got -1\.0$"):
        _core.select(CAM, _pose(), PTS, s)
    assert SelectSettings.message("gap_tol") == "gap_tol must be a finite number >= 0 (0: exact)"
    assert SelectSettings.message("certify") == "certify must be True or False"


def test_pixels_is_no_option_of_select_and_unknown_options_are_named():
    with pytest.raises(InvalidInputError, match="unknown option.*pixels"):
        hullnav.select(CAM, _pose(), PTS, "hull", pixels="centered")
    with pytest.raises(InvalidInputError, match="unknown option.*settings"):
        hullnav.select(CAM, _pose(), PTS, "hull", settings=SelectSettings())


def test_select_and_select_from_image_differ_only_by_their_explicit_defaults():
    pose = _pose()
    xy = hullnav.project(CAM, pose, PTS).xy
    a = hullnav.select_from_image(CAM, PTS, xy, "exchange", 6, pose=pose, hull_tol_px=0.0)
    b = hullnav.select(CAM, pose, PTS, "exchange", 6)
    assert a.indices.tolist() == b.indices.tolist() and a.value == pytest.approx(b.value, rel=1e-12)
    # clamp_k: select_from_image's default True takes every candidate, select's default False refuses
    assert hullnav.select_from_image(CAM, PTS, xy, "exchange", 99, pose=pose).k == len(PTS)
    with pytest.raises(InvalidInputError, match="exceeds"):
        hullnav.select_from_image(CAM, PTS, xy, "exchange", 99, pose=pose, clamp_k=False)
    with pytest.raises(InvalidInputError, match="exceeds"):
        hullnav.select(CAM, pose, PTS, "exchange", 99)
    assert hullnav.select(CAM, pose, PTS, "exchange", 99, clamp_k=True).k == len(PTS)
    # hull_tol_px: 1 px (None: the same) vs 0
    h1 = hullnav.select_from_image(CAM, PTS, xy, "hull", pose=pose)
    assert (
        h1.indices.tolist()
        == hullnav.select_from_image(CAM, PTS, xy, "hull", pose=pose, hull_tol_px=None).indices.tolist()
    )
    assert h1.indices.tolist() == hullnav.select(CAM, pose, PTS, "hull", hull_tol_px=1.0).indices.tolist()


def test_methods_say_which_options_they_read():
    assert "restarts" in method_options("exchange") and "restarts" not in method_options("optimal")
    assert "gap_tol" in method_options(hullnav.Method.optimal) and "certify" in method_options("hull")
    assert "[options: time_limit, threads, max_subsets]" in hullnav.methods()["brute-force"]
    for name, (doc, meths) in SelectSettings.options().items():
        assert doc and meths, name
        assert set(meths) <= set(hullnav.methods()), name


def test_check_options_is_the_same_check():
    check_options("exchange", 6, "gdop", restarts=2, sigma_px=0.5)
    for kw, frag in (
        ({"restarts": 1.0}, "restarts"),
        ({"bogus": 1}, "bogus"),
        ({"sigma_px": -1.0}, "sigma_px"),
        ({"time_limit": 0}, "time_limit"),
        ({"gap_tol": -1}, "gap_tol"),
    ):
        with pytest.raises(InvalidInputError, match=frag):
            check_options("exchange", 6, "gdop", who="methods.x.options", **kw)
    with pytest.raises(InvalidInputError, match="methods.x.options: unknown option"):
        check_options("exchange", who="methods.x.options", bogus=1)
    with pytest.raises(InvalidInputError, match="k must be None"):
        check_options("exchange", 0)
