"""hullnav.basilisk: the pose sensor inside a real Basilisk simulation, the relative-navigation
filter, and the closed loop.  Basilisk comes with the test extra (``bsk``); without it the tests that
need it skip with the reason."""

from __future__ import annotations

import math

import numpy as np
import pytest

import hullnav
from hullnav.basilisk import FeatureModel, RelNavFilter, measure, nees_bounds
from hullnav.basilisk._rot import dcm_to_mrp, expm3, logm3, mrp_to_dcm
from hullnav.basilisk.filter import chi2_ppf, cw_discrete

try:
    import Basilisk.architecture.sysModel  # noqa: F401

    HAVE_BSK, WHY = True, ""
except ImportError as exc:  # pragma: no cover - CI installs bsk through the test extra
    HAVE_BSK, WHY = False, f"Basilisk is not importable ({exc}); pip install 'hullnav[basilisk]'"

needs_bsk = pytest.mark.skipif(not HAVE_BSK, reason=WHY)


# -- numpy-only parts ------------------------------------------------------------------------------


def test_rotation_helpers_round_trip():
    rng = np.random.default_rng(1)
    for _ in range(50):
        a = rng.normal(size=3) * rng.uniform(0, 3)
        R = expm3(a)
        assert np.allclose(R @ R.T, np.eye(3), atol=1e-12) and np.isclose(np.linalg.det(R), 1.0)
        assert np.allclose(expm3(logm3(R)), R, atol=1e-9)
        assert np.allclose(mrp_to_dcm(dcm_to_mrp(R)), R, atol=1e-12)
        assert np.linalg.norm(dcm_to_mrp(R)) <= 1.0 + 1e-12


@needs_bsk
def test_rotation_helpers_match_basilisk():
    from Basilisk.utilities import RigidBodyKinematics as rbk

    rng = np.random.default_rng(2)
    for _ in range(20):
        s = rng.uniform(-0.8, 0.8, 3)
        assert np.allclose(mrp_to_dcm(s), rbk.MRP2C(s), atol=1e-12)
        assert np.allclose(dcm_to_mrp(rbk.MRP2C(s)), rbk.C2MRP(rbk.MRP2C(s)), atol=1e-12)


def test_chi2_quantiles():
    scipy_stats = pytest.importorskip("scipy.stats")
    for dof in (3, 6, 150, 3000):
        for p in (0.025, 0.975):
            assert chi2_ppf(p, dof) == pytest.approx(scipy_stats.chi2.ppf(p, dof), rel=1e-9)
    lo, hi = nees_bounds(3, 50)
    assert lo < 3 < hi and hi - lo < 1.5


def test_cw_discretisation_matches_the_closed_form():
    n, dt = 0.0011, 7.0
    Phi, Gam, Q = cw_discrete(n, dt, 1e-8)
    x0, y0, z0, vx, vy, vz = 1.0, -20.0, 0.5, 0.01, -0.02, 0.003
    s, c = math.sin(n * dt), math.cos(n * dt)
    x = (4 - 3 * c) * x0 + s / n * vx + 2 / n * (1 - c) * vy  # Clohessy-Wiltshire
    y = 6 * (s - n * dt) * x0 + y0 - 2 / n * (1 - c) * vx + (4 * s - 3 * n * dt) / n * vy
    z = c * z0 + s / n * vz
    got = Phi @ np.array([x0, y0, z0, vx, vy, vz])
    assert np.allclose(got[:3], [x, y, z], atol=1e-9)
    # input matrix = integral of Phi(s) B over the step (midpoint rule on 400 pieces)
    h = dt / 400
    integral = sum(cw_discrete(n, (i + 0.5) * h, 0.0)[0][:, 3:] for i in range(400)) * h
    assert np.allclose(Gam, integral, atol=1e-6)
    assert np.allclose(Q, Q.T) and np.all(np.linalg.eigvalsh(Q) > 0)


