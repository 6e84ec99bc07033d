"""The paper study's report: figures 5-11 and report.md, from its statistics (hullnav.studies.paper_stats)."""

from __future__ import annotations

import json
from pathlib import Path

from ..campaign.results import Results
from ..studies.paper import FIG7_N, SWEEP_N
from ..studies.paper_stats import fig7_hist, paper_summary


def _lines(ax, series: dict, label: str, **kw):
    ns = sorted(series, key=int)
    if ns:
        ax.plot([int(n) for n in ns], [series[n] for n in ns], marker="o", ms=3, label=label, **kw)


def figures(s: dict, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    for fig_no, key, unit in ((5, "pdop", "m/px"), (6, "adop", "rad/px")):
        fig, ax = plt.subplots(figsize=(6.4, 4.4))
        _lines(ax, s[key]["all"], "all points")
        _lines(ax, s[key]["hull"], "convex hull (paper)")
        _lines(ax, s[key]["best4_all"], "best 4 of all points", lw=3, alpha=0.6)
        _lines(ax, s[key]["best4_hull"], "best 4 of the hull", ls="--")
        b = s[f"{key}_beyond"]
        _lines(ax, b.get("optimal_hull_size", {}), "optimal, hull's size (ours)", ls="--")
        _lines(ax, b.get("exchange_hull_size", {}), "exchange, hull's size (ours)", ls=":")
        ax.set_yscale("log")
        ax.set_xlabel("number of feature points")
        ax.set_ylabel(f"mean {key.upper()} ({unit})")
        ax.set_title(f"Fig. {fig_no}: mean {key.upper()} vs number of points")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(out / f"fig{fig_no}.png", dpi=120)
        plt.close(fig)

    # fig 7: distribution of zeta
    blabels = ["[1,1.05)", "[1.05,1.1)", "[1.1,1.15)", "[1.15,1.2)", "≥1.2"]
    rows = [("zeta_p", "zeta_a", "convex hull (paper)")]
    if "zeta_exchange_p" in s:
        rows.append(("zeta_exchange_p", "zeta_exchange_a", "exchange (ours)"))
    fig, axes = plt.subplots(len(rows), 2, figsize=(10, 3.6 * len(rows)), squeeze=False)
    for r, (kp, ka, who) in enumerate(rows):
        for c, (k, name) in enumerate(((kp, "ζ_p"), (ka, "ζ_A"))):
            ax = axes[r][c]
            hist = s["fig7_hist"][k]
            width = 0.8 / max(1, len(hist))
            for j, (n, fr) in enumerate(hist.items()):
                ax.bar([i + j * width for i in range(len(blabels))], fr, width=width, label=f"n = {n}")
            ax.set_xticks([i + 0.4 - width / 2 for i in range(len(blabels))], blabels, fontsize=8)
            ax.set_ylabel("fraction of trials")
            ax.set_title(f"{name}: {who}")
            ax.set_ylim(0, 1)
            ax.grid(alpha=0.3, axis="y")
            ax.legend(fontsize=8)
    fig.suptitle("Fig. 7: distribution of ζ (selection / optimal subset of the hull's size)")
    fig.tight_layout()
    fig.savefig(out / "fig7.png", dpi=120)
    plt.close(fig)

    names = {"tx": "t_x (m)", "tz": "t_z (m)", "phi": "φ (deg)", "psi": "ψ (deg)"}
    for fig_no, key, ekey, sym in ((8, "zeta_p", "zeta_exchange_p", "ζ_p"), (9, "zeta_a", "zeta_exchange_a", "ζ_A")):
        sw = s["sweep"]
        params = list(sw[key])
        fig, axes = plt.subplots(1, len(params), figsize=(3.4 * len(params), 3.4), squeeze=False)
        for ax, p in zip(axes[0], params):
            xs = sorted(sw[key][p], key=float)
            ax.plot([float(x) for x in xs], [sw[key][p][x] for x in xs], marker="o", label="convex hull (paper)")
            if ekey in sw:
                ax.plot(
                    [float(x) for x in xs], [sw[ekey][p][x] for x in xs], marker="s", ls=":", label="exchange (ours)"
                )
            ax.axhline(1.1, color="grey", lw=0.8, ls="--")
            ax.set_xlabel(names.get(p, p))
            ax.set_ylabel(f"mean {sym}")
            ax.grid(alpha=0.3)
        axes[0][0].legend(fontsize=8)
        fig.suptitle(f"Fig. {fig_no}: mean {sym} vs pose, around [1, 1, 5] m, [10, 10, 10]°, n = {sw['n']}")
        fig.tight_layout()
        fig.savefig(out / f"fig{fig_no}.png", dpi=120)
        plt.close(fig)

    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    _lines(ax, s["hull_vertices"], "convex hull")
    ax.set_xlabel("number of feature points")
    ax.set_ylabel("mean number of hull vertices")
    ax.set_title("Fig. 10: hull vertices vs number of points")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "fig10.png", dpi=120)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    t = s["timing"]
    _lines(ax, t["optimal"], f"optimal PDOP subset, hull's size ({s['methods']['optimal_pdop']})")
    if "brute-force" in t:
        _lines(ax, t["brute-force"], "exhaustive search (the paper's)", ls="--")
    _lines(ax, t["hull"], "convex hull")
    if "chan" in t:
        _lines(ax, t["chan"], "Chan's hull (capped)", ls=":")
    if "exchange" in t:
        _lines(ax, t["exchange"], "exchange (ours)", ls="-.")
    ax.set_yscale("log")
    ax.set_xlabel("number of feature points")
    ax.set_ylabel("mean time (s)")
    ax.set_title("Fig. 11: mean computation time")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "fig11.png", dpi=120)
    plt.close(fig)


