"""Figures of ``hullnav validate``."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import hullnav.report  # noqa: F401  (sets the Agg backend)

AXES = ["t_x", "t_y", "t_z", "φ", "θ", "ψ"]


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


def _save(fig, path: Path) -> str:
    _no_empty_log(fig)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path.name


def figures(res: dict, out: Path) -> list[str]:
    out.mkdir(parents=True, exist_ok=True)
    methods = res["methods"]
    sigma = res["scenario"]["sigma_px"]
    names = []

    # 1. measured vs predicted, per method, both starts
    fig, axs = plt.subplots(1, 2, figsize=(10, 4))
    x = np.arange(len(methods))
    for ax, (key, pred, unit) in zip(
        axs, [("rms_position_m", "predicted_position_m", "m"), ("rms_attitude_rad", "predicted_attitude_rad", "rad")]
    ):
        ax.bar(x - 0.27, [res["main"]["truth"][m][pred] for m in methods], 0.27, label="predicted σ·DOP")
        ax.bar(x, [res["main"]["truth"][m][key] for m in methods], 0.27, label="measured (tracking start)")
        ax.bar(x + 0.27, [res["main"]["cold"][m][key] for m in methods], 0.27, label="measured (cold start)")
        ax.set_xticks(x, methods)
        ax.set_ylabel(f"RMS error ({unit})")
        ax.set_yscale("log")
        ax.set_title(("position" if unit == "m" else "attitude") + f", σ = {sigma} px")
    axs[0].legend(fontsize=8)
    names.append(_save(fig, out / "validation_main.png"))

    # 2. per-axis standard deviations
    fig, ax = plt.subplots(figsize=(8, 4))
    w = 0.8 / max(1, len(methods))
    for i, m in enumerate(methods):
        s = res["main"]["truth"][m]
        ratio = np.array(s["axis_std"]) / np.array(s["axis_predicted"])
        ax.bar(np.arange(6) + (i - (len(methods) - 1) / 2) * w, ratio, w, label=m)
    ax.axhline(1.0, color="k", lw=0.8)
    ax.set_xticks(np.arange(6), AXES)
    ax.set_ylabel("measured std / predicted std")
    ax.set_ylim(0.8, 1.2)
    ax.legend()
    ax.set_title("per-axis agreement (tracking start)")
    names.append(_save(fig, out / "validation_axes.png"))

    # 3. noise sweep
    fig, axs = plt.subplots(1, 2, figsize=(10, 4))
    sig = sorted(res["noise_sweep"], key=float)
    for m in methods:
        axs[0].plot([float(s) for s in sig], [res["noise_sweep"][s][m]["position_ratio"] for s in sig], "o-", label=m)
        axs[1].plot([float(s) for s in sig], [res["noise_sweep"][s][m]["attitude_ratio"] for s in sig], "o-", label=m)
    for ax, t in zip(axs, ["position", "attitude"]):
        ax.set_xscale("log")
        ax.axhline(1.0, color="k", lw=0.8)
        ax.axhspan(0.95, 1.05, color="0.9")
        ax.set_xlabel("image noise σ (px)")
        ax.set_ylabel("measured RMS / (σ·DOP)")
        ax.set_title(f"{t}: where the linear prediction fails")
    axs[0].legend()
    names.append(_save(fig, out / "validation_noise.png"))

    # 4. range sweep
    fig, axs = plt.subplots(1, 2, figsize=(10, 4))
    rs = sorted(res["range_sweep"], key=float)
    for m in methods:
        axs[0].plot(
            [float(r) for r in rs],
            [res["range_sweep"][r][m]["rms_position_m"] for r in rs],
            "o-",
            label=f"{m} measured",
        )
        axs[0].plot(
            [float(r) for r in rs], [res["range_sweep"][r][m]["predicted_position_m"] for r in rs], "k:", lw=0.8
        )
        axs[1].plot([float(r) for r in rs], [res["range_sweep"][r][m]["position_ratio"] for r in rs], "o-", label=m)
    axs[0].set_xscale("log")
    axs[0].set_yscale("log")
    axs[0].set_xlabel("range t_z (m)")
    axs[0].set_ylabel("RMS position error (m); dotted: σ·PDOP")
    axs[1].axhline(1.0, color="k", lw=0.8)
    axs[1].axhspan(0.95, 1.05, color="0.9")
    axs[1].set_xlabel("range t_z (m)")
    axs[1].set_ylabel("measured / predicted")
    axs[0].legend(fontsize=8)
    names.append(_save(fig, out / "validation_range.png"))

    # 5. estimator time (median per frame: robust to preemption on a shared machine)
    fig, ax = plt.subplots(figsize=(7, 4))
    med = res["timing"].get("estimator_median_seconds")
    if med is None:  # an older summary: the tracking-start mean only
        med = {"truth": res["timing"]["estimator_seconds"]}
    starts = [s for s in ("truth", "cold") if s in med]
    w = 0.8 / len(starts)
    for j, st in enumerate(starts):
        xs = np.arange(len(methods)) + (j - (len(starts) - 1) / 2) * w
        ax.bar(xs, [med[st][m] * 1e6 for m in methods], w, label={"truth": "tracking start", "cold": "cold start"}[st])
    for i, m in enumerate(methods):
        top = max(med[st][m] for st in starts) * 1e6
        ax.text(i, top, f"k={res['main']['truth'][m]['mean_k']:.1f}", ha="center", va="bottom")
    ax.set_xticks(np.arange(len(methods)), methods)
    ax.set_ylabel("estimate_pose time per frame, median (µs)")
    ax.set_title("estimator time on the selected subset")
    ax.legend(fontsize=8)
    names.append(_save(fig, out / "validation_time.png"))

    # 6. non-coplanar targets
    fig, axs = plt.subplots(1, 2, figsize=(10, 4))
    ds = sorted(res["depth_sweep"], key=float)
    for m in methods:
        axs[0].plot(
            [float(d) for d in ds],
            [res["depth_sweep"][d][m]["predicted_position_m"] / sigma for d in ds],
            "o-",
            label=m,
        )
        axs[1].plot(
            [float(d) for d in ds],
            [res["depth_sweep"][d][m]["predicted_attitude_rad"] / sigma for d in ds],
            "o-",
            label=m,
        )
    axs[0].set_ylabel("mean PDOP (m/px)")
    axs[1].set_ylabel("mean ADOP (rad/px)")
    for ax in axs:
        ax.set_xlabel("target depth extent (m); 0 = coplanar")
    axs[0].legend()
    fig.suptitle("non-coplanar targets: image-plane hull vs DOP-aware selection")
    names.append(_save(fig, out / "validation_noncoplanar.png"))
    return names
