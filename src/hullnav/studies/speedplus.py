"""A SPEED+-style benchmark, fully offline: rendered frames with exact truth, the image front-end,
outlier rejection, selection and the pose, scored per method with the Kelvins 2021 score and the
coverage of the estimate's 6-D covariance.

:func:`speedplus` builds a campaign (:func:`campaign_config`), runs it with
:func:`hullnav.campaign.run` (in this process, on a local pool or on Dask; resumable) and
summarises the store (:func:`summarise`).  One trial (:func:`speedplus_trial`) is one frame:

1. the pose: a range drawn uniformly in the experiment's band (``position[2]``, a ``[lo, hi]``
   range, metres), a lateral offset that keeps the target inside the central part of the field of
   view, a uniformly random attitude; the Sun at a random phase angle (0 to ``max_phase_deg``), the
   Earth behind the target in a share ``earth_share`` of the frames;
2. ``hullnav.scene.render`` draws the frame (the camera's distortion applied, sensor noise, blur);
3. ``hullnav.image.detect.detect`` finds the target's landmarks and generic features around a
   prior pose (the truth perturbed by ``prior_position`` of the range and ``prior_attitude_deg``,
   as a tracking filter's prediction would be), each with its image covariance;
4. ``hullnav.reject_outliers`` (its pixel threshold ``threshold_px``) keeps the consensus;
5. per method: the selection of ``k`` of the inliers (``all`` keeps every inlier), then
   ``hullnav.estimate_pose`` from the consensus pose with the detections' covariances.

The score of a frame (Kelvins / ESA Pose Estimation Challenge 2021, "SPEC2021"):
``e_t = |t_est - t| / |t|`` and ``e_q = 2 acos |<q_est, q>|`` (radians), each set to 0 below the
challenge's precision of the ground truth (2.173 mm/m and 0.169 degrees), and ``score = e_t + e_q``.
The coverage: the 6-D NEES ``e^T P^-1 e`` of the estimate's covariance ``P`` (position and the small
rotation vector of ``C_est C^T`` in the camera frame, the ``attitude="rotvec"`` chart), its mean over
the frames, and the share of frames inside the two-sided 95 % band of a chi-square with 6 degrees
of freedom.  Every trial's generator is ``default_rng([trial, experiment_id, seed])``.
"""

from __future__ import annotations

import json
import math
import tempfile
import time
from pathlib import Path

import numpy as np

from ..core.errors import HullnavError, InvalidInputError
from ..core.spec import parse_spec

TRIAL = "hullnav.studies.speedplus:speedplus_trial"
DEFAULT_METHODS = ("all", "hull", "exchange", "optimal", "random")
#: Range bands (m) of the benchmark's experiments: one grid cell each.
DEFAULT_BANDS = ((3.0, 8.0), (8.0, 16.0), (16.0, 40.0))
#: The SPEC2021 thresholds: the precision of the SPEED+ ground truth.
KELVINS_POSITION_THRESHOLD = 2.173e-3  # m/m
KELVINS_ORIENTATION_THRESHOLD = math.radians(0.169)  # rad
#: Two-sided 95 % band of one chi-square(6) value.
CHI2_6_BAND = (1.2373442, 14.449375)

#: The frame settings (the configuration's ``scene`` table) and their defaults.
SCENE_DEFAULTS = {
    "target": "tango",
    "camera": "speedplus",
    "k": 8,  # points a selection keeps (all: every inlier)
    "earth_share": 0.3,  # share of frames with the Earth behind the target
    "max_phase_deg": 100.0,  # Sun phase angle drawn in [0, max] (0: Sun behind the camera)
    "fov_fraction": 0.6,  # the target's centre stays inside this fraction of the half field of view
    "prior_position": 0.01,  # prior position error (1-sigma per axis), share of the range
    "prior_attitude_deg": 2.0,  # prior attitude error (1-sigma per axis), degrees
    "noise_sigma": 2.0,  # sensor noise, grey levels (of 255)
    "blur_sigma": 0.6,  # optics blur, px
    "generic": True,  # generic (ORB) features beside the landmarks
    "threshold_px": 3.0,  # outlier rejection's threshold
    "time_limit": 0.5,  # seconds per selection (the optimal one stops there, its bound reported)
}


