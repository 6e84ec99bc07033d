"""Benchmark: the robust frame (outlier rejection + pose) against PoseLib and OpenCV, in one run.

On the same generated cases, side by side (issue #24 item 5):

* ``hullnav``: ``hullnav.reject_outliers(cam, pts, xy, threshold_px=T, confidence=c, pixels="opencv")``
  and its consensus pose ``.pose`` (whichever implementation is installed: this calls the public API);
* ``pose_from_image``: ``hullnav.pose_from_image(cam, pts, xy, "all", threshold_px=T, sigma_px=sigma,
  ransac={"confidence": c}, pixels="opencv")``, the user's whole-chain call (RANSAC, then the estimate
  and its covariance from every inlier);
* ``poselib``: ``poselib.estimate_absolute_pose`` (camera PINHOLE, or FULL_OPENCV with the same 8
  distortion terms; ``max_reproj_error`` = T, ``success_prob`` = c, every other option PoseLib's default:
  ``min_iterations`` 1000, ``max_iterations`` 100 000, ``dyn_num_trials_mult`` 3, Cauchy bundle adjustment);
* ``poselib_m``: the same with ``min_iterations`` / ``max_iterations`` matched to hullnav's defaults (read from
  ``reject_outliers``' signature: 50 / 5000 in the NumPy implementation);
* ``opencv``: ``cv2.solvePnPRansac(flags=SOLVEPNP_AP3P, reprojectionError=T, confidence=c,
  iterationsCount=hullnav's max_iterations)`` (its final fit on the inliers is EPnP) followed by ``cv2.solvePnPRefineLM`` on
  its inliers; both calls are timed.

T = 3 sigma (98.9 % of Gaussian inliers lie inside), c = 0.999 (hullnav's default), for every peer.

Cases: a SPEED+-like camera (``hullnav.scene.speedplus_camera``: 1920 x 1200, fx ~ 2988 px; pinhole, or
with the dataset's distortion), a target of side L ~ U(1, 2) m at range U(6, 12) m: "box" points uniform in
an L-cube with a uniformly random attitude, "planar" points uniform in an L-square (z = 0) tilted by at most
60 deg from facing the camera; only points inside the image are kept.  Gaussian noise sigma on both pixel
coordinates; a share of the points replaced by gross outliers, "pm300" (true pixel + U(-300, 300) px on
each coordinate) or "uniform" (anywhere in the image).  Each case comes from
``numpy.random.default_rng([seed, cell parameters..., case])``, so a cell's cases do not depend on which
other cells run.

Per cell and peer: the median and p90 time per call (``time.perf_counter`` around the call only, failed
calls included), two success rates ("1%/1deg": position error < 1 % of the range and rotation error < 1 deg;
"3sigma": the 6-D error (position, rotation vector of R_est R_true^T) inside the 3-sigma ellipsoid
(chi^2_6 < 20.06) of the covariance sigma^2 (H^T H)^-1 of the true inliers at the true pose), inlier recall
and precision against the true inlier set (the points not replaced by outliers), and the median position
(% of range) and rotation (deg) errors of the poses returned.  A call that raises or returns no pose is a
failure (recall 0, no precision).  OpenCV runs on one thread (``cv2.setNumThreads(1)``) and BLAS too.

    python benchmarks/bench_robust.py                  # the full grid (< 10 min on 2 quiet cores)
    python benchmarks/bench_robust.py --quick          # a few cells (< 1 min)
    python benchmarks/bench_robust.py --cells "n=11,100;out=30" --cells target=box --json out.json

``--cells KEY=V1,V2`` (repeatable, or ';'-separated) keeps the cells whose KEY is one of the values: keys
target (box, planar), n, out (outlier %), sigma (px), gross (pm300, uniform), cam (pinhole, dist).
"""

from __future__ import annotations

import argparse
import inspect
import json
import math
import os
import platform
import sys
import time
import warnings
from dataclasses import asdict, dataclass

for _v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import numpy as np  # noqa: E402

import hullnav  # noqa: E402
from hullnav.scene import speedplus_camera  # noqa: E402

try:
    import cv2
except ImportError:  # pragma: no cover
    cv2 = None
try:
    import poselib
