#!/usr/bin/env python3
"""Real photographs: calibrate, detect, select, estimate (issue #12; docs/cameras.md "Real photographs").

On OpenCV's chessboard calibration photographs (examples/data/opencv-chessboard, 9 x 6 inner corners,
25 mm squares assumed: the ``square_size`` of OpenCV's own left_intrinsics.yml):

1. detect the corners (``cv2.findChessboardCorners`` + ``cv2.cornerSubPix``) and calibrate
   (``cv2.calibrateCamera``, default flags: fx, fy, cx, cy, k1 k2 p1 p2 k3);
2. write the calibration with ``hullnav.write_camera`` (OpenCV FileStorage YAML) and read it back
   with ``hullnav.read_camera`` (and check it equals ``Camera.from_opencv(K, dist, size)``);
3. per image, on the raw detections (``pixels="opencv"``, no undistortion by hand):
   * ``estimate_pose`` on all corners against ``cv2.solvePnP`` + ``cv2.solvePnPRefineLM`` with K, dist;
   * the hull of the detections with ``select_from_image``'s default tolerance (and the strict hull);
   * k-subsets per method (hull, exchange, optimal, greedy, random; k = the hull's size, and
     ``--k`` more), linearised at the all-corner pose, and the pose from each subset against the
     all-corner pose;
   * sigma.DOP against the observed spread: sigma is estimated per image from the all-corner
     fit's residuals, sigma^2 = SSR / (2m - 6).  The all-corner pose x_all is the reference (there
     is no ground truth), so the quantity compared is the difference d = x_S - x_all of a subset's
     pose from it.  For least squares with independent noise of std sigma and S a subset of all
     corners, Cov(d) = sigma^2 (G_S - G_all) exactly in the linearisation (G = (H^T H)^-1, both at
     the all-corner pose), so the predicted RMS of |d_position| is
     sigma sqrt(PDOP_S^2 - PDOP_all^2).  It is compared with the observed |d| for the
     deterministic methods (one subset per image) and, for the spread, over ``--draws`` random
     k-subsets per image (a delete-(m-k) jackknife over the real detections: no synthetic noise).
     Normalised errors d^T Cov(d)^-1 d (NEES) should average 3 (position) / 6 (pose).

Writes ``real_images.json``, ``camera.yml`` and figures (``real_images_*.png``/``.jpg``) to ``--out``.

    python examples/real_images.py --out out/real_images            # all 13 images, ~1 min
    python examples/real_images.py --out /tmp/ri --images 3 --draws 20   # a quick run
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

import hullnav

DATA = Path(__file__).resolve().parent / "data" / "opencv-chessboard"
PATTERN = (9, 6)  # inner corners (columns, rows)
SQUARE_M = 0.025  # assumed: left_intrinsics.yml's square_size
CORNERS = (0, PATTERN[0] - 1, PATTERN[0] * (PATTERN[1] - 1), PATTERN[0] * PATTERN[1] - 1)
METHODS = ("hull", "exchange", "optimal", "greedy", "random")
TARGET_MM, TARGET_DEG = 0.05, 0.01


def board_points(square: float = SQUARE_M) -> np.ndarray:
    """The board's inner corners in OpenCV's detection order (x along the 9 columns first), metres."""
    i, j = np.meshgrid(np.arange(PATTERN[0]), np.arange(PATTERN[1]))
    return np.c_[i.ravel() * square, j.ravel() * square, np.zeros(i.size)].astype(np.float64)


def detect(cv2, path: Path, win: int = 7):
    """Grey image and the refined corners (54, 2) in OpenCV pixels, or None when not found.
    ``win``: cornerSubPix's half window (the window is 2 win + 1 px wide).  OpenCV's calibration
    sample uses 11 (23 x 23 px), about one square on the farther views here (squares of 22-37 px
    between neighbouring corners): the window then takes in the neighbouring corners and the board's border and biases
    the outer corners by up to 2.7 px (docs/cameras.md); 7 (15 x 15 px) is the default."""
    gray = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
    if gray is None:
        raise SystemExit(f"real_images: cannot read {path}")
    ok, c = cv2.findChessboardCorners(gray, PATTERN, flags=cv2.CALIB_CB_ADAPTIVE_THRESH + cv2.CALIB_CB_NORMALIZE_IMAGE)
    if not ok:
        return gray, None
    crit = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 30, 1e-3)
    c = cv2.cornerSubPix(gray, c, (win, win), (-1, -1), crit)
    return gray, c.reshape(-1, 2).astype(np.float64)


def square_px(uv: np.ndarray) -> float:
    """The smallest distance between neighbouring detected corners (px): the board's scale in the image."""
    g = uv.reshape(PATTERN[1], PATTERN[0], 2)
    return float(
        min(np.linalg.norm(np.diff(g, axis=0), axis=2).min(), np.linalg.norm(np.diff(g, axis=1), axis=2).min())
    )