# --------------------------------------------------------------------------------------------
# geometry and scores


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    """A rotation matrix drawn uniformly on SO(3) (a normalised Gaussian quaternion)."""
    q = rng.standard_normal(4)
    w, x, y, z = q / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def rotvec(R: np.ndarray) -> np.ndarray:
    """The rotation vector of R (log map), stable near 0 and pi."""
    c = max(-1.0, min(1.0, (np.trace(R) - 1.0) / 2.0))
    a = math.acos(c)
    w = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    if a < 1e-6:
        return 0.5 * w
    if a > math.pi - 1e-4:  # near pi: the axis from the symmetric part
        B = (R + np.eye(3)) / 2.0
        axis = np.sqrt(np.clip(np.diag(B), 0.0, None))
        i = int(np.argmax(axis))
        axis = B[i] / math.sqrt(max(B[i, i], 1e-300))
        if axis @ w < 0:
            axis = -axis
        return a * axis / np.linalg.norm(axis)
    return a / (2.0 * math.sin(a)) * w


def expm_so3(v: np.ndarray) -> np.ndarray:
    """exp([v]x) (Rodrigues)."""
    a = float(np.linalg.norm(v))
    K = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    if a < 1e-12:
        return np.eye(3) + K
    return np.eye(3) + math.sin(a) / a * K + (1 - math.cos(a)) / a**2 * (K @ K)


def kelvins_score(t_est, R_est, t_true, R_true) -> dict:
    """The SPEC2021 score of one estimate: ``score_position`` (|dt|/|t|, 0 below 2.173 mm/m),
    ``score_orientation`` (the rotation angle between the two attitudes, rad, 0 below 0.169 deg),
    their sum ``score``, and the raw errors ``e_t``, ``e_q`` (before the thresholds)."""
    t_est, t_true = np.asarray(t_est, float), np.asarray(t_true, float)
    e_t = float(np.linalg.norm(t_est - t_true) / np.linalg.norm(t_true))
    e_q = float(np.linalg.norm(rotvec(np.asarray(R_est) @ np.asarray(R_true).T)))
    s_t = 0.0 if e_t < KELVINS_POSITION_THRESHOLD else e_t
    s_q = 0.0 if e_q < KELVINS_ORIENTATION_THRESHOLD else e_q
    return {"e_t": e_t, "e_q": e_q, "score_position": s_t, "score_orientation": s_q, "score": s_t + s_q}


def pose_error(est_pose, true_pose) -> np.ndarray:
    """The 6-vector error of an estimate in the ``attitude="rotvec"`` chart: position (m) and the
    rotation vector of ``C_est C_true^T`` (rad, camera frame)."""
    e = np.empty(6)
    e[:3] = np.asarray(est_pose.position) - np.asarray(true_pose.position)
    e[3:] = rotvec(np.asarray(est_pose.rotation) @ np.asarray(true_pose.rotation).T)
    return e


def nees(err: np.ndarray, cov: np.ndarray) -> float:
    """``err^T cov^-1 err`` (NaN when cov is not positive definite)."""
    try:
        L = np.linalg.cholesky(np.asarray(cov, float))
    except np.linalg.LinAlgError:
        return float("nan")
    z = np.linalg.solve(L, err)
    return float(z @ z)


def chi2_mean_band(dof: int, n: int, p: float = 0.95) -> tuple[float, float]:
    """Two-sided ``p`` band of the mean of ``n`` independent chi-square(dof) values
    (n * mean ~ chi-square(n * dof))."""
    from scipy.stats import chi2

    a = (1 - p) / 2
    return float(chi2.ppf(a, n * dof) / n), float(chi2.ppf(1 - a, n * dof) / n)


# --------------------------------------------------------------------------------------------
# one frame


def _scene_objects(scene: dict):
    from ..scene import speedplus_camera, targets

    cams = {"speedplus": speedplus_camera}
    if scene["camera"] not in cams:
        raise InvalidInputError(f"scene.camera: unknown camera {scene['camera']!r} (known: {', '.join(cams)})")
    return cams[scene["camera"]](), targets.get(scene["target"])