def _synthetic_filter_runs(runs, steps, dt=1.0, n=0.0011, q_acc=1e-8, q_omega=1e-8):
    """CW truth with white acceleration noise + a rate random walk, 6-D pose measurements drawn from a
    known covariance; returns the (runs, steps, 2) position and attitude NEES."""
    Phi, Gam, Qt = cw_discrete(n, dt, q_acc)
    L = np.linalg.cholesky(Qt)
    A = np.diag([0.02, 0.02, 0.2, 0.01, 0.01, 0.005]) ** 2
    A[2, 3] = A[3, 2] = 0.3 * math.sqrt(A[2, 2] * A[3, 3])  # correlated, as a DOP covariance is
    LR = np.linalg.cholesky(A)
    C_CN = expm3([0.2, -0.4, 0.1])
    C_NH = expm3([0.0, 0.3, -0.2])
    out = np.zeros((runs, steps, 2))
    for run in range(runs):
        rng = np.random.default_rng([run, 99])
        x = np.r_[0.1, -15.0, 0.05, 0.0, 0.02, 0.0]
        C_NT, w = expm3(rng.normal(size=3)), np.radians([1.0, -0.5, 1.5])
        P0 = np.diag([0.2] * 3 + [0.05] * 3 + [0.1] * 3 + [0.03] * 3) ** 2
        e0 = LR @ rng.normal(size=6)
        f = RelNavFilter(
            n,
            x[:3] + rng.normal(size=3) * 0.2,
            x[3:] + rng.normal(size=3) * 0.05,
            expm3(rng.normal(size=3) * 0.1) @ C_NT,
            w + rng.normal(size=3) * 0.03,
            P0,
            q_acc=q_acc,
            q_omega=q_omega,
        )
        del e0
        for k in range(steps):
            a = np.array([0.0, 1e-3 * math.sin(0.05 * k), 0.0])
            x = Phi @ x + Gam @ a + L @ rng.normal(size=6)
            wm = w + rng.normal(size=3) * math.sqrt(q_omega * dt) * 0.5
            C_NT = C_NT @ expm3((w + wm) / 2 * dt)
            w = wm
            f.predict(dt, a)
            t_true = -C_CN @ (C_NH @ x[:3])
            R_true = C_CN @ C_NT
            e = LR @ rng.normal(size=6)
            t_meas, R_meas = t_true - e[:3], expm3(-e[3:]) @ R_true
            f.update(t_meas, R_meas, A, C_CN, C_NH, np.zeros(3), np.eye(3))
            err = f.errors(x[:3], x[3:], C_NT, w)
            d = f.nees(err)
            out[run, k] = d["position"], d["attitude"]
    return out


def test_filter_is_consistent_on_synthetic_data():
    runs = 30
    nees = _synthetic_filter_runs(runs, 60)
    lo, hi = nees_bounds(3, runs)
    avg = nees[:, 10:].mean(axis=0)  # after the first 10 steps
    assert np.mean((avg[:, 0] >= lo) & (avg[:, 0] <= hi)) > 0.85
    assert np.mean((avg[:, 1] >= lo) & (avg[:, 1] <= hi)) > 0.85
    assert 2.5 < avg.mean(axis=0)[0] < 3.5 and 2.5 < avg.mean(axis=0)[1] < 3.5


def test_filter_detects_a_wrong_measurement_noise():
    """The same runs with the measurement covariance understated 4x must fail the NEES test: the
    consistency check can fail."""
    orig = RelNavFilter.update

    def understated(self, t, R, Rcov, *a, **k):
        return orig(self, t, R, np.asarray(Rcov) / 4.0, *a, **k)

    RelNavFilter.update = understated
    try:
        nees = _synthetic_filter_runs(10, 40)
    finally:
        RelNavFilter.update = orig
    _, hi = nees_bounds(3, 10)
    assert nees[:, 10:].mean(axis=0)[:, 0].mean() > hi