def calibrate(cv2, board, detections, size):
    obj = [board.astype(np.float32)] * len(detections)
    img = [d.astype(np.float32).reshape(-1, 1, 2) for d in detections]
    rms, K, dist, rvecs, tvecs = cv2.calibrateCamera(obj, img, size, None, None)
    return float(rms), K, dist.ravel(), rvecs, tvecs


def solvepnp(cv2, board, uv, K, dist):
    ok, rvec, tvec = cv2.solvePnP(board, uv, K, dist, flags=cv2.SOLVEPNP_ITERATIVE)
    if not ok:
        raise RuntimeError("cv2.solvePnP failed")
    crit = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_COUNT, 200, 1e-15)
    rvec, tvec = cv2.solvePnPRefineLM(board, uv, K, dist, rvec, tvec, criteria=crit)
    return cv2.Rodrigues(rvec)[0], tvec.ravel()


def rotvec(R: np.ndarray) -> np.ndarray:
    """log(R) as a rotation vector (rad); R is a rotation matrix."""
    c = np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0)
    ang = np.arccos(c)
    w = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    if ang < 1e-7:
        return 0.5 * w
    return ang / (2.0 * np.sin(ang)) * w


def pose_diff(a: hullnav.Pose, b: hullnav.Pose) -> np.ndarray:
    """(t_a - t_b, log(C_a C_b^T)): the difference in the camera-frame rotation-vector chart
    (hullnav's attitude="rotvec", C' = exp([da]x) C), metres and radians."""
    Ra, Rb = np.asarray(a.rotation), np.asarray(b.rotation)
    return np.r_[np.asarray(a.position) - np.asarray(b.position), rotvec(Ra @ Rb.T)]


def nees(d: np.ndarray, C: np.ndarray) -> float:
    return float(d @ np.linalg.solve(C, d))