except ImportError:  # pragma: no cover
    poselib = None

CONFIDENCE = 0.999  # hullnav's default; PoseLib's is 0.9999, OpenCV's 0.99
THRESHOLD_SIGMAS = 3.0


def _hullnav_default(name: str, fallback: int) -> int:
    """hullnav.reject_outliers' default for ``name`` (read from the installed signature)."""
    try:
        v = inspect.signature(hullnav.reject_outliers).parameters[name].default
    except (KeyError, TypeError, ValueError):  # pragma: no cover
        return fallback
    return int(v) if isinstance(v, int) and not isinstance(v, bool) else fallback


# hullnav.reject_outliers' iteration bounds (50 / 5000 in the NumPy implementation), given to the
# "equal settings" PoseLib peer and, as the maximum, to OpenCV.
HULLNAV_MIN_IT = _hullnav_default("min_iterations", 50)
HULLNAV_MAX_IT = _hullnav_default("max_iterations", 5000)
DEFAULT_CASES = 30  # the full grid: ~3.5 min on 2 loaded cores with the C++ core (the NumPy reject_outliers took ~15)
CHI2_6_3SIGMA = 20.062  # chi^2 quantile, 6 dof, 0.9973
PEERS = ("hullnav", "pose_from_image", "poselib", "poselib_m", "opencv")
LABELS = {
    "hullnav": "hullnav reject_outliers",
    "pose_from_image": "hullnav pose_from_image",
    "poselib": "PoseLib (default min_it 1000)",
    "poselib_m": f"PoseLib (min_it {HULLNAV_MIN_IT})",
    "opencv": "OpenCV AP3P+LM",
}
TARGETS = {"box": 0, "planar": 1}
GROSS = {"pm300": 0, "uniform": 1}
CAMS = {"pinhole": 0, "dist": 1}


@dataclass(frozen=True)
class Cell:
    target: str
    n: int
    out: int  # outlier share, percent
    sigma: float  # px
    gross: str
    cam: str

    @property
    def id(self) -> str:
        return f"{self.target} n={self.n} out={self.out}% σ={self.sigma:g} {self.gross} {self.cam}"

    def key(self) -> list[int]:
        return [TARGETS[self.target], self.n, self.out, round(self.sigma * 100), GROSS[self.gross], CAMS[self.cam]]


def full_grid() -> list[Cell]:
    """The default grid: n x outliers x target at sigma = 1 px, +-300 px outliers, pinhole (60 cells),
    then sigma 0.5 / 2 px, uniform outliers and the distorted camera at n = 11 and 100, 30 and 50 %."""
    cells = [
        Cell(t, n, o, 1.0, "pm300", "pinhole")
        for t in TARGETS
        for n in (6, 11, 30, 100, 300, 1000)
        for o in (0, 10, 30, 50, 60)
    ]
    for t in TARGETS:
        for n in (11, 100):
            for o in (30, 50):
                cells += [Cell(t, n, o, s, "pm300", "pinhole") for s in (0.5, 2.0)]
                cells.append(Cell(t, n, o, 1.0, "uniform", "pinhole"))
                cells.append(Cell(t, n, o, 1.0, "pm300", "dist"))
    return cells


def quick_grid() -> list[Cell]:
    return [
        Cell("box", 11, 30, 1.0, "pm300", "pinhole"),
        Cell("box", 100, 50, 1.0, "pm300", "pinhole"),
        Cell("planar", 30, 30, 1.0, "pm300", "pinhole"),
        Cell("box", 30, 30, 1.0, "uniform", "dist"),
    ]


def parse_filters(specs: list[str]) -> dict[str, set[str]]:
    keys = {"target", "n", "out", "sigma", "gross", "cam"}
    filt: dict[str, set[str]] = {}
    for spec in specs:
        for part in filter(None, (p.strip() for p in spec.split(";"))):
            k, sep, vals = part.partition("=")
            k = k.strip()
            if not sep or k not in keys:
                raise SystemExit(f"--cells: expected KEY=V1,V2 with KEY in {sorted(keys)}, got {part!r}")
            vs = {v.strip().rstrip("%") for v in vals.split(",") if v.strip()}
            filt[k] = filt.get(k, vs) & vs if k in filt else vs
    return filt


