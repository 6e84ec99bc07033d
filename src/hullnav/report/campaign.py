"""Summaries and figures from a campaign store.

Every statistic is computed from rows in (experiment, trial, method) order with exactly rounded
sums (``math.fsum``), so a summary depends only on the stored numbers — never on how the campaign
was split, resumed or distributed.  Wall times (``seconds``) appear only under ``timing``.
"""

from __future__ import annotations

import json
from pathlib import Path

from ..campaign.config import POSE_PARAMS
from ..campaign.results import Results, mean, rnd
from ..campaign.store import Store


def fmt_pose(e) -> str:
    def c(v):
        return f"[{v[0]:g}, {v[1]:g}]" if isinstance(v, tuple) else f"{v:g}"

    return (
        f"position ({', '.join(c(v) for v in e.position)}) m, attitude ({', '.join(c(v) for v in e.attitude_deg)}) deg"
    )


# --------------------------------------------------------------------------------------------
# the generic report (any configuration)


def generic_summary(res: Results) -> dict:
    cfg = res.cfg
    out: dict = {"name": cfg["name"], "trials": cfg["trials"], "seed": cfg["seed"], "grids": {}, "timing": {}}
    for g in cfg["grid"]:
        gs: dict = {}
        gt: dict = {}
        for e in res.experiments.values():
            for gname, sp, sv in e.memberships:
                if gname != g["name"]:
                    continue
                where = "base" if sp is None else f"{sp}={sv:g}"
                for m in g["methods"]:
                    ok, err = res.counts(e.id, m)
                    d = gs.setdefault(where, {}).setdefault(m, {}).setdefault(str(e.n), {})
                    d.update(
                        pdop=rnd(mean(res.values(e.id, m, "pdop"))),
                        adop=rnd(mean(res.values(e.id, m, "adop"))),
                        k=rnd(mean(res.values(e.id, m, "k"))),
                        ok=ok,
                        failed=err,
                    )
                    gt.setdefault(where, {}).setdefault(m, {})[str(e.n)] = rnd(mean(res.values(e.id, m, "seconds")), 6)
        out["grids"][g["name"]] = _sorted(gs)
        out["timing"][g["name"]] = _sorted(gt)
    return out


def _sorted(d):
    if isinstance(d, dict):

        def key(k):
            try:
                return (0, float(k), "")
            except ValueError:
                pass
            if "=" in k:
                p, _, v = k.partition("=")
                try:
                    return (1, float(v), p)
                except ValueError:
                    pass
            return (2, 0.0, k)

        return {k: _sorted(d[k]) for k in sorted(d, key=key)}
    return d


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def generic_report(store_dir, out_dir=None) -> dict:
    """Figures (one per grid), summary.json and report.md for any campaign."""
    store_dir = Path(store_dir)
    out_dir = Path(out_dir) if out_dir is not None else store_dir
    out_dir.mkdir(parents=True, exist_ok=True)
    with Store(store_dir, create=False) as st:
        res = Results(st)
    if res.cfg.get("study") == "paper-2019":
        from .paper import paper_report

        return paper_report(res, out_dir)
    summ = generic_summary(res)
    plt = _plt()
    lines = [
        f"# Campaign report: {res.cfg['name']}",
        "",
        f"{res.cfg['trials']} trials per experiment, root seed {res.cfg['seed']}, "
        f"{len(res.experiments)} experiments, {len(res.rows)} stored rows.",
        "",
    ]
    for g in res.cfg["grid"]:
        gs = summ["grids"][g["name"]]
        fig, axes = plt.subplots(1, 3, figsize=(15, 4.2))
        for where, per_m in gs.items():
            for m, per_n in per_m.items():
                ns = sorted(per_n, key=float)
                if where == "base":
                    xs = [float(n) for n in ns]
                    lab = m
                else:
                    xs = [float(n) for n in ns]
                    lab = f"{m} ({where})"
                for ax, fld in zip(axes[:2], ("pdop", "adop")):
                    ys = [per_n[n][fld] for n in ns]
                    ax.plot(xs, [float("nan") if y is None else y for y in ys], marker="o", label=lab)
                ts = summ["timing"][g["name"]][where][m]
                axes[2].plot(xs, [float("nan") if ts[n] is None else ts[n] for n in ns], marker="o", label=lab)
        for ax, t in zip(axes, ("mean PDOP (m/px)", "mean ADOP (rad/px)", "mean selection time (s)")):
            ax.set_xlabel("number of points")
            ax.set_title(t)
            ax.grid(alpha=0.3)
        axes[2].set_yscale("log")
        axes[0].legend(fontsize=7)
        fig.suptitle(f"grid {g['name']}")
        fig.tight_layout()
        fname = f"grid-{g['name']}.png"
        fig.savefig(out_dir / fname, dpi=110)
        plt.close(fig)
        lines += [
            f"## Grid `{g['name']}`",
            "",
            f"![{g['name']}]({fname})",
            "",
            "| scenario | method | n | mean PDOP | mean ADOP | mean k | ok | failed | mean time (s) |",
            "|---|---|---|---|---|---|---|---|---|",
        ]
        for where, per_m in gs.items():
            for m, per_n in per_m.items():
                for n, d in per_n.items():
                    t = summ["timing"][g["name"]][where][m][n]
                    lines.append(
                        f"| {where} | {m} | {n} | {_f(d['pdop'])} | {_f(d['adop'])} | {_f(d['k'], 3)} "
                        f"| {d['ok']} | {d['failed']} | {_f(t, 3)} |"
                    )
        lines.append("")
    errs = res.errors()
    if errs:
        lines += ["## Failed rows", "", "| count | error |", "|---|---|"]
        lines += [f"| {c} | {e.replace('|', '/')} |" for e, c in list(errs.items())[:20]]
        lines.append("")
    (out_dir / "summary.json").write_text(json.dumps(summ, indent=1, sort_keys=False) + "\n")
    (out_dir / "report.md").write_text("\n".join(lines) + "\n")
    return summ


def _f(x, digits: int = 4) -> str:
    return "–" if x is None else f"{x:.{digits}g}"


__all__ = ["Results", "generic_report", "generic_summary", "mean", "POSE_PARAMS"]