def analyse_image(cam, board, uv, name, ks, draws, seed, index, cv2, K, dist, time_limit):
    m = len(uv)
    # ---- all corners: hullnav vs OpenCV
    first = hullnav.estimate_pose(cam, board, uv, sigma_px=1.0, pixels="opencv", warn=False)
    sigma = first.reprojection_rms * np.sqrt(2 * m / (2 * m - 6))  # SSR / (2m - 6)
    est = hullnav.estimate_pose(cam, board, uv, sigma_px=sigma, pixels="opencv", attitude="rotvec")
    R_cv, t_cv = solvepnp(cv2, board, uv, K, dist)
    dpos_mm = 1e3 * float(np.linalg.norm(np.asarray(est.pose.position) - t_cv))
    drot_deg = float(np.degrees(np.linalg.norm(rotvec(np.asarray(est.pose.rotation) @ R_cv.T))))
    pose_all = est.pose
    G_all = hullnav.dop(cam, pose_all, board, sigma_px=sigma, attitude="rotvec")
    out = {
        "image": name,
        "n_corners": m,
        "square_px_min": square_px(uv),
        "sigma_px": sigma,
        "reprojection_rms_px": est.reprojection_rms,
        "fit_ok": bool(est.fit_ok),
        "rms_ratio": est.rms_ratio,
        "candidate": str(est.candidate),
        "position_m": np.asarray(pose_all.position).tolist(),
        "distance_m": float(np.linalg.norm(np.asarray(pose_all.position))),
        "vs_solvepnp": {
            "dpos_mm": dpos_mm,
            "drot_deg": drot_deg,
            "ok": dpos_mm <= TARGET_MM and drot_deg <= TARGET_DEG,
        },
        "pdop_all": G_all.pdop,
        "adop_all_rad": G_all.adop,
        "sigma_pdop_all_mm": 1e3 * sigma * G_all.pdop,
    }
    # ---- the hull of the real detections
    hull_default = hullnav.select_from_image(cam, board, uv, "hull", pixels="opencv", pose=pose_all)
    hull_strict = hullnav.select_from_image(cam, board, uv, "hull", pixels="opencv", pose=pose_all, hull_tol_px=0.0)
    out["hull"] = {
        "default_tol_px": hullnav.image.pipeline.MEASURED_HULL_TOL_PX,
        "indices": sorted(int(i) for i in hull_default.indices),
        "is_the_4_corners": set(int(i) for i in hull_default.indices) == set(CORNERS),
        "n_strict": int(len(hull_strict.indices)),
        "n_raw_distorted_strict": int(len(hullnav.convex_hull(uv))),
        "n_raw_distorted_tol1": int(len(hullnav.convex_hull(uv, tol_px=1.0))),
    }
    # ---- selection per method, pose from the subset vs the all-corner pose
    # the sets: "hull" (k = the hull's size, every method) and "k=8" etc. (every method but hull)
    h = len(hull_default.indices)
    out["sets"] = {}
    for label, k in [("hull", h)] + [(f"k={k}", k) for k in ks]:
        rows = {"k": k}
        for method in METHODS:
            if method == "hull" and label != "hull":
                continue
            if method == "random":
                rows[method] = random_subsets(cam, board, uv, pose_all, sigma, k, draws, index, seed, G_all)
                continue
            opts = {"time_limit": time_limit} if method == "optimal" else {}
            t0 = time.perf_counter()
            sel = hullnav.select_from_image(
                cam,
                board,
                uv,
                method,
                k=None if method == "hull" else k,
                sigma_px=sigma,
                pose=pose_all,
                pixels="opencv",
                **opts,
            )
            dt = time.perf_counter() - t0
            idx = np.sort(sel.indices)
            rows[method] = subset_row(cam, board, uv, pose_all, sigma, idx, G_all)
            if rows[method] is None:
                raise RuntimeError(f"{name}: {method} selected a degenerate subset {idx.tolist()}")
            rows[method].update(status=str(sel.status), select_s=dt)
        out["sets"][label] = rows
    return out