_OBJ_CACHE: dict = {}


def scene_objects(scene: dict):
    """(camera, target) of a scene table, built once per process."""
    key = (scene["camera"], scene["target"])
    if key not in _OBJ_CACHE:
        _OBJ_CACHE[key] = _scene_objects(scene)
    return _OBJ_CACHE[key]


def draw_frame(scene: dict, band: tuple[float, float], camera, rng: np.random.Generator) -> dict:
    """The random part of one frame: the true pose, the Sun direction (camera frame), the Earth
    flag, the prior pose and the render's seed.  Draws in a fixed order from ``rng``."""
    from ..core.model import Pose

    lo, hi = band
    r = float(rng.uniform(lo, hi))
    fx, fy = float(camera.fx), float(camera.fy)
    half_x = scene["fov_fraction"] * 0.5 * camera.width / fx
    half_y = scene["fov_fraction"] * 0.5 * camera.height / fy
    ox, oy = rng.uniform(-1.0, 1.0, 2) * (half_x, half_y)
    d = np.array([ox, oy, 1.0])
    t = r * d / np.linalg.norm(d)
    R = random_rotation(rng)
    # the Sun: phase angle (between the directions target->camera and target->Sun) in [0, max]
    phase = math.radians(float(rng.uniform(0.0, scene["max_phase_deg"])))
    to_cam = -t / np.linalg.norm(t)
    perp = np.cross(to_cam, rng.standard_normal(3))
    perp /= np.linalg.norm(perp)
    sun = math.cos(phase) * to_cam + math.sin(phase) * perp
    earth = bool(rng.random() < scene["earth_share"])
    dp = rng.standard_normal(3) * scene["prior_position"] * r
    da = rng.standard_normal(3) * math.radians(scene["prior_attitude_deg"])
    render_seed = int(rng.integers(0, 2**31 - 1))
    method_seed = int(rng.integers(0, 2**31 - 1))
    return {
        "pose": Pose.from_matrix(t, R),
        "prior": Pose.from_matrix(t + dp, expm_so3(da) @ R),
        "sun": sun,
        "earth": earth,
        "range": r,
        "phase_deg": math.degrees(phase),
        "render_seed": render_seed,
        "method_seed": method_seed,
    }


def _estimate_one(camera, pts, uv, cov, spec, k, seed, start_pose, time_limit):
    """Select (``spec``; ``all`` keeps every point) and estimate; returns (indices, estimate)."""
    from ..core.estimate import estimate_pose
    from ..image.pipeline import select_from_image

    name, crit, _ = parse_spec(spec)
    if name == "all":
        idx = np.arange(len(pts))
    else:
        opts = {"seed": seed} if name == "random" else {}
        if name in ("optimal", "exchange", "greedy", "relaxation", "max-area", "brute-force"):
            opts["time_limit"] = time_limit
        sel = select_from_image(
            camera,
            pts,
            uv,
            name,
            k=k,
            criterion=crit,
            pose=start_pose,
            pixels="opencv",
            point_cov=cov,
            **opts,
        )
        idx = np.asarray(sel.indices, dtype=np.int64)
    est = estimate_pose(
        camera,
        pts[idx],
        uv[idx],
        initial=start_pose,
        point_cov=cov[idx],
        pixels="opencv",
        attitude="rotvec",
        warn=False,
    )
    return idx, est