def keep(cell: Cell, filt: dict[str, set[str]]) -> bool:
    for k, vs in filt.items():
        v = getattr(cell, k)
        if isinstance(v, float):
            if not any(math.isclose(v, float(x)) for x in vs):
                return False
        elif str(v) not in vs:
            return False
    return True


# ----------------------------------------------------------------------------------------- cases
def _rotvec_matrix(a: np.ndarray) -> np.ndarray:
    th = float(np.linalg.norm(a))
    if th < 1e-300:
        return np.eye(3)
    k = a / th
    Kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(th) * Kx + (1 - math.cos(th)) * Kx @ Kx


def _rotation_angle(R: np.ndarray) -> float:
    return math.acos(max(-1.0, min(1.0, (np.trace(R) - 1) / 2)))


def _log_rotation(R: np.ndarray) -> np.ndarray:
    th = _rotation_angle(R)
    w = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    if th < 1e-8:
        return w / 2
    if th > math.pi - 1e-6:  # near pi: from the symmetric part
        B = (R + np.eye(3)) / 2
        k = np.sqrt(np.clip(np.diag(B), 0, None))
        i = int(np.argmax(k))
        k = B[i] / k[i]
        return th * k / np.linalg.norm(k)
    return th / (2 * math.sin(th)) * w


@dataclass
class Case:
    pts: np.ndarray  # (n, 3)
    xy: np.ndarray  # (n, 2) OpenCV pixels (distorted for the distorted camera)
    inlier: np.ndarray  # (n,) bool: not replaced by an outlier
    pose: object  # hullnav.Pose, the truth
    info_6: np.ndarray  # (6, 6) H^T H / sigma^2 of the true inliers at the truth (position, rotvec)
    range_m: float


def make_case(cam, cell: Cell, seed: int, case: int) -> Case:
    rng = np.random.default_rng([seed, *cell.key(), case])
    side = rng.uniform(1.0, 2.0)
    rng_m = rng.uniform(6.0, 12.0)
    if cell.target == "box":
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        R = hullnav.Pose.from_quaternion([0, 0, 0], q).rotation
    else:
        phi = rng.uniform(0, 2 * np.pi)
        tilt = math.radians(60.0) * math.sqrt(rng.uniform())  # uniform over the 60-deg cap's area
        axis = np.array([math.cos(phi), math.sin(phi), 0.0])
        R = _rotvec_matrix(axis * tilt) @ _rotvec_matrix(np.array([0, 0, rng.uniform(0, 2 * np.pi)]))
    t = rng_m * np.array([rng.uniform(-0.08, 0.08), rng.uniform(-0.05, 0.05), 1.0])
    t *= rng_m / np.linalg.norm(t)
    pose = hullnav.Pose.from_matrix(t, R)
    n = cell.n
    pts = np.zeros((0, 3))
    for _ in range(1000):
        X = rng.uniform(-side / 2, side / 2, (4 * n + 8, 3))
        if cell.target == "planar":
            X[:, 2] = 0.0
        pr = hullnav.project(cam, pose, X, pixels="opencv")
        ok = (
            (pr.status == 0)
            & (pr.xy[:, 0] >= 0)
            & (pr.xy[:, 0] <= cam.width)
            & (pr.xy[:, 1] >= 0)
            & (pr.xy[:, 1] <= cam.height)
        )
        pts = np.r_[pts, X[ok]]
        if len(pts) >= n:
            break
    pts = np.ascontiguousarray(pts[:n])
    true_xy = hullnav.project(cam, pose, pts, pixels="opencv").xy
    xy = true_xy + rng.normal(0.0, cell.sigma, (n, 2))
    k = round(cell.out * n / 100)
    bad = rng.choice(n, size=k, replace=False)
    if cell.gross == "pm300":
        xy[bad] = true_xy[bad] + rng.uniform(-300, 300, (k, 2))
    else:
        xy[bad] = rng.uniform([0, 0], [cam.width, cam.height], (k, 2))
    inlier = np.ones(n, bool)
    inlier[bad] = False
    H = hullnav.jacobian(cam, pose, pts[inlier], attitude="rotvec", only_visible=True).reshape(-1, 6)
    return Case(
        pts=pts,
        xy=np.ascontiguousarray(xy),
        inlier=inlier,
        pose=pose,
        info_6=H.T @ H / cell.sigma**2,
        range_m=float(np.linalg.norm(t)),
    )