def test_features_self_occlusion_and_bounds():
    cam = hullnav.Camera(1000.0, width=1280, height=1024)
    box = FeatureModel.box((1.2, 1.0, 0.8), 10, seed=0)
    # target 10 m ahead, unrotated: only the face whose normal points back at the camera (-z) is seen
    seen, _ = box.seen(cam, hullnav.Pose.from_matrix([0, 0, 10.0], np.eye(3)))
    assert seen.sum() == 10 and np.all(box.normals[seen] == [0, 0, -1])
    plate = FeatureModel.plate(1.2, 40, seed=0)
    front, _ = plate.seen(cam, hullnav.Pose.from_matrix([0, 0, 10.0], expm3([math.pi, 0, 0])))
    back, _ = plate.seen(cam, hullnav.Pose.from_matrix([0, 0, 10.0], np.eye(3)))
    assert front.sum() == 40 and back.sum() == 0
    # image bounds: far off-axis, nothing is seen
    off, proj = box.seen(cam, hullnav.Pose.from_matrix([30.0, 0, 10.0], np.eye(3)))
    assert off.sum() == 0 and proj.in_front.all()


def test_hull_on_measured_points_biases_the_range_short():
    """The finding of docs/basilisk.md: choosing the extreme *measured* image points picks the points
    whose noise pushed them outwards, so the target looks larger and closer; selecting on the model
    points projected at the consensus pose does not."""
    cam = hullnav.Camera(1000.0, width=1280, height=1024)
    box = FeatureModel.box((1.2, 1.0, 0.8), 10, seed=0)
    pose = hullnav.Pose.from_euler([0.05, 0.02, 30.0], [20, 30, 40], degrees=True)
    bias = {}
    for on in ("measured", "predicted"):
        z = []
        for f in range(120):
            r = measure(
                cam,
                box,
                pose,
                np.random.default_rng([0, f, 0]),
                method="hull",
                sigma_px=0.5,
                outlier_fraction=0.1,
                seed=f,
                select_on=on,
            )
            assert r.valid
            z.append((pose.position[2] - r.pose.position[2]) / math.sqrt(r.covariance[2, 2]))
        bias[on] = float(np.mean(z))
    # 120 draws: the standard error of each mean is ~0.09 sigma
    assert bias["measured"] > 0.35  # range short by about half a sigma
    assert abs(bias["predicted"]) < 0.25
    assert bias["measured"] - bias["predicted"] > 0.25


# -- inside Basilisk -------------------------------------------------------------------------------


def _two_spacecraft(sim, task, rel_H, tumble=(0.0, 0.0, 0.0)):
    from Basilisk.simulation import spacecraft
    from Basilisk.utilities import orbitalMotion, simIncludeGravBody

    from hullnav.basilisk._rot import hill_dcm

    tgt, chs = spacecraft.Spacecraft(), spacecraft.Spacecraft()
    tgt.ModelTag, chs.ModelTag = "target", "chaser"
    grav = simIncludeGravBody.gravBodyFactory()
    earth = grav.createEarth()
    earth.isCentralBody = True
    for sc in (tgt, chs):
        sc.hub.mHub = 100.0
        sc.hub.IHubPntBc_B = np.diag([10.0, 12.0, 14.0]).tolist()
        grav.addBodiesTo(sc)
        sim.AddModelToTask(task, sc, 20)
    oe = orbitalMotion.ClassicElements()
    oe.a, oe.e, oe.i, oe.Omega, oe.omega, oe.f = 6878137.0, 0.0, 0.9, 0.3, 0.0, 0.2
    r, v = orbitalMotion.elem2rv(earth.mu, oe)
    r, v = np.asarray(r), np.asarray(v)
    HN = hill_dcm(r, v)
    n = math.sqrt(earth.mu / oe.a**3)
    tgt.hub.r_CN_NInit, tgt.hub.v_CN_NInit = r.tolist(), v.tolist()
    tgt.hub.sigma_BNInit = [[0.1], [-0.2], [0.3]]
    tgt.hub.omega_BN_BInit = [[w] for w in tumble]
    chs.hub.r_CN_NInit = (r + HN.T @ np.asarray(rel_H)).tolist()
    chs.hub.v_CN_NInit = (v + HN.T @ np.cross([0, 0, n], rel_H)).tolist()
    chs.hub.sigma_BNInit = [[s] for s in dcm_to_mrp(HN)]
    chs.hub.omega_BN_BInit = [[0.0], [0.0], [n]]
    return tgt, chs