def subset_row(cam, board, uv, pose_all, sigma, idx, G_all):
    """The pose from the subset idx (refined from the all-corner pose) against the all-corner pose,
    or None when the subset cannot give a pose (4 collinear corners: DegenerateGeometryError)."""
    kw = dict(initial=pose_all, sigma_px=sigma, pixels="opencv", attitude="rotvec", warn=False)
    slow = False
    try:
        e = hullnav.estimate_pose(cam, board[idx], uv[idx], **kw)  # the default 50 iterations
    except hullnav.DegenerateGeometryError:
        return None
    except hullnav.NotConvergedError:
        # ill-conditioned subsets (3 collinear corners and one more) converge slowly: say so, and
        # take the converged pose
        slow = True
        e = hullnav.estimate_pose(cam, board[idx], uv[idx], max_iterations=2000, **kw)
    cold_same = None
    try:
        cold = hullnav.estimate_pose(cam, board[idx], uv[idx], sigma_px=sigma, pixels="opencv", warn=False)
        cold_same = bool(np.linalg.norm(np.asarray(cold.pose.position) - np.asarray(e.pose.position)) < 1e-6)
    except hullnav.HullnavError:
        cold_same = False
    G_S = hullnav.dop(cam, pose_all, board[idx], sigma_px=sigma, attitude="rotvec")
    d = pose_diff(e.pose, pose_all)
    Cd = np.asarray(G_S.covariance) - np.asarray(G_all.covariance)
    pred_pos = float(np.sqrt(max(np.trace(Cd[:3, :3]), 0.0)))
    return {
        "indices": [int(i) for i in idx],
        "pdop": G_S.pdop,
        "adop_rad": G_S.adop,
        "sigma_pdop_mm": 1e3 * sigma * G_S.pdop,
        "dpos_mm": 1e3 * float(np.linalg.norm(d[:3])),
        "drot_deg": float(np.degrees(np.linalg.norm(d[3:]))),
        "pred_dpos_mm": 1e3 * pred_pos,
        "pred_drot_deg": float(np.degrees(np.sqrt(max(np.trace(Cd[3:, 3:]), 0.0)))),
        "nees_pos": nees(d[:3], Cd[:3, :3]),
        "nees_pose": nees(d, Cd),
        "fit_ok": bool(e.fit_ok),
        "rms_ratio": e.rms_ratio,
        "cold_start_same_pose": cold_same,
        "iterations": int(e.iterations),
        "over_50_iterations": slow,
    }


def random_subsets(cam, board, uv, pose_all, sigma, k, draws, index, seed, G_all):
    """``draws`` random k-subsets (numpy.random.default_rng([index, draw, seed])): the observed
    spread of the subset poses around the all-corner pose against sigma sqrt(PDOP_S^2 - PDOP_all^2)."""
    m = len(uv)
    rows = []
    degenerate = 0
    for r in range(draws):
        idx = np.sort(np.random.default_rng([index, r, seed]).choice(m, size=k, replace=False))
        row = subset_row(cam, board, uv, pose_all, sigma, idx, G_all)
        if row is None:
            degenerate += 1
        else:
            rows.append(row)
    col = lambda key: np.array([x[key] for x in rows], dtype=float)  # noqa: E731
    dpos, pred = col("dpos_mm"), col("pred_dpos_mm")
    return {
        "draws": draws,
        "degenerate": degenerate,
        "over_50_iterations": int(sum(x["over_50_iterations"] for x in rows)),
        "median_dpos_mm": float(np.median(dpos)),
        "median_drot_deg": float(np.median(col("drot_deg"))),
        "median_sigma_pdop_mm": float(np.median(col("sigma_pdop_mm"))),
        "median_pdop": float(np.median(col("pdop"))),
        "rms_dpos_mm": float(np.sqrt(np.mean(dpos**2))),
        "rms_pred_dpos_mm": float(np.sqrt(np.mean(pred**2))),
        "spread_ratio": float(np.sqrt(np.mean(dpos**2) / np.mean(pred**2))),
        "mean_nees_pos": float(np.mean(col("nees_pos"))),
        "mean_nees_pose": float(np.mean(col("nees_pose"))),
        "fit_ok_fraction": float(np.mean(col("fit_ok"))),
        "cold_start_same_fraction": float(np.mean(col("cold_start_same_pose"))),
        "pairs_mm": np.c_[pred, dpos].round(6).tolist(),  # (predicted, observed) per draw
        "nees_pos_all": col("nees_pos").round(6).tolist(),
    }