# ----------------------------------------------------------------------------------------- peers
def make_peers(cam, cell: Cell) -> dict:
    T = THRESHOLD_SIGMAS * cell.sigma
    K, dist, _ = cam.to_opencv()
    dist8 = [float(v) for v in np.asarray(cam.distortion)]
    W, H = int(round(cam.width)), int(round(cam.height))
    if cam.is_pinhole:
        pl_cam = {"model": "PINHOLE", "width": W, "height": H, "params": [cam.fx, cam.fy, cam.cx, cam.cy]}
    else:
        pl_cam = {
            "model": "FULL_OPENCV",
            "width": W,
            "height": H,
            "params": [cam.fx, cam.fy, cam.cx, cam.cy, *dist8],
        }
    cv_dist = None if cam.is_pinhole else np.asarray(dist8)

    def h_reject(c: Case):
        r = hullnav.reject_outliers(cam, c.pts, c.xy, threshold_px=T, confidence=CONFIDENCE, pixels="opencv")
        h_reject.models.add(str(getattr(r, "model", "?")))  # which implementation answered ("dlt", "p3p", ...)
        return r.mask, r.pose

    h_reject.models = set()

    def h_pose(c: Case):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            r = hullnav.pose_from_image(
                cam,
                c.pts,
                c.xy,
                "all",
                threshold_px=T,
                sigma_px=cell.sigma,
                ransac={"confidence": CONFIDENCE},
                pixels="opencv",
            )
        return r.inlier_mask, r.pose

    peers = {"hullnav": h_reject, "pose_from_image": h_pose}
    if poselib is not None:
        opt_d = {"max_reproj_error": T, "success_prob": CONFIDENCE}
        opt_m = dict(opt_d, min_iterations=HULLNAV_MIN_IT, max_iterations=HULLNAV_MAX_IT)

        def pl(c: Case, opt):
            p, info = poselib.estimate_absolute_pose(c.xy, c.pts, pl_cam, opt, {})
            mask = np.asarray(info["inliers"], bool)
            if not mask.any():
                return mask, None
            return mask, (np.asarray(p.R), np.asarray(p.t))

        peers["poselib"] = lambda c: pl(c, opt_d)
        peers["poselib_m"] = lambda c: pl(c, opt_m)
    if cv2 is not None:

        def ocv(c: Case):
            ok, rvec, tvec, inl = cv2.solvePnPRansac(
                c.pts,
                c.xy,
                K,
                cv_dist,
                iterationsCount=HULLNAV_MAX_IT,
                reprojectionError=T,
                confidence=CONFIDENCE,
                flags=cv2.SOLVEPNP_AP3P,
            )
            mask = np.zeros(len(c.pts), bool)
            if not ok or inl is None or len(inl) < 4:
                return mask, None
            idx = inl.ravel()
            mask[idx] = True
            rvec, tvec = cv2.solvePnPRefineLM(c.pts[idx], c.xy[idx], K, cv_dist, rvec, tvec)
            return mask, (cv2.Rodrigues(rvec)[0], tvec.ravel())

        peers["opencv"] = ocv
    return peers


def score(c: Case, mask, pose) -> dict:
    out = {
        "ok": False,
        "ok3s": False,
        "recall": 0.0,
        "precision": float("nan"),
        "pos": float("nan"),
        "rot": float("nan"),
    }
    if mask is not None:
        mask = np.asarray(mask, bool)
        tp = int(np.count_nonzero(mask & c.inlier))
        out["recall"] = tp / max(1, int(np.count_nonzero(c.inlier)))
        if mask.any():
            out["precision"] = tp / int(np.count_nonzero(mask))
    if pose is None:
        out["recall"] = 0.0
        out["precision"] = float("nan")
        return out
    R, t = (pose.rotation, pose.position) if isinstance(pose, hullnav.Pose) else pose
    R, t = np.asarray(R, float), np.asarray(t, float).ravel()
    if not (np.isfinite(R).all() and np.isfinite(t).all()):
        return out
    dR = R @ c.pose.rotation.T
    dt = t - c.pose.position
    pos = float(np.linalg.norm(dt)) / c.range_m
    rot = math.degrees(_rotation_angle(dR))
    d = np.r_[dt, _log_rotation(dR)]
    d2 = float(d @ c.info_6 @ d)
    ok3 = int(np.count_nonzero(c.inlier)) >= 4 and d2 < CHI2_6_3SIGMA
    out.update(ok=bool(pos < 0.01 and rot < 1.0), ok3s=bool(ok3), pos=100 * pos, rot=rot)
    return out


