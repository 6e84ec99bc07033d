"""Figures, table and JSON of a Basilisk approach (:func:`hullnav.basilisk.run_approach`).
Uses matplotlib (a base dependency of hullnav); the numeric modules of this package never import it."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

KEYS_MEAN = (
    "range_m",
    "meas_pos_err",
    "meas_att_err",
    "filt_pos_err",
    "filt_att_err",
    "filt_pos_3sigma",
    "filt_att_3sigma",
    "k",
    "reject_s",
    "select_s",
    "estimate_s",
    "select_estimate_s",
)


def _avg(recs, key, how="mean"):
    A = np.array([r[key] for r in recs], float)
    with np.errstate(all="ignore"):
        if how == "rms":
            return np.sqrt(np.nanmean(A**2, axis=0))
        if how == "median":
            return np.nanmedian(A, axis=0)
        return np.nanmean(A, axis=0)


def compact(res: dict) -> dict:
    """approach.json: config, summary, and per method the per-frame averages over the runs."""
    per = {}
    for m, recs in res["per_method"].items():
        d = {"t": recs[0]["t"]}
        for k in KEYS_MEAN:
            how = "rms" if k.endswith("_err") else ("median" if k.endswith("_s") else "mean")
            d[k] = [None if not np.isfinite(v) else float(v) for v in _avg(recs, k, how)]
        per[m] = d
    summ = {
        m: {
            k: (v if not isinstance(v, dict) else {kk: vv for kk, vv in v.items() if kk != "per_frame"})
            for k, v in s.items()
        }
        for m, s in res["summary"].items()
    }
    nees = {
        m: {k: s[k]["per_frame"] for k in ("meas_nees", "filt_pos_nees", "filt_att_nees", "nis")}
        for m, s in res["summary"].items()
    }
    out = {
        "config": res["config"],
        "methods": res["methods"],
        "runs": res["runs"],
        "seconds_total": res["seconds_total"],
        "summary": summ,
        "per_frame": per,
        "nees_per_frame": nees,
    }
    for k in ("campaign", "trials", "monte_carlo", "run_figures", "failed"):  # a Monte Carlo store's (load)
        if k in res:
            out[k] = res[k]
    out["phases"] = phases(res)
    return out


def table(res: dict) -> str:
    rows = [
        "| method | k | final RMS pos (mm) meas / filter | final RMS att (deg) meas / filter | "
        "pos NEES mean (share in 95 % bounds) | att NEES mean (share) | NIS mean (share) | meas NEES (6-D) | "
        "select+estimate median (ms) | in budget | estimator time vs all |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for m, s in res["summary"].items():
        f = lambda c: f"{c['mean']:.2f} ({100 * c['share_within']:.0f} %)"  # noqa: E731
        rows.append(
            f"| {m} | {s['mean_k']:.1f} | {1e3 * s['final_meas_rms_pos_m']:.2f} / {1e3 * s['final_filt_rms_pos_m']:.2f} | "
            f"{s['final_meas_rms_att_deg']:.3f} / {s['final_filt_rms_att_deg']:.3f} | {f(s['filt_pos_nees'])} | "
            f"{f(s['filt_att_nees'])} | {f(s['nis'])} | {f(s['meas_nees'])} | {s['median_select_estimate_ms']:.3f} | "
            f"{100 * s['in_budget_share']:.1f} % | {s.get('estimate_time_vs_all', float('nan')):.2f} |"
        )
    lo3, hi3 = next(iter(res["summary"].values()))["filt_pos_nees"]["bounds"]
    lo6, hi6 = next(iter(res["summary"].values()))["nis"]["bounds"]
    rows.append("")
    rows.append(
        f"{res['runs']} runs per method; 95 % two-sided bounds of the run-averaged NEES: "
        f"[{lo3:.2f}, {hi3:.2f}] (3 dof), [{lo6:.2f}, {hi6:.2f}] (6 dof); 'share' = frames inside them."
    )
    return "\n".join(rows)


def mc_table(res: dict) -> str:
    """The Monte Carlo table (:func:`hullnav.basilisk.montecarlo.monte_carlo`): per method, the
    average over the N runs of each run's mean NEES against chi2(N d)/N, the last frame's NEES
    (one epoch: the exact test), and the per-method figures of the issue's second target."""
    mc = res.get("monte_carlo") or {}
    if not mc:
        return ""
    f = lambda c: f"{c['mean']:.2f}{'' if c['within'] else ' ✗'}"  # noqa: E731
    rows = [
        "| method | runs | k | pos NEES (run mean) | att NEES (run mean) | NIS (run mean) | meas NEES (run mean) | "
        "pos NEES (last frame) | att NEES (last frame) | final RMS pos (mm) meas / filter | "
        "final RMS att (deg) meas / filter | frames in budget | estimator time vs all |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for m, s in mc.items():
        rows.append(
            f"| {m} | {s['runs']} | {s['mean_k']:.1f} | {f(s['mean_pos_nees'])} | {f(s['mean_att_nees'])} | "
            f"{f(s['mean_nis'])} | {f(s['mean_meas_nees'])} | {f(s['final_pos_nees'])} | {f(s['final_att_nees'])} | "
            f"{1e3 * s['final_meas_rms_pos_m']:.2f} / {1e3 * s['final_filt_rms_pos_m']:.2f} | "
            f"{s['final_meas_rms_att_deg']:.3f} / {s['final_filt_rms_att_deg']:.3f} | "
            f"{100 * s['in_budget_share']:.1f} % | {s.get('estimate_time_vs_all', float('nan')):.2f} |"
        )
    s0 = next(iter(mc.values()))
    lo3, hi3 = s0["mean_pos_nees"]["bounds"]
    lo6, hi6 = s0["mean_nis"]["bounds"]
    rows += [
        "",
        f"{s0['runs']} runs per method; two-sided 95 % bounds of the average over the runs, chi2(N d)/N: "
        f"[{lo3:.2f}, {hi3:.2f}] (3 dof), [{lo6:.2f}, {hi6:.2f}] (6 dof); ✗ = outside. 'run mean' = "
        "each run's NEES averaged over its frames, then over the runs (the bound is conservative for a "
        "time average); 'last frame' = one epoch, the exact test.",
    ]
    return "\n".join(rows)


#: range bands of :func:`phase_table` (m; the last row is the hold at the final range)
BANDS = ((20.0, float("inf")), (8.0, 20.0), (0.0, 8.0))


def phases(res: dict) -> dict:
    """Per method and range band (approach: range > 20 m, 8-20 m, < 8 m; then the hold): the
    run-averaged NEES (position, attitude, velocity, rate, NIS, measurement NEES) averaged over the
    band's frames, and the share of the band's frames whose run average is inside chi2(N d)/N."""
    from ..basilisk.filter import nees_bounds

    hold = res["config"]["approach_s"]
    out = {}
    for m, recs in res["per_method"].items():
        N = len(recs)
        t = np.asarray(recs[0]["t"], float)
        rng = _avg(recs, "range_m")
        masks = [
            (f"{lo:g}-{hi:g} m" if np.isfinite(hi) else f"> {lo:g} m", (t < hold - 1e-9) & (rng >= lo) & (rng < hi))
            for lo, hi in BANDS
        ] + [("hold", t >= hold - 1e-9)]
        d = {}
        for name, mask in masks:
            row = {"frames": int(mask.sum())}
            for key, dof in (
                ("filt_pos_nees", 3),
                ("filt_att_nees", 3),
                ("filt_vel_nees", 3),
                ("filt_rate_nees", 3),
                ("nis", 6),
                ("meas_nees", 6),
            ):
                A = np.array([r[key] for r in recs], float)[:, mask]
                ok = np.all(np.isfinite(A), axis=0)
                avg = A[:, ok].mean(axis=0) if ok.any() else np.array([])
                lo, hi = nees_bounds(dof, N)
                row[key] = {
                    "mean": float(avg.mean()) if avg.size else float("nan"),
                    "share_within": float(np.mean((avg >= lo) & (avg <= hi))) if avg.size else float("nan"),
                }
            d[name] = row
        out[m] = d
    return out


def phase_table(res: dict) -> str:
    ph = phases(res)
    rows = [
        "| method | phase | frames | pos NEES | att NEES | vel NEES | rate NEES | NIS | meas NEES |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for m, d in ph.items():
        for name, r in d.items():
            f = lambda k: f"{r[k]['mean']:.2f} ({100 * r[k]['share_within']:.0f} %)"  # noqa: E731
            rows.append(
                f"| {m} | {name} | {r['frames']} | {f('filt_pos_nees')} | {f('filt_att_nees')} | "
                f"{f('filt_vel_nees')} | {f('filt_rate_nees')} | {f('nis')} | {f('meas_nees')} |"
            )
    rows += [
        "",
        f"Run-averaged NEES ({res['runs']} runs) averaged over the phase's frames (share of those frames "
        "inside the chi2(N d)/N bounds); 3 dof except NIS and the measurement NEES (6).",
    ]
    return "\n".join(rows)


def figures(res: dict, out: Path) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out)
    files = []
    per, summ = res["per_method"], res["summary"]
    fig, ax = plt.subplots(1, 2, figsize=(12, 4.5))
    for m, recs in per.items():
        rng = _avg(recs, "range_m")
        (l,) = ax[0].loglog(rng, _avg(recs, "filt_pos_err", "rms"), label=f"{m} filter")
        ax[0].loglog(rng, _avg(recs, "filt_pos_3sigma"), "--", color=l.get_color(), lw=0.8)
        ax[0].loglog(rng, _avg(recs, "meas_pos_err", "rms"), ":", color=l.get_color(), lw=0.8)
        ax[1].loglog(rng, np.degrees(_avg(recs, "filt_att_err", "rms")), color=l.get_color(), label=m)
        ax[1].loglog(rng, np.degrees(_avg(recs, "filt_att_3sigma")), "--", color=l.get_color(), lw=0.8)
    for a, y in zip(ax, ("position error (m)", "attitude error (deg)")):
        a.invert_xaxis()
        a.set_xlabel("range (m)")
        a.set_ylabel(y)
        a.grid(True, which="both", alpha=0.3)
    ax[0].set_title("RMS over runs: filter (solid), 3σ envelope (dashed), single-frame pose (dotted)", fontsize=9)
    ax[0].legend(fontsize=7)
    fig.tight_layout()
    files.append(out / "basilisk_errors.png")
    fig.savefig(files[-1], dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(1, 2, figsize=(12, 4.5), sharex=True)
    for m, s in summ.items():
        t = np.asarray(per[m][0]["t"])
        ax[0].plot(t, s["filt_pos_nees"]["per_frame"], lw=0.8, label=m)
        ax[1].plot(t, s["filt_att_nees"]["per_frame"], lw=0.8, label=m)
    for a, name in zip(ax, ("position", "attitude")):
        lo, hi = next(iter(summ.values()))["filt_pos_nees"]["bounds"]
        a.axhline(lo, color="k", ls="--", lw=0.8)
        a.axhline(hi, color="k", ls="--", lw=0.8)
        a.axhline(3, color="k", lw=0.5)
        a.set_yscale("log")
        a.set_xlabel("time (s)")
        a.set_ylabel(f"{name} NEES, average over {res['runs']} runs")
        a.grid(True, alpha=0.3)
    ax[0].legend(fontsize=7)
    fig.tight_layout()
    files.append(out / "basilisk_nees.png")
    fig.savefig(files[-1], dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(7, 4.5))
    for m, recs in per.items():
        ax.semilogy(recs[0]["t"], 1e3 * _avg(recs, "select_estimate_s", "median"), lw=0.8, label=m)
    budget = res["config"].get("frame_budget_s")
    if budget:
        ax.axhline(1e3 * budget, color="k", ls="--", lw=0.8, label="budget")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("selection + estimation per frame (ms, median over runs)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    files.append(out / "basilisk_times.png")
    fig.savefig(files[-1], dpi=110)
    plt.close(fig)
    return files


def write(res: dict, out) -> dict:
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "approach.json").write_text(json.dumps(compact(res), indent=1))
    mc = mc_table(res)
    (out / "table.md").write_text(table(res) + "\n" + (f"\n{mc}\n" if mc else "") + f"\n{phase_table(res)}\n")
    files = figures(res, out)
    return {"json": out / "approach.json", "table": out / "table.md", "figures": files}
