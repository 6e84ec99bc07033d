"""The image-to-pose demo: render a textured plate, match features, reject outliers, select, estimate.

Numbers only (the figure is drawn by ``hullnav.report.pipeline``; the command line is
``hullnav demo``).  Needs the ``vision`` extra.

Why this pose: the paper's Table 1 camera (1280 x 768 px, f = 426.97 px) sees a 1 m plate at the
paper's 10 m range as a 43 px square, far too small for a feature detector.  The demo puts the
plate at 2.5 m (about 170 px across; ORB still finds a few hundred matches on ``astronaut``) with
the plate tilted by (20, -15, 10) degrees so that perspective matters.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass

import numpy as np

from ..core.errors import InvalidInputError
from ..core.estimate import estimate_pose
from ..core.model import Pose, dop, project
from ..image.pipeline import pose_from_image
from ._config import FOCAL_MM, HEIGHT, PIXEL_UM, WIDTH, SensorCamera


@dataclass(frozen=True)
class DemoConfig(SensorCamera):
    position: tuple = (0.2, -0.1, 2.5)  # m, target origin in the camera frame
    attitude_deg: tuple = (20.0, -15.0, 10.0)
    plate_m: float = 1.0
    texture: str = "astronaut"
    detector: str = "orb"
    n_features: int = 2000
    ratio: float = 0.85
    method: str = "hull"
    k: int | None = None
    threshold_px: float = 3.0
    noise_dn: float = 1.0
    supersample: int = 3
    seed: int = 0
    focal_mm: float = FOCAL_MM  # the paper's Table 1 sensor (hullnav.core.sensor)
    pixel_um: float = PIXEL_UM
    width: int = WIDTH
    height: int = HEIGHT

    def pose(self) -> Pose:
        return Pose.from_euler(list(self.position), list(self.attitude_deg), degrees=True)


def rotation_error_deg(a: Pose, b: Pose) -> float:
    """Angle of the rotation between two attitudes, degrees."""
    R = np.asarray(a.rotation) @ np.asarray(b.rotation).T
    return float(np.degrees(np.arccos(np.clip((np.trace(R) - 1) / 2, -1.0, 1.0))))


def pose_dict(p: Pose) -> dict:
    deg = np.asarray(p.euler_rad) / (np.pi / 180)  # as the C++ Pose converts (bit for bit)
    return {"position": [float(v) for v in p.position], "attitude_deg": [float(v) for v in deg]}


def run_demo(cfg: DemoConfig = DemoConfig()) -> tuple[dict, dict]:
    """Run the demo. Returns (summary for demo.json, arrays for the figure)."""
    from ..image import vision as V

    if cfg.plate_m <= 0:
        raise InvalidInputError("plate size must be > 0")
    cam, truth = cfg.camera(), cfg.pose()
    t0 = time.perf_counter()
    tex = V.texture(cfg.texture)
    img = V.render_plate(
        cam,
        truth,
        tex,
        cfg.plate_m,
        supersample=cfg.supersample,
        noise_dn=cfg.noise_dn,
        rng=np.random.default_rng([cfg.seed, 1]),
    )
    t1 = time.perf_counter()
    uv_t, uv_i, info = V.match_features(tex, img, cfg.detector, cfg.n_features, cfg.ratio)
    t2 = time.perf_counter()
    pts = V.texture_to_target(uv_t, tex.shape, cfg.plate_m)
    xy = V.image_to_hullnav(cam, uv_i)
    if len(pts) < 8:
        raise InvalidInputError(f"only {len(pts)} feature matches: move the plate closer or use another texture")
    res = pose_from_image(cam, pts, xy, cfg.method, cfg.k, threshold_px=cfg.threshold_px, seed=cfg.seed)
    t3 = time.perf_counter()
    inl = res.consensus.mask
    # For comparison: the estimate from every inlier (what selection saves).
    t_all = time.perf_counter()
    est_all = estimate_pose(cam, pts[inl], xy[inl])
    t_all = time.perf_counter() - t_all
    t_sel = time.perf_counter()
    estimate_pose(cam, pts[res.selection.indices], xy[res.selection.indices])
    t_sel = time.perf_counter() - t_sel
    # How far the matches really are from where the true pose puts them (ground truth for the figure).
    r_true = np.linalg.norm(project(cam, truth, pts).xy - xy, axis=1)
    sigma = float(res.consensus.rms_px)
    d_true = dop(cam, truth, pts, subset=res.selection.indices, only_visible=True)
    d_all = dop(cam, truth, pts, subset=np.flatnonzero(inl), only_visible=True)
    est = res.pose
    summary = {
        "config": {k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(cfg).items()},
        "camera": {"fx": cam.fx, "fy": cam.fy, "cx": cam.cx, "cy": cam.cy, "width": cam.width, "height": cam.height},
        "true": pose_dict(truth),
        "estimated": pose_dict(est),
        "estimated_all_inliers": pose_dict(est_all.pose),
        "position_error_m": float(np.linalg.norm(est.position - truth.position)),
        "attitude_error_deg": rotation_error_deg(est, truth),
        "position_error_all_inliers_m": float(np.linalg.norm(est_all.pose.position - truth.position)),
        "attitude_error_all_inliers_deg": rotation_error_deg(est_all.pose, truth),
        "n_features": int(len(pts)),
        "n_inliers": int(inl.sum()),
        "n_selected": int(res.selection.k),
        "n_true_outliers": int(np.sum(r_true > cfg.threshold_px)),
        "n_true_outliers_kept": int(np.sum(inl & (r_true > cfg.threshold_px))),
        "method": cfg.method,
        "dop": {
            "pdop": res.selection.pdop,
            "adop": res.selection.adop,
            "gdop": res.selection.gdop,
            "at": "the consensus pose",
            "units": {"pdop": "m/px", "adop": "rad/px"},
        },
        "dop_true_pose": {"pdop": d_true.pdop, "adop": d_true.adop, "gdop": d_true.gdop},
        "dop_all_inliers": {"pdop": d_all.pdop, "adop": d_all.adop, "gdop": d_all.gdop},
        "sigma_px": sigma,
        "predicted_position_sigma_m": sigma * res.selection.pdop,
        "predicted_attitude_sigma_deg": float(np.degrees(sigma * res.selection.adop)),
        "predicted_position_sigma_all_inliers_m": sigma * d_all.pdop,
        "predicted_attitude_sigma_all_inliers_deg": float(np.degrees(sigma * d_all.adop)),
        "predicted": "σ·PDOP and σ·ADOP: the RMS of the 3-D position error and of the attitude error "
        "(Euler angles) that σ px of independent image noise gives; σ = the consensus RMS",
        "reprojection_rms_px": float(res.estimate.reprojection_rms),
        "matching": info,
        "ransac": res.consensus.as_dict(),
        "seconds": {
            "render": t1 - t0,
            "match": t2 - t1,
            "pipeline": t3 - t2,
            **res.seconds,
            "estimate_selected_cold": t_sel,
            "estimate_all_inliers_cold": t_all,
        },
    }
    arrays = {
        "image": img,
        "xy": xy,
        "inliers": inl,
        "selected": res.selection.indices,
        "camera": cam,
        "true": truth,
        "estimated": est,
        "plate_m": cfg.plate_m,
        "tex_shape": tex.shape,
    }
    return summary, arrays


# --------------------------------------------------------------------------------------------
# the rendered spacecraft (the default demo): one SPEED+-style frame with exact truth


@dataclass(frozen=True)
class SpacecraftDemoConfig:
    """One rendered frame of a shipped target through the benchmark's pipeline
    (:func:`hullnav.studies.speedplus.run_frame`'s steps at a chosen pose)."""

    target: str = "tango"
    position: tuple = (0.3, -0.2, 8.0)  # m, target origin in the camera frame (SPEED+ camera)
    attitude_deg: tuple = (30.0, 20.0, 40.0)  # the paper's Euler angles
    sun: tuple = (0.4, -0.6, -0.7)  # towards the Sun, camera frame (normalised here)
    earth: bool = False
    method: str = "exchange"
    k: int = 8
    threshold_px: float = 3.0
    prior_position_m: tuple = (0.05, -0.04, 0.08)  # the prior's error (a tracking filter's prediction)
    prior_attitude_deg: tuple = (1.0, -1.5, 1.0)
    seed: int = 0

    def pose(self) -> Pose:
        return Pose.from_euler(list(self.position), list(self.attitude_deg), degrees=True)


def run_spacecraft_demo(cfg: SpacecraftDemoConfig = SpacecraftDemoConfig()) -> tuple[dict, dict]:
    """Render the target, detect its landmarks and generic features around the prior, reject
    outliers, select ``k`` with ``method`` and estimate with the detections' covariances; the same
    from every inlier for comparison.  Returns (summary for demo.json, arrays for the figure)."""
    from ..core.errors import HullnavError
    from ..image.detect import detect
    from ..image.robust import reject_outliers
    from ..scene import render, speedplus_camera, targets
    from .speedplus import _estimate_one, expm_so3, kelvins_score, nees, pose_error

    cam, truth = speedplus_camera(), cfg.pose()
    target = targets.get(cfg.target)
    sun = np.asarray(cfg.sun, float)
    if not (np.all(np.isfinite(sun)) and np.linalg.norm(sun) > 0):
        raise InvalidInputError(f"sun: a finite non-zero direction, got {cfg.sun}")
    sun = sun / np.linalg.norm(sun)
    prior = Pose.from_matrix(
        np.asarray(truth.position) + cfg.prior_position_m,
        expm_so3(np.radians(cfg.prior_attitude_deg)) @ np.asarray(truth.rotation),
    )
    t0 = time.perf_counter()
    frame = render(cam, truth, target, sun, earth=cfg.earth, seed=cfg.seed)
    t1 = time.perf_counter()
    det = detect(frame.image, cam, target, prior, sun=sun, seed=cfg.seed)
    t2 = time.perf_counter()
    pts, uv, cov = np.asarray(det.points), np.asarray(det.uv), np.asarray(det.cov)
    if len(pts) < 6:
        raise InvalidInputError(f"only {len(pts)} detections: choose another pose or Sun direction")
    cons = reject_outliers(cam, pts, uv, threshold_px=cfg.threshold_px, seed=cfg.seed, pixels="opencv")
    inl = cons.inliers
    start = cons.pose if cons.pose is not None else prior
    t3 = time.perf_counter()
    out = {}
    for name, spec, k in (("selected", cfg.method, cfg.k), ("all_inliers", "all", None)):
        try:
            idx, est = _estimate_one(
                cam, pts[inl], uv[inl], cov[inl], spec, None if k is None else min(k, len(inl)), cfg.seed, start, 0.5
            )
        except HullnavError as exc:
            raise InvalidInputError(f"{spec}: {exc}") from None
        err = pose_error(est.pose, truth)
        P = np.asarray(est.covariance)
        out[name] = {
            "indices": [int(i) for i in inl[idx]],
            "estimated": pose_dict(est.pose),
            "position_error_m": float(np.linalg.norm(err[:3])),
            "attitude_error_deg": float(np.degrees(np.linalg.norm(err[3:]))),
            "predicted_position_sigma_m": float(np.sqrt(np.trace(P[:3, :3]))),
            "predicted_attitude_sigma_deg": float(np.degrees(np.sqrt(np.trace(P[3:, 3:])))),
            "nees": nees(err, P),
            **kelvins_score(est.pose.position, est.pose.rotation, truth.position, truth.rotation),
        }
    t4 = time.perf_counter()
    summary = {
        "scene": "spacecraft",
        "config": {k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(cfg).items()},
        "camera": {"fx": cam.fx, "fy": cam.fy, "cx": cam.cx, "cy": cam.cy, "width": cam.width, "height": cam.height},
        "true": pose_dict(truth),
        "prior": pose_dict(prior),
        "n_detections": int(len(pts)),
        "n_landmarks": int(np.count_nonzero(np.asarray(det.index) >= 0)),
        "n_inliers": int(len(inl)),
        "method": cfg.method,
        **out,
        "predicted": "the root trace of the estimate's covariance blocks (m, deg): sigma*DOP with the "
        "detections' per-point image covariances; NEES in the rotation-vector chart (6 is consistent)",
        "seconds": {"render": t1 - t0, "detect": t2 - t1, "reject": t3 - t2, "select_estimate": t4 - t3},
    }
    arrays = {"frame": frame, "uv": uv, "inliers": inl, "selected": np.asarray(out["selected"]["indices"])}
    return summary, arrays