def run_cell(cam, cell: Cell, cases: int, seed: int, warm: bool = True) -> dict:
    peers = make_peers(cam, cell)
    data = [make_case(cam, cell, seed, i) for i in range(cases)]
    if warm:  # the process's first calls (imports, caches): untimed
        for fn in peers.values():
            try:
                fn(data[0])
            except Exception:  # noqa: BLE001
                pass
    rec = {p: {"t": [], "s": []} for p in peers}
    names = list(peers)
    errors: dict[str, dict[str, int]] = {p: {} for p in peers}
    for i, c in enumerate(data):
        order = names[i % len(names) :] + names[: i % len(names)]  # rotate the order across cases
        for p in order:
            if cv2 is not None:
                cv2.setRNGSeed(seed * 1_000_003 + i)
            t0 = time.perf_counter()
            try:
                mask, pose = peers[p](c)
            except Exception as e:  # noqa: BLE001 -- a failed call is a failure of that peer
                mask, pose = None, None
                name = type(e).__name__
                if p in ("hullnav", "pose_from_image") and not isinstance(e, hullnav.HullnavError):
                    name = f"unexpected {name}: {str(e)[:120]}"  # not a documented refusal: a bug or a broken build
                errors[p][name] = errors[p].get(name, 0) + 1
            rec[p]["t"].append(time.perf_counter() - t0)
            rec[p]["s"].append(score(c, mask, pose))
    res = {}
    for p, r in rec.items():
        t = np.array(r["t"]) * 1e3
        s = r["s"]
        prec = [x["precision"] for x in s if np.isfinite(x["precision"])]
        pos = [x["pos"] for x in s if np.isfinite(x["pos"])]
        rot = [x["rot"] for x in s if np.isfinite(x["rot"])]
        res[p] = {
            "ms_median": float(np.median(t)),
            "ms_p90": float(np.percentile(t, 90)),
            "success": float(np.mean([x["ok"] for x in s])),
            "success_3sigma": float(np.mean([x["ok3s"] for x in s])),
            "recall": float(np.mean([x["recall"] for x in s])),
            "precision": float(np.mean(prec)) if prec else None,
            "pos_err_pct_median": float(np.median(pos)) if pos else None,
            "rot_err_deg_median": float(np.median(rot)) if rot else None,
            "poses": len(pos),
            "errors": errors[p],
        }
        if hasattr(peers[p], "models"):
            res[p]["models"] = sorted(peers[p].models)
    return {
        "id": cell.id,
        "cell": asdict(cell),
        "cases": cases,
        "threshold_px": THRESHOLD_SIGMAS * cell.sigma,
        "peers": res,
    }


# ----------------------------------------------------------------------------------------- report
def _ms(x: float) -> str:
    return f"{x:.3g}" if x < 100 else f"{x:.0f}"


def _ratio(a: dict, b: dict | None) -> str:
    return "–" if b is None else f"{a['ms_median'] / b['ms_median']:.2f}"