def run_frame(cfg: dict, exp: dict, rng: np.random.Generator) -> dict:
    """One frame through the whole pipeline: ``{"rows": [...], "frame": Frame, "detections": ...,
    "inliers": ..., "draws": ...}`` (the trial keeps the rows; the report draws the rest)."""
    from ..core.model import project
    from ..image.detect import detect
    from ..image.robust import reject_outliers
    from ..scene import render

    scene = cfg["scene"]
    camera, target = scene_objects(scene)
    band = tuple(exp["position"][2])
    fr = draw_frame(scene, band, camera, rng)
    pose = fr["pose"]
    res = {"rows": [], "frame": None, "detections": None, "inliers": None, "draws": fr}
    base = {"range": fr["range"], "band": [float(band[0]), float(band[1])], "phase_deg": fr["phase_deg"]}
    base["earth"] = fr["earth"]
    posed = dict(zip(("tx", "ty", "tz"), (float(v) for v in pose.position)))
    posed.update(zip(("phi", "theta", "psi"), (float(v) for v in pose.euler_rad)))

    def fail_all(msg):
        res["rows"] = [
            {"method": lab, **posed, "status": "error", "error": msg, "extra": dict(base)} for lab in exp["methods"]
        ]
        return res

    t0 = time.perf_counter()
    frame = render(
        camera,
        pose,
        target,
        fr["sun"],
        earth=fr["earth"],
        noise_sigma=scene["noise_sigma"],
        blur_sigma=scene["blur_sigma"],
        seed=fr["render_seed"],
    )
    res["frame"] = frame
    base["render_s"] = time.perf_counter() - t0
    base["n_visible_lit"] = int(np.count_nonzero(np.asarray(frame.visible) & np.asarray(frame.lit)))
    t0 = time.perf_counter()
    try:
        det = detect(frame.image, camera, target, fr["prior"], sun=fr["sun"], generic=scene["generic"])
    except HullnavError as exc:
        return fail_all(f"detect: {type(exc).__name__}: {exc}")
    res["detections"] = det
    pts, uv, cov = np.asarray(det.points, float), np.asarray(det.uv, float), np.asarray(det.cov, float)
    base.update(
        detect_s=time.perf_counter() - t0,
        n_detections=int(len(pts)),
        n_landmarks=int(np.count_nonzero(np.asarray(det.index) >= 0)),
    )
    if len(pts) < 6:
        return fail_all(f"too few detections ({len(pts)})")
    t0 = time.perf_counter()
    try:
        # the pixel threshold (not the covariances' Mahalanobis test): a match is wrong by pixels
        cons = reject_outliers(
            camera, pts, uv, threshold_px=scene["threshold_px"], seed=fr["method_seed"], pixels="opencv"
        )
    except HullnavError as exc:
        return fail_all(f"reject_outliers: {type(exc).__name__}: {exc}")
    base["reject_s"] = time.perf_counter() - t0
    inl = cons.inliers
    res["inliers"] = inl
    base["n_inliers"] = int(len(inl))
    # the truth of the matches: an inlier more than 9 px from its true projection is a wrong match
    resid = np.linalg.norm(project(camera, pose, pts[inl], pixels="opencv").xy - uv[inl], axis=1)
    wrong = ~(resid < 9.0)
    base["n_wrong_inliers"] = int(np.count_nonzero(wrong))
    if len(inl) < 6:
        return fail_all(f"too few inliers ({len(inl)})")
    P, U, C = pts[inl], uv[inl], cov[inl]
    start = cons.pose
    if start is None:  # the cold start failed (a small, far target): start from the prior instead
        from ..core.estimate import estimate_pose

        try:
            start = estimate_pose(camera, P, U, initial=fr["prior"], point_cov=C, pixels="opencv", warn=False).pose
        except HullnavError as exc:
            return fail_all(f"no start pose ({len(inl)} inliers): {type(exc).__name__}: {exc}")
    base["start"] = "consensus" if cons.pose is not None else "prior"
    # the noise model beyond the per-point covariances (docs/detect.md, "Coverage on the rendered
    # benchmark"): the frame's variance factor (>= 1) scales every covariance (selection unchanged),
    # and the generic features' common mode is added to each estimate's covariance
    from ..image.detect import MAX_VARIANCE_FACTOR, common_mode_covariance, frame_variance_factor

    common = np.asarray(det.index)[inl] < 0
    try:
        from ..core.estimate import estimate_pose as _est

        fit_all = _est(camera, P, U, initial=start, point_cov=C, pixels="opencv", warn=False)
        vf = frame_variance_factor(camera, P, U, C, fit_all.pose)
    except HullnavError:
        vf = 1.0
    base["variance_factor"] = vf
    if vf > MAX_VARIANCE_FACTOR:  # the matches fit no pose: a failure, not an estimate
        return fail_all(f"poor fit (variance factor {vf:.3g} > {MAX_VARIANCE_FACTOR:g})")
    C = C * vf
    for lab in exp["methods"]:
        m = cfg["methods"][lab]
        row = {"method": lab, **posed}
        try:
            t0 = time.perf_counter()
            k = None if m["method"] == "all" else min(int(m["k"] or scene["k"]), len(inl))
            tl = m["time_limit"] or scene["time_limit"]
            idx, est = _estimate_one(camera, P, U, C, m["options"]["spec"], k, fr["method_seed"], start, tl)
            dt = time.perf_counter() - t0
            err = pose_error(est.pose, pose)
            cov6 = np.asarray(est.covariance) + common_mode_covariance(camera, est.pose, P[idx], C[idx], common[idx])
            row.update(
                status="ok",
                k=int(len(idx)),
                n_visible=int(len(inl)),
                seconds=dt,
                indices=idx,
                pdop=float(math.sqrt(max(np.trace(cov6[:3, :3]), 0.0))),  # the predicted 1-sigma, m
                adop=float(math.sqrt(max(np.trace(cov6[3:, 3:]), 0.0))),  # rad (rotvec chart)
                extra={
                    **base,
                    **kelvins_score(est.pose.position, est.pose.rotation, pose.position, pose.rotation),
                    "err": [float(v) for v in err],
                    "pred_sd": [float(v) for v in np.sqrt(np.clip(np.diag(cov6), 0, None))],
                    "nees": nees(err, cov6),
                    "nees_position": nees(err[:3], cov6[:3, :3]),
                    "nees_attitude": nees(err[3:], cov6[3:, 3:]),
                    "wrong_selected": int(np.count_nonzero(wrong[idx])),
                },
            )
        except HullnavError as exc:
            row.update(status="error", error=f"{type(exc).__name__}: {exc}", extra=dict(base))
        res["rows"].append(row)
    return res