@needs_bsk
def test_pose_sensor_inside_basilisk():
    from Basilisk.utilities import SimulationBaseClass, macros

    from hullnav.basilisk import HullnavPoseSensor
    from hullnav.basilisk.scenario import SIGMA_CB
    from hullnav.basilisk.sensor import true_pose

    sim = SimulationBaseClass.SimBaseClass()
    proc = sim.CreateNewProcess("p")
    proc.addTask(sim.CreateNewTask("dyn", macros.sec2nano(0.5)), 100)
    proc.addTask(sim.CreateNewTask("cam", macros.sec2nano(1.0)), 50)
    tgt, chs = _two_spacecraft(sim, "dyn", [0.0, -8.0, 0.0], tumble=np.radians([1.0, 0.5, 2.0]))
    cam = hullnav.Camera(1000.0, width=1280, height=1024)
    sensor = HullnavPoseSensor()
    sensor.ModelTag = "hullnavPoseSensor"
    sensor.camera, sensor.features = cam, FeatureModel.box((1.2, 1.0, 0.8), 10)
    sensor.sigma_CB, sensor.method, sensor.sigmaPx, sensor.outlierFraction = list(SIGMA_CB), "exchange:gdop", 0.5, 0.1
    sensor.chaserStateInMsg.subscribeTo(chs.scStateOutMsg)
    sensor.targetStateInMsg.subscribeTo(tgt.scStateOutMsg)
    sim.AddModelToTask("cam", sensor, 10)
    rec = sensor.relPoseOutMsg.recorder()
    recN = sensor.relTransOutMsg.recorder()
    recA = sensor.relAttOutMsg.recorder()
    recT, recC = tgt.scStateOutMsg.recorder(macros.sec2nano(1.0)), chs.scStateOutMsg.recorder(macros.sec2nano(1.0))
    for r in (rec, recN, recA):
        sim.AddModelToTask("cam", r, 0)
    for r in (recT, recC):
        sim.AddModelToTask("dyn", r, 0)
    sim.InitializeSimulation()
    sim.ConfigureStopTime(macros.sec2nano(20.0))
    sim.ExecuteSimulation()

    assert len(sensor.frames) == 21
    assert np.all(rec.numObs > 0)
    nees = []
    for j, fr in enumerate(sensor.frames):
        res, truth = fr["result"], fr["truth"]
        assert res.valid and res.outliers_selected == 0

        # the truth the module formed from the two state messages is the recorded geometry
        class S:
            pass

        c, t = S(), S()
        c.r_BN_N, c.sigma_BN = recC.r_BN_N[j], recC.sigma_BN[j]
        t.r_BN_N, t.sigma_BN = recT.r_BN_N[j], recT.sigma_BN[j]
        tp = true_pose(c, t, [0, 0, 0], SIGMA_CB)
        assert np.allclose(tp.position, truth.position, atol=1e-9)
        assert 7.0 < np.linalg.norm(truth.position) < 9.0
        # message contents: pose, MRP of [TC], covariance = hullnav.dop at the estimate (rotvec chart)
        st, cov = rec.state[j], rec.covar[j].reshape(6, 6)
        assert np.allclose(st[:3], res.pose.position) and np.allclose(mrp_to_dcm(st[3:]).T, res.pose.rotation)
        assert np.allclose(cov, res.covariance) and np.all(np.linalg.eigvalsh(cov) > 0)
        C_CN = mrp_to_dcm(SIGMA_CB) @ mrp_to_dcm(recC.sigma_BN[j])
        assert np.allclose(recN.r_BN_N[j], C_CN.T @ st[:3])
        assert np.allclose(mrp_to_dcm(recA.sigma_BN[j]), mrp_to_dcm(st[3:]) @ C_CN)
        e = np.r_[
            np.asarray(truth.position) - st[:3], logm3(np.asarray(truth.rotation) @ np.asarray(res.pose.rotation).T)
        ]
        nees.append(e @ np.linalg.solve(cov, e))
    lo, hi = chi2_ppf(0.005, 6 * 21) / 21, chi2_ppf(0.995, 6 * 21) / 21
    assert lo < np.mean(nees) < hi