def tables(rows: list[dict]) -> str:
    have = [p for p in PEERS if rows and p in rows[0]["peers"]]
    out = ["Time per call, ms: median (p90); ratios of the medians (hullnav reject_outliers / peer).", ""]
    hdr = "| cell | " + " | ".join(LABELS[p] for p in have)
    ratios = [p for p in ("poselib", "poselib_m", "opencv") if p in have]
    hdr += "".join(
        f" | hullnav/{ {'poselib': 'PoseLib', 'poselib_m': f'PoseLib({HULLNAV_MIN_IT})', 'opencv': 'OpenCV'}[p] }"
        for p in ratios
    )
    out += [hdr + " |", "|---|" + "---:|" * (len(have) + len(ratios))]
    for r in rows:
        pr = r["peers"]
        line = f"| {r['id']} | " + " | ".join(f"{_ms(pr[p]['ms_median'])} ({_ms(pr[p]['ms_p90'])})" for p in have)
        line += "".join(f" | {_ratio(pr['hullnav'], pr[p])}" for p in ratios)
        out.append(line + " |")
    order = " / ".join(LABELS[p] for p in have)
    out += [
        "",
        f"Quality, per peer in the order {order}: success % (position < 1 % of range and rotation < 1°), "
        "success % (inside the 3σ ellipsoid of the truth's covariance), mean inlier recall and precision %, "
        "median position error (% of range) and rotation error (°) of the poses returned.",
        "",
        "| cell | success 1%/1° | success 3σ | recall | precision | pos. err. % | rot. err. ° |",
        "|---|---|---|---|---|---|---|",
    ]

    def f(v, fmt):
        return "–" if v is None else format(v, fmt)

    for r in rows:
        pr = [r["peers"][p] for p in have]
        out.append(
            f"| {r['id']} | "
            + " | ".join(
                [
                    "/".join(f"{100 * x['success']:.0f}" for x in pr),
                    "/".join(f"{100 * x['success_3sigma']:.0f}" for x in pr),
                    "/".join(f"{100 * x['recall']:.0f}" for x in pr),
                    "/".join(f(None if x["precision"] is None else 100 * x["precision"], ".0f") for x in pr),
                    "/".join(f(x["pos_err_pct_median"], ".2g") for x in pr),
                    "/".join(f(x["rot_err_deg_median"], ".2g") for x in pr),
                ]
            )
            + " |"
        )
    return "\n".join(out)


def summary(rows: list[dict], max_out: int = 50) -> dict:
    """Issue #24's targets on the rows up to ``max_out`` % outliers: hullnav's median time against
    PoseLib's at equal settings (``poselib_m``) and its success rates against PoseLib's and OpenCV's."""
    rows = [r for r in rows if r["cell"]["out"] <= max_out]
    res: dict = {"rows": len(rows), "max_out": max_out}
    if not rows or "poselib_m" not in rows[0]["peers"]:
        return res
    ratio = {r["id"]: r["peers"]["hullnav"]["ms_median"] / r["peers"]["poselib_m"]["ms_median"] for r in rows}
    res["time_ratio_poselib_m"] = {
        "min": min(ratio.values()),
        "median": float(np.median(list(ratio.values()))),
        "max": max(ratio.values()),
    }
    res["time_not_met"] = [k for k, v in ratio.items() if v > 1.0]
    for key in ("success", "success_3sigma"):
        res[f"{key}_not_met"] = [
            r["id"]
            for r in rows
            if r["peers"]["hullnav"][key]
            < max(r["peers"][p][key] for p in ("poselib", "poselib_m", "opencv") if p in r["peers"]) - 1e-12
        ]
    return res


def summary_text(s: dict) -> str:
    if "time_ratio_poselib_m" not in s:
        return ""
    q = s["time_ratio_poselib_m"]
    lines = [
        f"Targets on the {s['rows']} rows up to {s['max_out']} % outliers: hullnav reject_outliers' median time "
        f"<= PoseLib's at equal settings (min_it {HULLNAV_MIN_IT}): met on {s['rows'] - len(s['time_not_met'])} rows "
        f"(ratio {q['min']:.2f}-{q['max']:.2f}, median {q['median']:.2f});"
    ]
    for key, name in (("success", "1%/1°"), ("success_3sigma", "3σ")):
        bad = s[f"{key}_not_met"]
        lines.append(f"success ({name}) >= PoseLib's and OpenCV's: met on {s['rows'] - len(bad)} rows{_not_met(bad)};")
    return "\n".join(lines)