def speedplus_trial(cfg: dict, exp: dict, trial: int, rng: np.random.Generator) -> list[dict]:
    """One frame of the benchmark (:func:`run_frame`): one row per method label.

    Row: status/error, k, ``n_visible`` (the inliers the selection chose from), the true pose,
    ``pdop``/``adop`` holding the estimate's predicted 1-sigma position (m) and attitude (rad) error
    (sigma*DOP with the detections' covariances: the root trace of the covariance's blocks),
    ``seconds`` (the selection and the estimate), indices (into the inliers), and ``extra`` = the
    frame's draws, the detection counts, the errors, the score and the NEES."""
    return run_frame(cfg, exp, rng)["rows"]


def check_speedplus_config(cfg: dict) -> None:
    """The trial's own check: the scene table and every method (a known method name, k >= 4)."""
    from ..campaign.errors import ConfigError
    from ..core.select import methods as known

    scene = cfg.get("scene")
    if not isinstance(scene, dict):
        raise ConfigError("scene: missing (the speedplus trial needs the scene table)")
    for lab, m in cfg["methods"].items():
        if m["method"] not in known():
            raise ConfigError(f"methods.{lab}.method: unknown method {m['method']!r}")
    for g in cfg["grid"]:
        z = g["position"][2]
        if not (isinstance(z, list) and len(z) == 2 and 0 < z[0] < z[1]):
            raise ConfigError(f"grid {g['name']!r}: position[2] must be a range [lo, hi] of metres, got {z!r}")


def _register() -> None:
    from ..campaign.registry import register_trial

    assert register_trial(speedplus_trial, check=check_speedplus_config) == TRIAL


_register()


# --------------------------------------------------------------------------------------------
# the campaign


def band_name(band) -> str:
    return f"{float(band[0]):g}-{float(band[1]):g}m"


def _label(spec: str) -> str:
    return "".join(c if c.isalnum() or c == "-" else "_" for c in spec.replace(":", "_")) or "m"