@needs_bsk
def test_pose_sensor_reports_no_pose_when_the_target_is_not_seen():
    from Basilisk.utilities import SimulationBaseClass, macros

    from hullnav.basilisk import HullnavPoseSensor

    sim = SimulationBaseClass.SimBaseClass()
    proc = sim.CreateNewProcess("p")
    proc.addTask(sim.CreateNewTask("t", macros.sec2nano(1.0)))
    tgt, chs = _two_spacecraft(sim, "t", [0.0, -8.0, 0.0])
    sensor = HullnavPoseSensor()
    sensor.sigma_CB = [0.0, 0.0, 0.0]  # boresight = body z = orbit normal: target out of view
    sensor.chaserStateInMsg.subscribeTo(chs.scStateOutMsg)
    sensor.targetStateInMsg.subscribeTo(tgt.scStateOutMsg)
    sim.AddModelToTask("t", sensor, 10)
    rec = sensor.relPoseOutMsg.recorder()
    sim.AddModelToTask("t", rec, 0)
    sim.InitializeSimulation()
    sim.ConfigureStopTime(macros.sec2nano(3.0))
    sim.ExecuteSimulation()
    assert np.all(rec.numObs == 0) and not any(f["result"].valid for f in sensor.frames)
    assert "seen" in sensor.frames[0]["result"].status


@needs_bsk
def test_closed_loop_approach_reaches_the_final_range_consistently():
    from hullnav.basilisk import ScenarioConfig, run_approach

    cfg = ScenarioConfig(start_m=20.0, end_m=2.0, approach_s=70.0, hold_s=10.0)
    res = run_approach(cfg, ["hull", "exchange:gdop"], runs=3)
    for m in ("hull", "exchange:gdop"):
        s = res["summary"][m]
        assert s["valid_share"] > 0.95
        assert s["final_range_m"] == pytest.approx(2.0, abs=0.1)
        assert s["final_filt_rms_pos_m"] < 0.01 and s["final_filt_rms_att_deg"] < 1.0
        assert 4.5 < s["meas_nees"]["mean"] < 8.0  # 6-D measurement error in its DOP covariance
        assert 1.5 < s["filt_att_nees"]["mean"] < 5.0
        assert 3.5 < s["nis"]["mean"] < 9.0
    rec = res["per_method"]["hull"][0]
    assert len(rec["t"]) == 81 and rec["range_m"][0] == pytest.approx(20.0, abs=0.05)


