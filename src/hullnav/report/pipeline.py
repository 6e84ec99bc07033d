"""Figures of ``hullnav demo`` and ``hullnav approach``."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import hullnav.report  # noqa: F401  (sets the Agg backend)

COLORS = {
    "hull": "C0",
    "chan": "C9",
    "exchange": "C1",
    "greedy": "C2",
    "optimal": "C3",
    "all": "C7",
    "random": "C5",
    "max-area": "C4",
    "relaxation": "C6",
    "brute-force": "C8",
}


def _no_empty_log(fig) -> None:
    """Draw linear any log-scaled axis with no positive finite data (e.g. every trial failed):
    matplotlib refuses to draw such an axis ("Data has no positive values")."""
    for ax in fig.axes:
        for name in ("x", "y"):
            if getattr(ax, f"get_{name}scale")() != "log":
                continue
            i = 0 if name == "x" else 1
            vals = [np.asarray(ln.get_xydata(), dtype=float).reshape(-1, 2)[:, i] for ln in ax.get_lines()]
            for p in ax.patches:
                try:
                    b = p.get_bbox()
                except Exception:  # noqa: BLE001 (a patch without a box holds no data)
                    continue
                vals.append(np.array([b.x0, b.x1] if i == 0 else [b.y0, b.y1], dtype=float))
            v = np.concatenate(vals) if vals else np.zeros(0)
            if not np.any(np.isfinite(v) & (v > 0)):
                getattr(ax, f"set_{name}scale")("linear")


def _save(fig, path: Path, dpi=110) -> str:
    _no_empty_log(fig)
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path.name


def demo_figure(arrays: dict, summary: dict, path: Path) -> str:
    """demo.png: the rendered view (cropped to the plate), the matches (inliers, rejected
    outliers), the convex hull of the inliers, the selected points and the target axes reprojected
    at the estimated pose (solid) and the true pose (dashed)."""
    from ..core.hull import convex_hull
    from ..core.model import project

    img, xy, inl, sel = arrays["image"], arrays["xy"], arrays["inliers"], arrays["selected"]
    cam, truth, est, s = arrays["camera"], arrays["true"], arrays["estimated"], arrays["plate_m"]
    off = np.array([cam.cx - 0.5, cam.cy - 0.5])  # hullnav coordinates -> OpenCV pixel centres
    uv = xy + off
    h, w = arrays["tex_shape"][:2]
    half = np.array([s / 2, s * h / w / 2])
    corners = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]]) * np.r_[half, 0]
    cuv = project(cam, truth, corners).xy + off
    lo, hi = cuv.min(0) - 45, cuv.max(0) + 45
    lo = np.maximum(lo, 0)
    hi = np.minimum(hi, [cam.width, cam.height])
    fig, ax = plt.subplots(figsize=(8, 8 * (hi[1] - lo[1]) / (hi[0] - lo[0]) + 0.6))
    ax.imshow(img, cmap="gray", vmin=0, vmax=255, interpolation="nearest")
    ax.plot(uv[inl, 0], uv[inl, 1], ".", color="lime", ms=3, label=f"inliers ({int(inl.sum())})")
    ax.plot(uv[~inl, 0], uv[~inl, 1], "x", color="red", ms=5, mew=1.2, label=f"rejected outliers ({int((~inl).sum())})")
    hi_idx = np.flatnonzero(inl)[convex_hull(xy[inl])]
    loop = np.r_[hi_idx, hi_idx[:1]]
    ax.plot(uv[loop, 0], uv[loop, 1], "-", color="cyan", lw=1.2, label=f"hull of the inliers ({len(hi_idx)})")
    ax.plot(
        uv[sel, 0],
        uv[sel, 1],
        "o",
        mfc="none",
        mec="yellow",
        ms=11,
        mew=1.8,
        label=f"selected ({len(sel)}, {summary['method']})",
    )
    L = 0.4 * s
    axes = np.array([[0, 0, 0], [L, 0, 0], [0, L, 0], [0, 0, -L]])
    from matplotlib.lines import Line2D

    axis_colors = ("red", "lime", "dodgerblue")
    # the estimate first, thick and translucent; the truth on top, thin and dashed, so both show
    for pose, style in (
        (est, dict(ls="-", lw=3.0, alpha=0.55, zorder=3)),
        (truth, dict(ls=(0, (4, 2)), lw=1.4, alpha=1.0, zorder=4)),
    ):
        a = project(cam, pose, axes).xy + off
        for j, c in zip(range(1, 4), axis_colors):
            ax.plot([a[0, 0], a[j, 0]], [a[0, 1], a[j, 1]], color=c, **style)
    handles, labels = ax.get_legend_handles_labels()
    for c, name in zip(axis_colors, ("x", "y", "−z")):
        handles.append(Line2D([], [], color=c, lw=2.2))
        labels.append(f"target {name} axis")
    handles += [Line2D([], [], color="k", lw=3.0, alpha=0.55), Line2D([], [], color="k", lw=1.4, ls=(0, (4, 2)))]
    labels += ["axes at the estimated pose", "axes at the true pose"]
    pred = (
        f"error (measured): {100 * summary['position_error_m']:.2f} cm, {summary['attitude_error_deg']:.3f}°\n"
        f"σ·DOP (predicted RMS): {100 * summary['predicted_position_sigma_m']:.2f} cm, "
        f"{summary['predicted_attitude_sigma_deg']:.3f}°\n"
        f"σ = {summary['sigma_px']:.3g} px (consensus RMS), PDOP {summary['dop']['pdop']:.3g} m/px, "
        f"ADOP {summary['dop']['adop']:.3g} rad/px"
    )
    ax.text(
        0.99,
        0.01,
        pred,
        transform=ax.transAxes,
        ha="right",
        va="bottom",
        fontsize=7.5,
        family="monospace",
        bbox=dict(boxstyle="round", fc="white", alpha=0.8),
    )
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(hi[1], lo[1])
    ax.set_xlabel("u (px)")
    ax.set_ylabel("v (px)")
    ax.set_title(
        f"{summary['n_features']} matches, {summary['n_inliers']} inliers, {summary['n_selected']} selected; "
        f"error {100 * summary['position_error_m']:.1f} cm, {summary['attitude_error_deg']:.2f}°\n"
        f"(crop of the {int(cam.width)}×{int(cam.height)} frame; plate at {truth.position[2]:.1f} m)",
        fontsize=10,
    )
    ax.legend(handles, labels, loc="lower left", fontsize=7, framealpha=0.7)
    return _save(fig, path)


def approach_figures(res: dict, out: Path) -> list[str]:
    out.mkdir(parents=True, exist_ok=True)
    rng_m = np.array(res["range_m"])
    methods = res["methods"]
    sigma = res["config"]["sigma_px"]
    names = []
    fig, axs = plt.subplots(1, 2, figsize=(11, 4.2), sharex=True)
    for m in methods:
        r = res["per_method"][m]
        c = COLORS.get(m)
        for ax, key, pred, scale in (
            (axs[0], "rms_position_m", "predicted_position_m", 1.0),
            (axs[1], "rms_attitude_rad", "predicted_attitude_rad", 180 / np.pi),
        ):
            ax.plot(rng_m, np.array(r[key], float) * scale, "-", color=c, lw=1.6, label=f"{m} (measured)")
            ax.plot(rng_m, np.array(r[pred], float) * scale, ":", color=c, lw=1.6, label=f"{m} (σ·DOP)")
    axs[0].set_ylabel("RMS position error (m)")
    axs[1].set_ylabel("RMS attitude error (deg)")
    for ax in axs:
        ax.set_xlabel("range (m)")
        ax.set_yscale("log")
        ax.invert_xaxis()
        ax.grid(alpha=0.3, which="both")
    axs[0].set_title(f"position error; σ = {sigma} px, {res['config']['outlier_fraction']:.0%} mismatches")
    axs[1].set_title(f"attitude error ({res['config']['trials']} noise draws per frame)")
    axs[1].legend(fontsize=7, ncol=2)
    names.append(_save(fig, out / "approach_error.png"))

    fig, axs = plt.subplots(1, 2, figsize=(11, 4.2), sharex=True)
    for m in methods:
        r = res["per_method"][m]
        te = np.array(r["estimate_seconds"]) * 1e6
        axs[0].plot(rng_m, te, "-", color=COLORS.get(m), label=f"{m}: estimator")
        axs[0].plot(
            rng_m, te + np.array(r["method_seconds"]) * 1e6, "--", color=COLORS.get(m), lw=1, label=f"{m}: + selection"
        )
        axs[1].plot(rng_m, r["k"], "-", color=COLORS.get(m), label=m)
    axs[0].set_ylabel(f"estimator time (µs; start: {res['config']['init']})")
    axs[0].set_yscale("log")
    axs[1].set_ylabel("points used k")
    for ax in axs:
        ax.set_xlabel("range (m)")
        ax.invert_xaxis()
        ax.grid(alpha=0.3, which="both")
    axs[0].set_title("estimator time from the selected points (dashed: + selection method)", fontsize=10)
    axs[1].set_title(
        f"points used (of {res['config']['n_points']} features; every method but 'all' takes k = hull size)",
        fontsize=10,
    )
    axs[0].legend(fontsize=7, ncol=2)
    names.append(_save(fig, out / "approach_time.png"))
    return names


def spacecraft_demo_figure(arrays: dict, summary: dict, path: Path) -> str:
    """The rendered frame with the true keypoints, the inlier detections and the selected ones."""
    fr = arrays["frame"]
    fig, ax = plt.subplots(figsize=(9, 5.8))
    ax.imshow(fr.image, cmap="gray", vmin=0, vmax=255)
    kp, vis = np.asarray(fr.keypoints_px), np.asarray(fr.visible)
    ax.plot(kp[vis, 0], kp[vis, 1], "+", color="yellow", ms=9, label="true keypoints (visible)")
    uv = np.asarray(arrays["uv"])
    ax.plot(uv[arrays["inliers"], 0], uv[arrays["inliers"], 1], ".", color="cyan", ms=4, label="inlier detections")
    s = uv[arrays["selected"]]
    ax.plot(s[:, 0], s[:, 1], "o", mfc="none", mec="red", ms=11, label=f"selected ({summary['method']})")
    m = mask_box(fr.mask)
    if m is not None:
        ax.set_xlim(m[0], m[1])
        ax.set_ylim(m[3], m[2])
    sel, al = summary["selected"], summary["all_inliers"]
    ax.set_title(
        f"{summary['method']} k={len(sel['indices'])}: {1000 * sel['position_error_m']:.1f} mm, "
        f"{sel['attitude_error_deg']:.3f}° (predicted {1000 * sel['predicted_position_sigma_m']:.1f} mm, "
        f"{sel['predicted_attitude_sigma_deg']:.3f}°); all {len(al['indices'])} inliers: "
        f"{1000 * al['position_error_m']:.1f} mm, {al['attitude_error_deg']:.3f}°",
        fontsize=9,
    )
    ax.legend(fontsize=8, loc="lower right")
    ax.set_axis_off()
    return _save(fig, path)


def mask_box(mask, margin: int = 60):
    """(x0, x1, y0, y1) around the target's pixels, or None."""
    ys, xs = np.nonzero(np.asarray(mask))
    if len(xs) == 0:
        return None
    h, w = np.asarray(mask).shape
    return max(0, xs.min() - margin), min(w, xs.max() + margin), max(0, ys.min() - margin), min(h, ys.max() + margin)