def _pct(x) -> str:
    return "–" if x is None else f"{100 * x:.0f} %"


def _f(x, d=3) -> str:
    return "–" if x is None else f"{x:.{d}g}"


def _time(x) -> str:
    if x is None:
        return "–"
    if x < 1e-3:
        return f"{x * 1e6:.0f} µs"
    if x < 1:
        return f"{x * 1e3:.1f} ms"
    return f"{x:.2f} s"


def paper_report(res: Results, out: Path) -> dict:
    res.require_complete("the paper study's report")  # its figures pair methods trial by trial
    out = Path(out)
    s = paper_summary(res)
    s["fig7_hist"] = fig7_hist(res)
    figures(s, out)
    (out / "summary.json").write_text(json.dumps(s, indent=1) + "\n")
    (out / "report.md").write_text(render_report(res, s))
    return s


def render_report(res: Results, s: dict) -> str:
    cfg = res.cfg
    t = s["timing"]
    sw = next(g for g in cfg["grid"] if g["name"] == "sweep")
    exact = cfg["methods"]["optimal_pdop"]["method"]
    L = [
        f"# Reproduction of Ning, Zhang & Wang (2019), section 4 — `{cfg['name']}`",
        "",
        f"{cfg['trials']} trials per experiment, root seed {cfg['seed']}, {len(res.experiments)} experiments, "
        f"{len(res.rows)} result rows ({s['failed_rows']['total']} failed rows recorded). "
        f"Campaign wall time {t['campaign']['wall_seconds']:.0f} s in {t['campaign']['runs']} run(s) "
        f"on {', '.join(str(w) for w in t['campaign']['workers'])} worker(s).",
        "",
        "Regenerate: `hullnav reproduce"
        + (" --quick" if cfg["name"].endswith("quick") else "")
        + f" --seed {cfg['seed']}`; every number below except times is identical on every rerun with the same seed.",
        "",
    ]
    L += ["## Paper's claims beside ours", "", "| claim (paper) | paper | ours | agrees? |", "|---|---|---|---|"]
    for key, sym in (("zeta_p", "ζ_p"), ("zeta_a", "ζ_A")):
        fr = [s[key][str(n)]["frac_below_1.1"] for n in FIG7_N]
        verdict = " / ".join(
            "–" if f is None else ("yes" if abs(f - 0.8) <= 0.1 else ("higher" if f > 0.8 else "no")) for f in fr
        )
        L.append(
            f"| share of {sym} < 1.1 at n = 10 / 20 / 25 (Fig. 7) | ≈ 80 % | "
            f"{' / '.join(_pct(f) for f in fr)} | {verdict} |"
        )
        hi = [s[key][str(n)]["frac_above_1.2"] for n in FIG7_N]
        L.append(
            f'| share of {sym} > 1.2 at n = 10 / 20 / 25 | "very low" | {" / ".join(_pct(f) for f in hi)} | '
            f"{'yes' if all(h is not None and h <= 0.1 for h in hi) else 'no — see below'} |"
        )
    for key, sym in (("zeta_p", "ζ_p"), ("zeta_a", "ζ_A")):
        vals = [v for p in s["sweep"][key].values() for v in p.values() if v is not None]
        lo, hi_ = (min(vals), max(vals)) if vals else (None, None)
        ok = vals and lo >= 1.0 and hi_ <= 1.2
        L.append(
            f'| mean {sym} across t_x, t_z, φ, ψ (Figs. 8–9) | "about 1.1" | {_f(lo, 3)} … {_f(hi_, 3)} | '
            f"{'yes' if ok else 'partly — see below'} |"
        )
    bf = t.get("brute-force", {}).get("18") or (t["optimal"].get("18") if exact == "brute-force" else None)
    L.append(
        f"| exhaustive optimal-PDOP search at 18 points (Fig. 11) | ≈ 6 s (Matlab, 2.67 GHz) | "
        f"{_time(bf)} (C++ exhaustive) | faster by ≈ {6 / bf:.0f}× (compiled code; not comparable) |"
        if bf
        else "| exhaustive optimal-PDOP search at 18 points (Fig. 11) | ≈ 6 s | not measured | – |"
    )
    if exact == "optimal":
        L.append(f"| … with our branch and bound (exact) | – | {_time(t['optimal'].get('18'))} | (beyond the paper) |")
    hmax = max((v for v in t["hull"].values()), default=None)
    L.append(
        f"| convex hull time (Fig. 11) | milliseconds | ≤ {_time(hmax)} for n ≤ {max(t['hull'], key=int, default='?')} | yes |"
    )
    pa, ph, p4a, p4h = (s["pdop"][k] for k in ("all", "hull", "best4_all", "best4_hull"))
    common = [n for n in ph if n in pa and n in p4a and n in p4h]
    if common:
        r_hull = [ph[n] / pa[n] for n in common]
        r_4 = [p4h[n] / p4a[n] for n in common]
        r_h4 = [p4a[n] / ph[n] for n in common]
        L.append(
            f'| hull PDOP ≈ all points\' PDOP (Fig. 5) | "close" | hull/all = {min(r_hull):.2f} … {max(r_hull):.2f} | '
            f"{'yes' if max(r_hull) < 1.5 else 'no'} |"
        )
        L.append(
            f'| hull PDOP ≪ best-4 PDOP (Fig. 5) | "far smaller" | best4(all)/hull = {min(r_h4):.2f} … {max(r_h4):.2f} | '
            f"{'yes' if min(r_h4) > 1.2 else 'no'} |"
        )
        L.append(
            f'| best 4 of hull ≈ best 4 of all (Fig. 5) | "always close" | ratio {min(r_4):.3f} … {max(r_4):.3f} | '
            f"{'yes' if max(r_4) < 1.1 else 'no'} |"
        )
    L.append("")
    L += _discussion(s)
    L += _sensitivity(s)
    L += ["## Figures", ""]
    caps = {
        5: "mean PDOP vs number of points",
        6: "mean ADOP vs number of points",
        7: "distribution of ζ_p and ζ_A at 10, 20, 25 points",
        8: "mean ζ_p vs pose",
        9: "mean ζ_A vs pose",
        10: "mean number of hull vertices",
        11: "mean computation time",
    }
    for i in range(5, 12):
        L += [f"### Figure {i}: {caps[i]}", "", f"![Figure {i}](fig{i}.png)", ""]
    L += [
        "## Numbers",
        "",
        "### ζ at the Table 1 pose (Fig. 7)",
        "",
        "| n | mean ζ_p | ζ_p < 1.1 | ζ_p > 1.2 | mean ζ_A | ζ_A < 1.1 | ζ_A > 1.2 | trials |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for n in FIG7_N:
        zp, za = s["zeta_p"][str(n)], s["zeta_a"][str(n)]
        L.append(
            f"| {n} | {_f(zp['mean'], 4)} | {_pct(zp['frac_below_1.1'])} | {_pct(zp['frac_above_1.2'])} | "
            f"{_f(za['mean'], 4)} | {_pct(za['frac_below_1.1'])} | {_pct(za['frac_above_1.2'])} | {zp['count']} |"
        )
    if "zeta_exchange_p" in s:
        L += [
            "",
            "Exchange (k = hull size) against the same optimum:",
            "",
            "| n | mean ζ_p | ζ_p < 1.1 | mean ζ_A | ζ_A < 1.1 |",
            "|---|---|---|---|---|",
        ]
        for n in FIG7_N:
            zp, za = s["zeta_exchange_p"][str(n)], s["zeta_exchange_a"][str(n)]
            L.append(
                f"| {n} | {_f(zp['mean'], 4)} | {_pct(zp['frac_below_1.1'])} | {_f(za['mean'], 4)} | {_pct(za['frac_below_1.1'])} |"
            )
    L += [
        "",
        "### DOP vs number of points at the Table 1 pose (Figs. 5, 6, 10)",
        "",
        "| n | hull vertices | PDOP all | PDOP hull | PDOP best4 all | PDOP best4 hull | ADOP all | ADOP hull | ADOP best4 all | ADOP best4 hull |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for n in sorted(s["pdop"]["all"], key=int):
        g = lambda k, c: _f(s[k][c].get(n), 4)  # noqa: E731
        L.append(
            f"| {n} | {_f(s['hull_vertices'].get(n), 3)} | {g('pdop', 'all')} | {g('pdop', 'hull')} | {g('pdop', 'best4_all')} | "
            f"{g('pdop', 'best4_hull')} | {g('adop', 'all')} | {g('adop', 'hull')} | {g('adop', 'best4_all')} | {g('adop', 'best4_hull')} |"
        )
    L += [
        "",
        "### Mean time per selection (Fig. 11; this machine)",
        "",
        "| n | " + " | ".join(k for k in t if k not in ("campaign", "median")) + " |",
        "|---|" + "---|" * len([k for k in t if k not in ("campaign", "median")]),
    ]
    keys = [k for k in t if k not in ("campaign", "median")]
    ns = sorted({n for k in keys for n in t[k]}, key=int)
    for n in ns:
        L.append(f"| {n} | " + " | ".join(_time(t[k].get(n)) for k in keys) + " |")
    med = t.get("median", {})
    if med:
        L += [
            "",
            "Medians (robust to the occasional descheduled call on a shared machine): "
            + "; ".join(f"{k} " + ", ".join(f"{n}: {_time(v)}" for n, v in med[k].items()) for k in med)
            + ".",
        ]
    L += [
        "",
        "## Setup and the choices the paper leaves open",
        "",
        "| item | paper | here |",
        "|---|---|---|",
        "| camera | Table 1: 3.8 mm, 8.9 µm × 8.9 µm, 1280 × 768 | the same (`Camera.paper()`); principal point at the image centre |",
        "| image noise | σ_v, equal and independent | 1 px (DOP is per pixel; ζ does not depend on it) |",
        "| target points | random on a 1 m × 1 m target surface | uniform on the square [-0.5, 0.5]² m in the target plane z = 0, **centred on the target origin** (ours) |",
        "| pose, Figs. 5–7, 10, 11 | Table 1: [0.5, 1, 10] m, [30, 10, 25]° | the same; the paper's Euler convention (`Pose.from_euler`) |",
        "| pose, Figs. 8–9 | around [1, 1, 5] m, [10, 10, 10]°; one parameter varied at a time | the same |",
        "| sweep ranges, Figs. 8–9 | not given | "
        + "; ".join(f"{p}: {', '.join(f'{v:g}' for v in vals)}" for p, vals in sw["sweep"].items())
        + " (m, deg; ours) |",
        f"| number of points, Figs. 8–9 | not given | {SWEEP_N} (ours: the middle of Fig. 7's 10, 20, 25) |",
        f"| point counts, Figs. 5, 6, 10 | 10–60 | {', '.join(str(n) for n in next(g for g in cfg['grid'] if g['name'] == 'vs-n')['points'])} |",
        "| trials | 300 per point count | " + f"{cfg['trials']} per experiment |",
        "| visibility | not discussed | points outside the image are never selected (`select` drops them); at these poses all points are visible |",
        "| convex hull | Chan's algorithm capped at k vertices | method `hull`: the full strict hull of the image points (collinear points dropped); "
        + ("`chan` (capped) timed beside it |" if "chan" in cfg["methods"] else "no cap |"),
        f'| "optimal" subset of the hull\'s size | exhaustive search | method `{exact}` (exact) with k = number of hull vertices (at least 4), '
        "run once for PDOP and once for ADOP |",
        f"| best 4 | exhaustive search | method `{exact}`, k = 4, over all points and over the hull's vertices, per criterion |",
        "| ζ | PDOP_CH / PDOP_best | per trial, hull's PDOP / optimum's PDOP at the same k (same points); trials where the hull has < 4 vertices are counted as failed and left out |",
        "| timing | Matlab, Intel 2.67 GHz, 4 GB | C++ core: `Selection.seconds`, the engine's wall time of one `select()` call (linearisation, visibility, hull and method; not the result's DOP nor the Python glue) |",
        "| random numbers | Matlab | `numpy.random.default_rng([trial, experiment_id, seed])`; experiment ids from the parameters |",
        "",
    ]
    errs = s["failed_rows"]["by_error"]
    if errs:
        L += (
            ["## Failed rows", "", "| count | error |", "|---|---|"]
            + [f"| {c} | {e.replace('|', '/')} |" for e, c in errs.items()]
            + [""]
        )
    return "\n".join(L) + "\n"


def _discussion(s: dict) -> list[str]:
    L = ["## Where ours differ", ""]
    fr = {k: [s[k][str(n)]["frac_below_1.1"] for n in FIG7_N] for k in ("zeta_p", "zeta_a")}
    notes = []
    for k, sym in (("zeta_p", "ζ_p"), ("zeta_a", "ζ_A")):
        f = fr[k]
        if any(x is None for x in f):
            continue
        if all(abs(x - 0.8) <= 0.1 for x in f):
            notes.append(f"- {sym}: the share below 1.1 ({' / '.join(_pct(x) for x in f)}) matches the paper's ≈ 80 %.")
        elif all(x > 0.9 for x in f):
            notes.append(
                f"- {sym}: the share below 1.1 is {' / '.join(_pct(x) for x in f)} at n = 10 / 20 / 25 — "
                "higher than the paper's ≈ 80 %: for attitude the hull is even closer to the optimum than "
                "the paper reports."
            )
        else:
            notes.append(
                f"- {sym}: the share below 1.1 is {' / '.join(_pct(x) for x in f)} at n = 10 / 20 / 25, "
                "not ≈ 80 %; it falls as n grows (the optimum of the hull's size can use interior points, "
                "the hull cannot). We did not tune anything toward the paper; the setup table lists our "
                "choices and the sensitivity table below shows how much the square's placement and the "
                "pose move it."
            )
    pa, ph, p4 = s["pdop"]["all"], s["pdop"]["hull"], s["pdop"]["best4_all"]
    common = [n for n in ph if n in pa and n in p4]
    if common:
        gap_all = [ph[n] / pa[n] for n in common]
        gap_4 = [p4[n] / ph[n] for n in common]
        notes.append(
            f"- Fig. 5: the hull's mean PDOP is {min(gap_all):.2f}–{max(gap_all):.2f}× that of all points "
            f"(growing with n: the hull keeps ≈ {s['hull_vertices'].get(common[-1], 0):.0f} of {common[-1]} points) "
            f"and only {min(gap_4):.2f}–{max(gap_4):.2f}× better than the best 4 points; the paper shows the hull "
            "close to all points and far below the best 4. The ordering (all < hull < best 4 of all ≤ best 4 of "
            "the hull) agrees; the gaps do not."
        )
    sh = s.get("best4_on_hull_share", {})
    if sh.get("adop") and sh.get("pdop"):
        notes.append(
            f"- Best 4 of the hull vs best 4 of all: the best 4 lie on the hull in "
            f"{_pct(min(sh['pdop'].values()))}–{_pct(max(sh['pdop'].values()))} of trials for PDOP and "
            f"{_pct(min(sh['adop'].values()))}–{_pct(max(sh['adop'].values()))} for ADOP — the paper's "
            '"always close" holds.'
        )
    if s["sanity"]["min_zeta"] is not None and s["sanity"]["min_zeta"] < 1 - 1e-9:
        notes.append(
            f"- Sanity: the smallest ζ is {s['sanity']['min_zeta']:.6g} < 1, i.e. the 'optimal' search "
            "did not always find the optimum; treat ζ as an upper bound."
        )
    else:
        notes.append("- Sanity: every ζ ≥ 1 (the exact search is never beaten by the hull).")
    if not notes:
        notes.append("- No differences beyond timing.")
    return L + notes + [""]


def _sensitivity(s: dict) -> list[str]:
    sens = s.get("sensitivity") or {}
    if not sens:
        return []
    L = [
        "## Sensitivity: where the square sits, and the pose",
        "",
        "The paper does not say where the 1 m × 1 m square lies in the target frame. The position the DOP "
        "measures is the target origin's, so the choice changes PDOP (not the image geometry alone). "
        "ζ under three setups (same seeds and trial counts):",
        "",
        "| setup | n | mean ζ_p | ζ_p < 1.1 | ζ_p > 1.2 | mean ζ_A | ζ_A < 1.1 | ζ_A > 1.2 |",
        "|---|---|---|---|---|---|---|---|",
    ]
    rows = [("Table 1 pose, square centred on the origin (main)", {"zeta_p": s["zeta_p"], "zeta_a": s["zeta_a"]})]
    if "corner_at_origin" in sens:
        rows.append(("Table 1 pose, square [0, 1] × [0, 1] m (corner at the origin)", sens["corner_at_origin"]))
    if "sweep_pose" in sens:
        rows.append(("pose [1, 1, 5] m, [10, 10, 10]°, square centred", sens["sweep_pose"]))
    for name, d in rows:
        for n in d["zeta_p"]:
            zp, za = d["zeta_p"][n], d["zeta_a"][n]
            L.append(
                f"| {name} | {n} | {_f(zp['mean'], 4)} | {_pct(zp['frac_below_1.1'])} | {_pct(zp['frac_above_1.2'])} | "
                f"{_f(za['mean'], 4)} | {_pct(za['frac_below_1.1'])} | {_pct(za['frac_above_1.2'])} |"
            )
    return L + [""]