@needs_bsk
def test_example_script_writes_json_table_and_figures(tmp_path):
    import importlib.util
    import json
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "examples" / "basilisk_approach.py"
    spec = importlib.util.spec_from_file_location("basilisk_approach", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    assert (
        mod.main(
            [
                "--runs",
                "1",
                "--methods",
                "exchange:gdop",
                "--start-m",
                "10",
                "--approach-s",
                "60",
                "--hold-s",
                "10",
                "--out",
                str(tmp_path),
            ]
        )
        == 0
    )
    data = json.loads((tmp_path / "approach.json").read_text())
    s = data["summary"]["exchange:gdop"]
    assert data["runs"] == 1 and s["final_range_m"] == pytest.approx(2.0, abs=0.1)
    assert len(data["per_frame"]["exchange:gdop"]["t"]) == 71
    assert "exchange:gdop" in (tmp_path / "table.md").read_text()
    for name in ("basilisk_errors.png", "basilisk_nees.png", "basilisk_times.png"):
        assert (tmp_path / name).stat().st_size > 10_000


def test_cli_approach_engine_basilisk(tmp_path):
    """`hullnav approach --engine basilisk` runs the closed loop and writes approach.json."""
    pytest.importorskip("Basilisk")
    import json

    from hullnav.cli import main

    out = tmp_path / "bsk"
    assert (
        main(
            [
                "approach",
                "--engine",
                "basilisk",
                "--quick",
                "--methods",
                "exchange:gdop",
                "--start",
                "10",
                "--out",
                str(out),
                "--quiet",
            ]
        )
        == 0
    )
    data = json.loads((out / "approach.json").read_text())
    assert "exchange:gdop" in data["methods"]


# -- the Monte Carlo on the campaign engine ------------------------------------------------------

#: a short approach (26 frames at 0.5 Hz) with the scenario's physics: enough to run the campaign end to end;
#: the frame budget only accounted (as the time limit of exchange's search it makes the choice load-dependent)
_TINY = dict(start_m=5.0, end_m=2.0, approach_s=40.0, hold_s=10.0, frame_hz=0.5, budget_limits_search=False)
#: per-frame records and run figures that are timings (machine-dependent: never compared)
_TIMINGS = {
    "reject_s",
    "select_s",
    "estimate_s",
    "select_estimate_s",
    "in_budget",
    "wall_s",
    "estimate_s_total",
    "select_estimate_s_total",
    "in_budget_share",
}


def _deterministic(extra: dict) -> dict:
    return {
        "run": {k: v for k, v in extra["run"].items() if k not in _TIMINGS},
        "frames": {k: v for k, v in extra["frames"].items() if k not in _TIMINGS},
    }


@needs_bsk
def test_monte_carlo_trial_is_registered_and_checked():
    from hullnav.basilisk import ScenarioConfig
    from hullnav.basilisk.montecarlo import TRIAL, campaign_config
    from hullnav.campaign import ConfigError, normalise, registered

    assert TRIAL in registered()
    cfg = campaign_config(ScenarioConfig(**_TINY), ["hull@predicted", "exchange:gdop"], runs=3, seed=5)
    assert cfg["trial"] == TRIAL and cfg["trials"] == 3 and cfg["seed"] == 5
    assert sorted(cfg["methods"]) == ["exchange_gdop", "hull_predicted"]
    assert cfg["methods"]["hull_predicted"]["options"]["spec"] == "hull@predicted"
    sc = cfg["methods"]["hull_predicted"]["options"]["scenario"]

    def raw(options):  # the campaign as a user would write it, one label per entry of options
        return {
            "seed": 5,
            "trials": 3,
            "trial": TRIAL,
            "methods": {f"m{i}": {"method": "hull", "options": o} for i, o in enumerate(options)},
            "grid": [{"points": [60], "methods": [f"m{i}" for i in range(len(options))]}],
        }

    normalise(raw([{"spec": "hull", "scenario": sc}, {"spec": "all", "scenario": sc}]))
    with pytest.raises(ConfigError, match="m1.options.scenario: differs from the first"):
        normalise(raw([{"spec": "hull", "scenario": sc}, {"spec": "all", "scenario": {**sc, "start_m": 9.0}}]))
    with pytest.raises(ConfigError, match="m0.options.spec"):
        normalise(raw([{"spec": "exchange:volume", "scenario": sc}]))
    with pytest.raises(ConfigError, match="nosuch"):
        normalise(raw([{"spec": "hull", "scenario": {**sc, "nosuch": 1}}]))
    with pytest.raises(ConfigError, match="exactly 'spec' and 'scenario'"):
        normalise(raw([{"spec": "hull"}]))
    with pytest.raises(ConfigError, match="start_m > end_m"):
        normalise(raw([{"spec": "hull", "scenario": {**sc, "end_m": 7.0}}]))


@needs_bsk
def test_monte_carlo_trial_is_deterministic_and_shares_the_noise():
    from hullnav.basilisk import ScenarioConfig
    from hullnav.basilisk.montecarlo import approach_trial, campaign_config
    from hullnav.campaign import expand, trial_rng

    cfg = campaign_config(ScenarioConfig(**_TINY), ["exchange:gdop", "all"], runs=2, seed=3)
    exp = expand(cfg)[0].as_dict()
    a = approach_trial(cfg, exp, 1, trial_rng(1, exp["id"], cfg["seed"]))
    b = approach_trial(cfg, exp, 1, trial_rng(1, exp["id"], cfg["seed"]))
    c = approach_trial(cfg, exp, 0, trial_rng(0, exp["id"], cfg["seed"]))
    assert [r["status"] for r in a] == ["ok", "ok"]
    for ra, rb in zip(a, b):
        assert _deterministic(ra["extra"]) == _deterministic(rb["extra"])
    # the methods of a run share the run's seed (noise, initial velocity); another run does not
    assert a[0]["extra"]["run"]["run_seed"] == a[1]["extra"]["run"]["run_seed"] != c[0]["extra"]["run"]["run_seed"]
    assert a[0]["extra"]["frames"]["range_m"][0] == pytest.approx(5.0, abs=0.05)
    assert a[0]["extra"]["frames"]["filt_pos_err"] != c[0]["extra"]["frames"]["filt_pos_err"]
    fig = a[0]["extra"]["run"]
    assert fig["frames"] == 26 and fig["valid_share"] == 1.0 and fig["final_range_m"] == pytest.approx(2.0, abs=0.3)
    assert 0.5 < fig["mean_meas_nees"] < 20 and fig["final_filt_rms_pos_m"] < 0.01


@needs_bsk
def test_monte_carlo_campaign_end_to_end_resume_and_cli(tmp_path):
    """A 2-run campaign: the stored runs equal the trial function's, a store with a run removed
    resumes to the same numbers, and `hullnav approach --engine basilisk --runs 2` writes the table."""
    import json
    import shutil
    import sqlite3

    from hullnav.basilisk import ScenarioConfig
    from hullnav.basilisk.montecarlo import load, run_campaign
    from hullnav.cli import main

    scen = ScenarioConfig(**_TINY)
    res = run_campaign(tmp_path / "a", scen, ["exchange:gdop", "all"], runs=2, seed=1, progress="quiet")
    assert res["runs"] == 2 and res["trials"] == [0, 1] and not res["failed"]
    mc = res["monte_carlo"]["exchange:gdop"]
    assert mc["runs"] == 2 and mc["mean_pos_nees"]["bounds"][0] < 3 < mc["mean_pos_nees"]["bounds"][1]
    assert 0 < res["monte_carlo"]["all"]["estimate_time_vs_all"] == pytest.approx(1.0)
    assert len(res["per_method"]["all"][1]["t"]) == 26 and "filt_pos_nees" in res["summary"]["all"]

    shutil.copytree(tmp_path / "a", tmp_path / "b")
    db = sqlite3.connect(tmp_path / "b" / "results.sqlite")
    with db:
        db.execute("DELETE FROM results WHERE trial = 1")
    db.close()
    assert load(tmp_path / "b")["runs"] == 1
    res_b = run_campaign(tmp_path / "b", scen, ["exchange:gdop", "all"], runs=2, seed=1, resume=True, progress="quiet")

    def rows(d):
        db = sqlite3.connect(d / "results.sqlite")
        out = {
            (t, m): _deterministic(json.loads(x)) for t, m, x in db.execute("SELECT trial, method, extra FROM results")
        }
        db.close()
        return out

    assert rows(tmp_path / "a") == rows(tmp_path / "b")
    assert res_b["monte_carlo"]["exchange:gdop"]["mean_pos_nees"] == mc["mean_pos_nees"]

    out = tmp_path / "cli"
    argv = [
        "approach",
        "--engine",
        "basilisk",
        "--runs",
        "2",
        "--methods",
        "exchange:gdop,all",
        "--start",
        "5",
        "--approach-s",
        "40",
        "--hold-s",
        "10",
        "--frame-hz",
        "0.5",
        "--reproducible",
        "--seed",
        "1",
        "--out",
        str(out),
        "--quiet",
    ]
    assert main(argv) == 0
    data = json.loads((out / "approach.json").read_text())
    assert data["runs"] == 2 and data["monte_carlo"]["exchange:gdop"]["mean_pos_nees"] == mc["mean_pos_nees"]
    assert "run mean" in (out / "table.md").read_text()
    assert main(argv) == 2  # the store is there: refused without --resume
    assert main(argv + ["--resume"]) == 0  # nothing left to run