def summarise(images, labels):
    s = {
        "n_images": len(images),
        "max_dpos_vs_solvepnp_mm": max(im["vs_solvepnp"]["dpos_mm"] for im in images),
        "max_drot_vs_solvepnp_deg": max(im["vs_solvepnp"]["drot_deg"] for im in images),
        "all_within_target": all(im["vs_solvepnp"]["ok"] for im in images),
        "hull_is_4_corners": sum(im["hull"]["is_the_4_corners"] for im in images),
        "sigma_px_range": [min(im["sigma_px"] for im in images), max(im["sigma_px"] for im in images)],
        "per_k": {},
    }
    for label in labels:
        per = {"k": sorted({im["sets"][label]["k"] for im in images})}
        for method in METHODS:
            rows = [im["sets"][label][method] for im in images if method in im["sets"][label]]
            if not rows:
                continue
            if method == "random":
                pairs = np.array([p for r in rows for p in r["pairs_mm"]])
                nz = np.array([v for r in rows for v in r["nees_pos_all"]])
                per[method] = {
                    "n": int(len(pairs)),
                    "median_dpos_mm": float(np.median(pairs[:, 1])),
                    "median_sigma_pdop_mm": float(np.median([r["median_sigma_pdop_mm"] for r in rows])),
                    "spread_ratio": float(np.sqrt(np.mean(pairs[:, 1] ** 2) / np.mean(pairs[:, 0] ** 2))),
                    "mean_nees_pos": float(np.mean(nz)),
                    "median_nees_pos": float(np.median(nz)),
                    "degenerate": int(sum(r["degenerate"] for r in rows)),
                    "over_50_iterations": int(sum(r["over_50_iterations"] for r in rows)),
                }
                continue
            dpos = np.array([r["dpos_mm"] for r in rows])
            pred = np.array([r["pred_dpos_mm"] for r in rows])
            per[method] = {
                "n": len(rows),
                "median_dpos_mm": float(np.median(dpos)),
                "median_sigma_pdop_mm": float(np.median([r["sigma_pdop_mm"] for r in rows])),
                "spread_ratio": float(np.sqrt(np.mean(dpos**2) / np.mean(pred**2))),
                "mean_nees_pos": float(np.mean([r["nees_pos"] for r in rows])),
                "median_nees_pos": float(np.median([r["nees_pos"] for r in rows])),
                "cold_start_same": int(sum(bool(r["cold_start_same_pose"]) for r in rows)),
            }
        s["per_k"][label] = per
    return s