def campaign_config(
    frames: int = 300,
    methods=DEFAULT_METHODS,
    *,
    bands=DEFAULT_BANDS,
    seed: int = 0,
    scene: dict | None = None,
) -> dict:
    """The benchmark as a normalised campaign configuration: one grid cell per range band with
    ``frames`` frames spread over the bands (at least one each), every method in every cell."""
    from ..campaign.config import normalise

    sc = dict(SCENE_DEFAULTS)
    for k, v in (scene or {}).items():
        if k not in sc:
            raise InvalidInputError(f"scene: unknown setting {k!r} (known: {', '.join(sc)})")
        sc[k] = v
    specs = [str(m).strip() for m in methods if str(m).strip()]
    if not specs:
        raise InvalidInputError("methods: no method given")
    mdefs, labels = {}, []
    for spec in specs:
        name, crit, _ = parse_spec(spec)
        lab = _label(spec)
        if lab in mdefs:
            raise InvalidInputError(f"methods: {spec!r} given twice")
        mdefs[lab] = {"method": name, "criterion": crit, "k": None, "options": {"spec": spec}}
        labels.append(lab)
    bands = [tuple(float(v) for v in b) for b in bands]
    if not bands:
        raise InvalidInputError("bands: no range band given")
    per = max(1, int(frames) // len(bands))
    grids = [
        {
            "name": band_name(b),
            "points": [max(4, len(labels))],  # nominal: a frame's points come from its detections
            "position": [0.0, 0.0, [b[0], b[1]]],
            "attitude_deg": [0.0, 0.0, 0.0],  # nominal: the attitude is drawn uniformly on SO(3)
            "methods": labels,
        }
        for b in bands
    ]
    raw = {
        "name": "speedplus",
        "study": "speedplus",
        "seed": int(seed),
        "trials": per,
        "trial": TRIAL,
        "scene": sc,
        "methods": mdefs,
        "grid": grids,
    }
    return normalise(raw)


def _band_stats(recs: list[dict], frames: int) -> dict:
    """Summary of one method over a set of frames (recs: the ``extra`` of its ok rows)."""
    nan = float("nan")
    out = {"frames": frames, "ok": len(recs), "failures": frames - len(recs)}
    if not recs:
        out.update(score=nan, score_position=nan, score_orientation=nan, nees_mean=nan, nees_share=nan, nees_band=None)
        return out
    nees_v = np.array([r["nees"] for r in recs], float)
    fin = np.isfinite(nees_v)
    lo, hi = CHI2_6_BAND
    band = chi2_mean_band(6, int(fin.sum())) if fin.any() else (nan, nan)
    mean = float(np.mean(nees_v[fin])) if fin.any() else nan
    out.update(
        score=float(np.mean([r["score"] for r in recs])),
        score_position=float(np.mean([r["score_position"] for r in recs])),
        score_orientation=float(np.mean([r["score_orientation"] for r in recs])),
        median_e_t=float(np.median([r["e_t"] for r in recs])),
        median_e_q_deg=float(np.degrees(np.median([r["e_q"] for r in recs]))),
        nees_mean=mean,
        nees_median=float(np.median(nees_v[fin])) if fin.any() else nan,
        nees_share=float(np.mean((nees_v[fin] >= lo) & (nees_v[fin] <= hi))) if fin.any() else nan,
        nees_band=[band[0], band[1]],
        nees_mean_inside=bool(band[0] <= mean <= band[1]),
        nees_position_mean=float(np.nanmean([r["nees_position"] for r in recs])),
        nees_attitude_mean=float(np.nanmean([r["nees_attitude"] for r in recs])),
        mean_k=float(np.mean([r["k"] for r in recs])),
        wrong_selected=int(sum(r["wrong_selected"] for r in recs)),
    )
    return out


def summarise(store) -> dict:
    """The benchmark's JSON-ready summary from a campaign store (a ``Store`` or its directory):
    per method ``score``, ``score_position``, ``score_orientation``, ``nees_mean``, ``nees_share``,
    overall and per range band; the detection statistics; ``timing``."""
    from ..campaign.config import expand
    from ..campaign.store import Store

    own = not isinstance(store, Store)
    st = Store(store, create=False) if own else store
    try:
        cfg = st.config()
        if cfg is None or cfg.get("study") != "speedplus":
            raise InvalidInputError(f"{st.path}: not a speedplus campaign")
        exps = {e.id: e for e in expand(cfg)}
        rows = list(st.rows("experiment_id, trial, method, status, error, k, seconds, extra"))
        runs = st.runs()
    finally:
        if own:
            st.close()
    M = cfg["methods"]
    labels = [lab for lab in cfg["grid"][0]["methods"]]
    specs = {lab: M[lab]["options"]["spec"] for lab in labels}
    acc: dict = {}
    frames: dict = {}
    errors: dict = {}
    det: dict = {}
    for eid, trial, lab, status, error, k, secs, extra in rows:
        e = exps.get(eid)
        if e is None or trial >= e.trials:
            continue
        b = band_name(e.position[2])
        x = json.loads(extra) if extra else {}
        frames.setdefault((lab, b), 0)
        frames[(lab, b)] += 1
        if status == "ok":
            x["k"], x["seconds"] = k, secs
            acc.setdefault((lab, b), []).append(x)
        else:
            errors.setdefault(specs[lab], {}).setdefault((error or "").split(" (")[0][:80], 0)
            errors[specs[lab]][(error or "").split(" (")[0][:80]] += 1
        if lab == labels[0]:
            det.setdefault(b, []).append(x)
    bands = [band_name(g["position"][2]) for g in cfg["grid"]]
    res: dict = {
        "study": "speedplus",
        "scene": cfg["scene"],
        "seed": cfg["seed"],
        "frames_per_band": cfg["trials"],
        "bands": bands,
        "methods": [specs[lab] for lab in labels],
        "kelvins_thresholds": {
            "position_m_per_m": KELVINS_POSITION_THRESHOLD,
            "orientation_deg": math.degrees(KELVINS_ORIENTATION_THRESHOLD),
        },
        "chi2_6_band": list(CHI2_6_BAND),
        "summary": {},
        "per_band": {},
        "errors": errors,
        "detections": {},
        "timing": {},
    }
    for lab in labels:
        allrec = [r for b in bands for r in acc.get((lab, b), [])]
        nf = sum(frames.get((lab, b), 0) for b in bands)
        res["summary"][specs[lab]] = _band_stats(allrec, nf)
        res["per_band"][specs[lab]] = {b: _band_stats(acc.get((lab, b), []), frames.get((lab, b), 0)) for b in bands}
    for b, xs in det.items():

        def mean_of(key, xs=xs):
            v = [x[key] for x in xs if key in x]
            return float(np.mean(v)) if v else float("nan")

        res["detections"][b] = {
            k: mean_of(k) for k in ("n_detections", "n_landmarks", "n_inliers", "n_wrong_inliers", "n_visible_lit")
        }
        res["timing"][b] = {k: mean_of(k) for k in ("render_s", "detect_s", "reject_s")}
    res["timing"]["runs"] = [
        {
            "executor": r["executor"],
            "workers": r["workers"],
            "trials": r["done"],
            "seconds": None if r["finished"] is None else r["finished"] - r["started"],
        }
        for r in runs
    ]
    return res


def speedplus(
    frames: int = 300,
    methods=DEFAULT_METHODS,
    *,
    bands=DEFAULT_BANDS,
    seed: int = 0,
    scene: dict | None = None,
    out=None,
    resume: bool = False,
    workers: int | None = 1,
    scheduler=None,
    progress: str | None = "quiet",
    commit_seconds: float = 5.0,
) -> dict:
    """The whole benchmark as a campaign into ``out`` (its ``results.sqlite``; a temporary folder
    when None); returns the summary of :func:`summarise`."""
    from .. import campaign

    cfg = campaign_config(frames, methods, bands=bands, seed=seed, scene=scene)
    with tempfile.TemporaryDirectory(prefix="hullnav-speedplus-") as tmp:
        where = Path(tmp if out is None else out)
        info = campaign.run(
            cfg,
            where,
            resume=resume,
            workers=workers,
            scheduler=scheduler,
            progress=progress,
            commit_seconds=commit_seconds,
        )
        res = summarise(where)
    res["timing"]["campaign"] = {
        k: info[k] for k in ("trials_run", "already", "trials_total", "wall_seconds", "workers", "executor")
    }
    return res