def _not_met(ids: list[str]) -> str:
    """The rows a target misses, grouped by n (ids listed where a group has at most 2)."""
    if not ids:
        return ""
    groups: dict[int, list[str]] = {}
    for i in ids:
        groups.setdefault(int(i.split("n=")[1].split()[0]), []).append(i)
    parts = [f"n={n}: {', '.join(g)}" if len(g) <= 2 else f"n={n}: {len(g)} rows" for n, g in sorted(groups.items())]
    return f" (not met: {'; '.join(parts)})"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--quick", action="store_true", help="a few cells, 10 cases each (< 1 min)")
    ap.add_argument("--cases", type=int, default=None, help=f"cases per cell (default {DEFAULT_CASES}; --quick 10)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--cells", action="append", default=[], metavar="KEY=V1,V2", help="keep only these cells")
    ap.add_argument("--json", metavar="OUT", help="write the results as JSON")
    a = ap.parse_args(argv)
    cells = quick_grid() if a.quick else full_grid()
    filt = parse_filters(a.cells)
    cells = [c for c in cells if keep(c, filt)]
    if not cells:
        print("no cell matches --cells", file=sys.stderr)
        return 2
    cases = a.cases if a.cases is not None else (10 if a.quick else DEFAULT_CASES)
    if cases < 1:
        print("--cases must be >= 1", file=sys.stderr)
        return 2
    if cv2 is not None:
        cv2.setNumThreads(1)
    cams = {"pinhole": speedplus_camera(distortion=False), "dist": speedplus_camera()}
    missing = [p for p, m in (("poselib", poselib), ("opencv", cv2)) if m is None]
    if missing:
        print(f"note: {', '.join(missing)} not installed: those peers are left out", file=sys.stderr)
    t_start = time.perf_counter()
    rows = []
    for i, cell in enumerate(cells):
        r = run_cell(cams[cell.cam], cell, cases, a.seed, warm=i == 0)
        rows.append(r)
        print(f"[{i + 1}/{len(cells)}] {cell.id}: {time.perf_counter() - t_start:.0f} s", file=sys.stderr, flush=True)
    wall = time.perf_counter() - t_start
    try:
        load = os.getloadavg()
    except OSError:  # pragma: no cover
        load = None
    setup = {
        "confidence": CONFIDENCE,
        "hullnav_iterations": [HULLNAV_MIN_IT, HULLNAV_MAX_IT],
        "threshold": f"{THRESHOLD_SIGMAS:g} sigma px",
        "cases_per_cell": cases,
        "seed": a.seed,
        "peers": {p: LABELS[p] for p in PEERS if p in rows[0]["peers"]},
        "versions": {
            "hullnav": getattr(hullnav, "__version__", "?"),
            "poselib": getattr(poselib, "__version__", None) if poselib else None,
            "opencv": cv2.__version__ if cv2 else None,
            "numpy": np.__version__,
            "python": platform.python_version(),
        },
        "reject_outliers": getattr(hullnav.reject_outliers, "__module__", "?"),
        # True once the C++ core's RANSAC (issue #24) is built into the installed extension
        "core_reject_outliers": hasattr(getattr(hullnav, "_core", None), "reject_outliers"),
        "machine": f"{platform.machine()}, {os.cpu_count()} CPUs",
        "loadavg_end": load,
        "wall_s": wall,
    }
    summ = summary(rows)
    unexpected: dict[str, int] = {}
    for r in rows:
        for p, v in r["peers"].items():
            for k, cnt in v["errors"].items():
                if k.startswith("unexpected"):
                    unexpected[f"{p}: {k}"] = unexpected.get(f"{p}: {k}", 0) + cnt
    for k, cnt in unexpected.items():
        print(f"WARNING: {k} ({cnt} calls, counted as failures)", file=sys.stderr)
    print(tables(rows))
    if summ.get("time_ratio_poselib_m"):
        print("\n" + summary_text(summ))
    print(
        f"\n{len(rows)} cells x {cases} cases in {wall:.0f} s; load average at the end "
        f"{'/'.join(f'{x:.2f}' for x in load) if load else '?'}; {setup['machine']}; reject_outliers from "
        f"{setup['reject_outliers']} (C++ core RANSAC in the extension: {setup['core_reject_outliers']})"
    )
    if a.json:
        with open(a.json, "w") as fh:
            json.dump({"setup": setup, "summary": summ, "cells": rows}, fh, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