def figures(out: Path, images, grays, detections, cam_info):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paths = []
    # 1. detections, hull and the selected subsets on two images
    show = [0, len(images) - 1] if len(images) > 1 else [0]
    k0 = "hull"
    fig, axes = plt.subplots(1, len(show), figsize=(6.2 * len(show), 4.9), squeeze=False)
    marks = {"exchange": ("o", "tab:orange", 110), "optimal": ("s", "tab:green", 60), "greedy": ("^", "tab:purple", 40)}
    for ax, i in zip(axes[0], show):
        im, uv = images[i], detections[i]
        ax.imshow(grays[i], cmap="gray")
        ax.plot(uv[:, 0], uv[:, 1], "+", color="cyan", ms=5, label="detected corners")
        h = im["hull"]["indices"]
        hv = uv[h]
        c = hv.mean(0)
        order = np.argsort(np.arctan2(hv[:, 1] - c[1], hv[:, 0] - c[0]))
        ring = np.r_[hv[order], hv[order][:1]]
        ax.plot(
            ring[:, 0],
            ring[:, 1],
            "-",
            color="red",
            lw=1.2,
            label=f"hull, tol {im['hull']['default_tol_px']:g} px ({len(h)})",
        )
        for meth, (mk, col, sz) in marks.items():
            idx = im["sets"][k0][meth]["indices"]
            ax.scatter(
                uv[idx, 0],
                uv[idx, 1],
                s=sz,
                facecolors="none",
                edgecolors=col,
                marker=mk,
                lw=1.4,
                label=f"{meth} k={im['sets'][k0]['k']}",
            )
        ax.set_title(f"{im['image']}: strict hull {im['hull']['n_strict']} vertices, tolerant {len(h)}", fontsize=9)
        ax.set_axis_off()
    axes[0][0].legend(fontsize=7, loc="lower left", framealpha=0.8)
    fig.tight_layout()
    p = out / "real_images_corners.jpg"  # photographs: JPEG keeps the file small
    fig.savefig(p, dpi=100, pil_kwargs={"quality": 85})
    plt.close(fig)
    paths.append(p)

    # 2. agreement with cv2.solvePnP on all corners
    names = [im["image"].replace(".jpg", "") for im in images]
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 3.4))
    x = np.arange(len(images))
    a1.bar(x, [max(im["vs_solvepnp"]["dpos_mm"], 1e-12) for im in images], color="tab:blue")
    a1.axhline(TARGET_MM, color="red", ls="--", lw=1, label=f"target {TARGET_MM} mm")
    a1.set_yscale("log")
    a1.set_ylabel("|t_hullnav - t_solvePnP| (mm)")
    a2.bar(x, [max(im["vs_solvepnp"]["drot_deg"], 1e-14) for im in images], color="tab:blue")
    a2.axhline(TARGET_DEG, color="red", ls="--", lw=1, label=f"target {TARGET_DEG}°")
    a2.set_yscale("log")
    a2.set_ylabel("rotation difference (°)")
    for a in (a1, a2):
        a.set_xticks(x, names, rotation=60, fontsize=7)
        a.legend(fontsize=7)
    fig.suptitle(
        "estimate_pose(pixels='opencv') vs cv2.solvePnP + solvePnPRefineLM, all 54 corners (25 mm squares assumed)",
        fontsize=9,
    )
    fig.tight_layout()
    p = out / "real_images_solvepnp.png"
    fig.savefig(p, dpi=110)
    plt.close(fig)
    paths.append(p)

    # 3. sigma.DOP vs observed: deterministic methods and random subsets
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10.5, 4.2))
    rnd = np.array([p for im in images for p in im["sets"][k0]["random"]["pairs_mm"]])
    a1.scatter(rnd[:, 0], rnd[:, 1], s=4, color="0.6", alpha=0.5, label=f"random, k = hull size ({len(rnd)})")
    style = {
        "hull": ("red", 22, True),
        "exchange": ("tab:orange", 60, False),
        "optimal": ("tab:green", 22, True),
        "greedy": ("tab:purple", 22, True),
    }
    for meth, (col, sz, filled) in style.items():
        pr = np.array(
            [
                [im["sets"][k0][meth]["pred_dpos_mm"], im["sets"][k0][meth]["dpos_mm"]]
                for im in images
                if meth in im["sets"][k0]
            ]
        )
        if len(pr):
            a1.scatter(
                pr[:, 0],
                pr[:, 1],
                s=sz,
                facecolors=col if filled else "none",
                edgecolors=col,
                lw=1.3,
                label=meth,
                zorder=3,
            )
    lo = max(1e-3, min(rnd[:, 0].min(), rnd[:, 1][rnd[:, 1] > 0].min()) * 0.8)
    hi = max(rnd.max(), 1.0) * 1.2
    a1.plot([lo, hi], [lo, hi], "k-", lw=0.8, label="observed = predicted RMS")
    a1.set_xscale("log")
    a1.set_yscale("log")
    a1.set_xlabel("predicted RMS |t_S - t_all| = σ·sqrt(PDOP_S² - PDOP_all²) (mm)")
    a1.set_ylabel("observed |t_S - t_all| (mm)")
    a1.legend(fontsize=7)
    nz = np.array([v for im in images for v in im["sets"][k0]["random"]["nees_pos_all"]])
    hi_n = np.quantile(nz, 0.98)
    bins = np.linspace(0.0, hi_n, 41)
    a2.hist(
        nz,
        bins=bins,
        weights=np.full(len(nz), 1.0 / (len(nz) * (bins[1] - bins[0]))),
        color="0.6",
        label=f"random, k = hull size: mean {nz.mean():.2f} ({np.mean(nz > hi_n):.0%} beyond the axis)",
    )
    xs = np.linspace(1e-3, hi_n, 200)
    a2.plot(xs, np.sqrt(xs / (2 * np.pi)) * np.exp(-xs / 2), "k-", lw=1, label="χ²(3) (consistent, mean 3)")
    a2.set_xlabel("position NEES  dᵀ Cov(d)⁻¹ d")
    a2.set_ylabel("density")
    a2.legend(fontsize=7)
    fig.suptitle(
        f"subset pose vs all-corner pose, σ from each image's all-corner residuals "
        f"({cam_info['sigma_range'][0]:.3f}–{cam_info['sigma_range'][1]:.3f} px)",
        fontsize=9,
    )
    fig.tight_layout()
    p = out / "real_images_dop.png"
    fig.savefig(p, dpi=110)
    plt.close(fig)
    paths.append(p)
    return paths


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--data", type=Path, default=DATA, help="folder with left*.jpg (default: the shipped set)")
    ap.add_argument("--out", type=Path, required=True, help="output folder (JSON, figures, camera.yml)")
    ap.add_argument("--images", type=int, default=None, help="use the first N images only (N >= 3)")
    ap.add_argument("--k", type=int, nargs="*", default=[8], help="subset sizes besides the hull's (default 8)")
    ap.add_argument("--draws", type=int, default=100, help="random k-subsets per image for the spread (default 100)")
    ap.add_argument("--seed", type=int, default=12, help="root seed of the random subsets")
    ap.add_argument("--time-limit", type=float, default=2.0, help="optimal's time limit per selection, s")
    ap.add_argument("--square-mm", type=float, default=1e3 * SQUARE_M, help="board square size, mm (assumed 25)")
    ap.add_argument(
        "--subpix-win",
        type=int,
        default=7,
        help="cornerSubPix half window, px (default 7; OpenCV's sample uses 11: see docs/cameras.md)",
    )
    ap.add_argument(
        "--synthetic",
        action="store_true",
        help="control: analyse synthetic corners instead of the detections (each image's all-corner "
        "pose projected through the calibration, plus iid N(0, sigma^2) with that image's sigma)",
    )
    ap.add_argument("--no-figures", action="store_true")
    a = ap.parse_args(argv)
    try:
        import cv2
    except ImportError:
        print("real_images: needs OpenCV (pip install opencv-python-headless)", file=sys.stderr)
        return 2
    files = sorted(a.data.glob("left[0-9]*.jpg"))
    if a.images is not None:
        if a.images < 3:
            print("real_images: --images must be at least 3 (calibration needs several views)", file=sys.stderr)
            return 2
        files = files[: a.images]
    if len(files) < 3:
        print(f"real_images: need at least 3 left*.jpg in {a.data}, found {len(files)}", file=sys.stderr)
        return 2
    if a.draws < 1 or any(k < 4 or k > 54 for k in a.k) or not 2 <= a.subpix_win <= 30:
        print("real_images: --draws >= 1, every --k in 4..54, --subpix-win in 2..30", file=sys.stderr)
        return 2
    a.out.mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()
    board = board_points(a.square_mm / 1e3)
    grays, dets, names, missed = [], [], [], []
    for f in files:
        g, uv = detect(cv2, f, a.subpix_win)
        if uv is None:
            missed.append(f.name)
            continue
        grays.append(g)
        dets.append(uv)
        names.append(f.name)
    size = (grays[0].shape[1], grays[0].shape[0])
    rms, K, dist, rvecs, tvecs = calibrate(cv2, board, dets, size)
    cam = hullnav.Camera.from_opencv(K, dist, size)
    yml = a.out / "camera.yml"
    hullnav.write_camera(cam, yml)
    back = hullnav.read_camera(yml)
    K2, d2, s2 = back.to_opencv()
    round_trip = float(max(np.max(np.abs(np.asarray(K2) - K)), np.max(np.abs(np.asarray(d2) - dist))))
    if round_trip != 0.0 or tuple(s2) != size:
        print(f"real_images: calibration file round trip differs by {round_trip:g}", file=sys.stderr)
    fs = cv2.FileStorage(str(yml), cv2.FILE_STORAGE_READ)  # and OpenCV reads what hullnav wrote
    cv_reads = bool(np.array_equal(fs.getNode("camera_matrix").mat(), K))
    fs.release()
    calib = {
        "rms_px": rms,
        "K": K.tolist(),
        "dist": dist.tolist(),
        "image_size": list(size),
        "n_images": len(dets),
        "flags": "default (fx, fy, cx, cy, k1 k2 p1 p2 k3)",
        "corner_subpix_window": [a.subpix_win, a.subpix_win],
        "file": yml.name,
        "read_back_max_abs_diff": round_trip,
        "opencv_reads_it": cv_reads,
    }
    ref = a.data / "left_intrinsics.yml"
    if ref.exists():
        rc = hullnav.read_camera(ref)
        calib["opencv_left_intrinsics_yml"] = {"K": np.asarray(rc.K).tolist(), "dist": list(rc.to_opencv()[1])}
    if a.synthetic:
        for i, uv in enumerate(dets):
            e = hullnav.estimate_pose(back, board, uv, pixels="opencv", warn=False)
            sig = e.reprojection_rms * np.sqrt(2 * len(uv) / (2 * len(uv) - 6))
            model = hullnav.project(back, e.pose, board, pixels="opencv").xy
            dets[i] = model + np.random.default_rng([i, a.seed, 7]).normal(0.0, sig, model.shape)
    images = []
    for i, (name, uv) in enumerate(zip(names, dets)):
        images.append(analyse_image(back, board, uv, name, a.k, a.draws, a.seed, i, cv2, K, dist, a.time_limit))
        # calibrateCamera's own extrinsics for this view (jointly fitted with the intrinsics)

        pa = np.asarray(images[-1]["position_m"])
        images[-1]["vs_calibration_extrinsics"] = {"dpos_mm": 1e3 * float(np.linalg.norm(pa - tvecs[i].ravel()))}
        print(
            f"{name}: sigma {images[-1]['sigma_px']:.3f} px, vs solvePnP {images[-1]['vs_solvepnp']['dpos_mm']:.2e} mm "
            f"{images[-1]['vs_solvepnp']['drot_deg']:.2e} deg, hull {len(images[-1]['hull']['indices'])} "
            f"(strict {images[-1]['hull']['n_strict']})",
            flush=True,
        )
    summary = summarise(images, list(images[0]["sets"]))
    summary["seconds"] = time.perf_counter() - t_start
    result = {
        "data": str(a.data),
        "square_size_mm": a.square_mm,
        "square_size_note": "assumed: left_intrinsics.yml's square_size (0.025); lengths scale with it",
        "pattern": list(PATTERN),
        "not_detected": missed,
        "calibration": calib,
        "synthetic_control": bool(a.synthetic),
        "sigma_note": "per image: sigma^2 = SSR / (2m - 6) of the all-corner fit",
        "reference_note": "subset poses are compared with the all-corner pose; predicted "
        "Cov(x_S - x_all) = sigma^2 (G_S - G_all) at the all-corner pose",
        "draws": a.draws,
        "seed": a.seed,
        "summary": summary,
        "images": images,
    }
    (a.out / "real_images.json").write_text(json.dumps(result, indent=1))
    if not a.no_figures:
        figures(a.out, images, grays, dets, {"sigma_range": summary["sigma_px_range"]})
    print(
        f"calibration rms {rms:.3f} px over {len(dets)} images; max vs solvePnP "
        f"{summary['max_dpos_vs_solvepnp_mm']:.2e} mm, {summary['max_drot_vs_solvepnp_deg']:.2e} deg; "
        f"hull = 4 corners on {summary['hull_is_4_corners']}/{len(images)}"
    )
    for label, per in summary["per_k"].items():
        for meth, r in per.items():
            if meth == "k":
                continue
            print(
                f"{label:<5} {meth:<9} median |dt| {r['median_dpos_mm']:.3f} mm, median sigma.PDOP "
                f"{r['median_sigma_pdop_mm']:.3f} mm, observed/predicted RMS {r['spread_ratio']:.2f}, "
                f"mean NEES {r['mean_nees_pos']:.2f} (n={r['n']})"
            )
    print(f"wrote {a.out / 'real_images.json'} ({summary['seconds']:.1f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
