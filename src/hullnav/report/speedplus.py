"""Figures of ``hullnav speedplus``: score against range, covariance coverage per method, example
frames with the selected keypoints drawn."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import hullnav.report  # noqa: F401  (sets the Agg backend)


def _save(fig, path: Path) -> str:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path.name


def _band_mid(b: str) -> float:
    lo, hi = b.rstrip("m").split("-")
    return (float(lo) + float(hi)) / 2


def figures(res: dict, out: Path, *, scene: dict | None = None, seed: int = 0, examples: int = 3) -> list[str]:
    """Draw the benchmark's figures into ``out``; returns their file names."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    methods, bands = res["methods"], res["bands"]
    names = []
    x = np.array([_band_mid(b) for b in bands])

    fig, axs = plt.subplots(1, 2, figsize=(11, 4))
    for m in methods:
        pb = res["per_band"][m]
        axs[0].plot(x, [pb[b]["score"] for b in bands], "o-", label=m)
        axs[1].plot(x, [pb[b]["ok"] / max(1, pb[b]["frames"]) for b in bands], "o-", label=m)
    axs[0].set_xlabel("range (m, band centre)")
    axs[0].set_ylabel("Kelvins score (lower is better)")
    axs[0].set_yscale("log")
    axs[0].legend(fontsize=8)
    axs[1].set_xlabel("range (m, band centre)")
    axs[1].set_ylabel("share of frames with a pose")
    axs[1].set_ylim(0, 1.05)
    names.append(_save(fig, out / "speedplus_score.png"))

    fig, axs = plt.subplots(1, 2, figsize=(11, 4))
    w = 0.8 / max(1, len(bands))
    xi = np.arange(len(methods))
    for j, b in enumerate(bands):
        mean = [res["per_band"][m][b]["nees_mean"] for m in methods]
        share = [res["per_band"][m][b]["nees_share"] for m in methods]
        axs[0].bar(xi + (j - (len(bands) - 1) / 2) * w, mean, w, label=b)
        axs[1].bar(xi + (j - (len(bands) - 1) / 2) * w, share, w, label=b)
    axs[0].axhline(6.0, color="k", lw=0.8)
    axs[0].set_ylabel("mean 6-D NEES (6 is consistent)")
    axs[0].set_yscale("log")
    axs[1].axhline(0.95, color="k", lw=0.8)
    axs[1].set_ylabel("share inside the 95 % chi-square(6) band")
    axs[1].set_ylim(0, 1.05)
    for ax in axs:
        ax.set_xticks(xi, methods, rotation=20)
        ax.legend(fontsize=8)
    names.append(_save(fig, out / "speedplus_coverage.png"))
    if scene is not None and examples > 0:
        names += example_frames(res, out, scene, seed, examples)
    return names


def example_frames(res: dict, out: Path, scene: dict, seed: int, examples: int = 3) -> list[str]:
    """Frame 0 of each band (at most ``examples``) re-run through the pipeline, with every inlier
    detection and the first selection method's points drawn."""
    from ..campaign.config import expand
    from ..campaign.trial import trial_rng
    from ..studies.speedplus import campaign_config, run_frame

    frames = res["frames_per_band"] * len(res["bands"])
    bands = [tuple(float(v) for v in b.rstrip("m").split("-")) for b in res["bands"]]
    cfg = campaign_config(frames, res["methods"], bands=bands, seed=seed, scene=scene)
    pick = next((m for m in res["methods"] if m.split(":")[0] not in ("all",)), res["methods"][0])
    names = []
    for e in expand(cfg)[:examples]:
        fr = run_frame(cfg, e.as_dict(), trial_rng(0, e.id, cfg["seed"]))
        if fr["frame"] is None:
            continue
        fig, ax = plt.subplots(figsize=(8, 5))
        ax.imshow(fr["frame"].image, cmap="gray", vmin=0, vmax=255)
        kp = np.asarray(fr["frame"].keypoints_px)
        vis = np.asarray(fr["frame"].visible)
        ax.plot(kp[vis, 0], kp[vis, 1], "+", color="yellow", ms=8, label="true keypoints (visible)")
        if fr["inliers"] is not None:
            uv = np.asarray(fr["detections"].uv)[fr["inliers"]]
            ax.plot(uv[:, 0], uv[:, 1], ".", color="cyan", ms=3, label="inlier detections")
            row = next((r for r in fr["rows"] if r["method"].startswith(pick.replace(":", "_"))), None)
            if row is not None and row.get("status") == "ok":
                s = uv[np.asarray(row["indices"])]
                ax.plot(s[:, 0], s[:, 1], "o", mfc="none", mec="red", ms=10, label=f"selected ({pick})")
        d = fr["draws"]
        ax.set_title(
            f"{e.position[2][0]:g}-{e.position[2][1]:g} m band: range {d['range']:.1f} m, phase "
            f"{d['phase_deg']:.0f}°{', Earth behind' if d['earth'] else ''}",
            fontsize=9,
        )
        ax.legend(fontsize=7, loc="lower right")
        ax.set_axis_off()
        names.append(_save(fig, out / f"speedplus_frame_{len(names)}.png"))
    return names
